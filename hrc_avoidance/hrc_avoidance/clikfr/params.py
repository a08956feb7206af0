"""CLIKFR parameters (thesis Table 5.4 meaning, SI units), validated once."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from hrc_avoidance._params import check_numbers, known_kwargs
from hrc_avoidance.errors import InvalidParameter

__all__ = ["THESIS_PRESET", "CLIKFRParams", "ObstacleVelocityTerm", "RowForm"]


class ObstacleVelocityTerm(StrEnum):
    """How the sphere row uses the obstacle velocity ċ (see :class:`SphereRows`)."""

    CORRECT = "correct"  # n·(J q̇ − ċ) = ḋ_ref: the derived d/dt‖d‖ (our default)
    THESIS = "thesis"  # b_f = −dᵀċ as printed under 4.23 (wrong sign: follows the obstacle)
    IGNORE = "ignore"  # ċ = 0


class RowForm(StrEnum):
    """Whether safety rows are equalities (thesis 4.47) or one-sided (velocity damper)."""

    EQUALITY = "equality"
    INEQUALITY = "inequality"


@dataclass(frozen=True)
class CLIKFRParams:
    """Parameters of :class:`~hrc_avoidance.clikfr.CLIKFR`.

    Attributes:
        damping: λ of the damped least squares (4.14, 4.42, 4.50), in the units of the
            weighted normal matrix (m²/rad² for position rows). The thesis's λ = 100 was
            used with millimetre Jacobians, i.e. λ ≈ 1e-4 here.
        gain_position: K for the position error (1/s), 4.41. ``K·T`` must stay well below
            1 for a discrete loop (the thesis's K = 10³ /s gives K·T = 33: unstable).
        gain_orientation: K for the orientation error (1/s).
        feedforward: add the reference twist ẋ_d (4.41).
        feedback_speed_m_s: cap on ‖K_p e_p‖ (m/s), direction kept; 0 = no cap (thesis).
            Once the arm is held back by an obstacle the reference runs on and ``K e``
            grows without bound (0.4 m × 8/s = 3.2 m/s on the static-arm run), which
            out-weighs the safety rows in the least squares (penetration) and drives the
            arm into whatever blocks it. This cap (0.5 m/s, was 0.25) holds while no
            obstacle row is active; ``feedback_speed_near_m_s`` while they are.
        feedback_speed_near_m_s: the cap while the sphere and plane rows' summed activation
            exceeds ``switch_threshold`` (0.25 m/s, the old single cap). After a dodge the arm
            came back at 0.25 m/s (random crossings: median 330 mm behind the reference
            when it ended); 0.5 m/s during the dodge as well pressed `crossing_s1_022`'s
            forearm into its torso plane (+4 → −73 mm).
        feedback_rate_rad_s: the same cap on ‖K_o e_o‖ (rad/s); 0 = no cap.
        sphere_center_distance_m: thesis d_s, the desired centre-line-to-centre distance.
        sphere_clearance_m: desired surface gap; the row keeps
            ``max(d_s, r_capsule + r_sphere + clearance)`` between centre line and centre.
            30 mm: 50 mm gained 0.5 % on crossings but left ``elfin5_static_arm`` stalled
            under the hand (not reached, 40 mm).
        sphere_gain: K_es (1/s), rate at which the row restores the distance; far away the
            row allows approach at ``K_es·(δ − d_s)``, so a small K_es brakes earlier. 1/s
            (thesis K_es = 1, read as the rate of the unit-normal row) measured better than
            2.5/s on every CLIKFR scenario: head-on τd = 2 min separation 29–252 mm instead of
            22–172 mm over 20–1500 mm/s, and the static arm reaches its goal (9 of 10
            perturbed set-ups) where 2.5/s hooks the wrist under the forearm (2 of 10).
        sphere_alpha: α of the sigmoid weight 4.27 (dimensionless; thesis d_s/2.5 = 40).
        activation_margin_m: the sigmoid is centred at ``d_s + margin + horizon·v_close``
            instead of ``d_s`` (thesis: margin 0, horizon 0).
        activation_horizon_s: widening of the activation distance per m/s of closing speed.
        lookahead_s: > 0: a second row per sphere and capsule, against where the sphere, on
            its straight line, comes closest to the row's critical point, at most this far
            ahead (s), keeping the pad below on top of the clearance as the miss distance;
            its normal points out of the sphere's path (a sideways dodge) where the present
            row pushes away from the sphere (running ahead of a sphere faster than the arm).
            Where such a row exists the present one only guards the distance now (no
            closing-speed widening). 0 = present rows only, as the thesis. See
            :class:`SphereRows`. Random crossings (issue 9; seeds 41-42 used to choose the
            design, 43/19637/70713/88001 held out, 400 scenarios): collision-free 70 → 90.5 %,
            min −157 → −105 mm, goal 98.7 → 99.2 % (docs/benchmarks.md).
        pad_time_s: t_u of the speed-dependent separation (:mod:`hrc_avoidance.separation`,
            ISO/TS 15066's protective distance as model) added to the activation distance:
            ``t_u·‖J_p q̇_prev‖ + (t_u + ε·t_p)·‖ĉ‖`` with the critical point's speed, the
            sphere's estimated speed and the prediction time ``t_p = (τ_d + 1)·T``. With
            ``lookahead_s`` > 0 it is the looked-ahead rows' miss distance instead (the
            present rows then get none: with it ``elfin5_static_arm`` stalled under the
            hand). 0.1 s as the NMPC's (was 0 before the looked-ahead rows).
        pad_velocity_error: ε of that pad (relative obstacle-velocity error; 0.2 as the NMPC).
        safety_weight: ρ, row weight = ρ·w (thesis: 1). ρ ≫ 1 makes safety rows dominate
            the tracking rows when both are active.
        obstacle_velocity: how ċ enters the sphere row.
        row_form: safety rows as equalities (thesis) or one-sided inequalities.
        plane_center_distance_m: thesis d_p (centre line to plane).
        plane_clearance_m: desired surface gap to a plane.
        plane_gain: rate (1/s) for the plane row; plane_alpha: α of 4.36.
        joint_margin_rad: d_q of 4.30–4.32; joint_gain: rate (1/s) of the joint rows.
        joint_stop_rad: inside the band, the joint is only pushed back closer than this
            (thesis: = d_q); see JointLimitRows. 0.005 rad: with 0.02 rad the avoidance's
            wrist flip on elfin5_thesis_dynamic at 10–40 mm/s left joint 4 at 178.9° of
            180° pushed back against the pose task, 0.34 mm from the goal for ever; the
            position limit itself is kept by the command limits (braking bound).
        switch_threshold: w_t of Algorithm 4.1 step 5: orientation is dropped when the summed
            sphere and plane activations exceed it. Joint-limit rows do not count (thesis: they
            do); counting them locks the arm in position-only mode whenever a wrist joint ends
            near a limit, and then orientation can never be restored.
        dropped_orientation_weight: weight of the orientation rows in position-only mode
            (thesis: 0). A small weight keeps the wrist from drifting in the freed null space.
        dropped_orientation_weight_ahead: the same weight when only the looked-ahead rows
            far ahead make the switch (their looked-ahead centre moved by more than the row's
            d_s; nearer ones duplicate the present rows and count with them), the present
            sphere and plane rows alone staying below ``switch_threshold``: 0.1 (safety rows
            weigh 100). With 0.01 there the wrist turned up to 178° off its goal during a
            dodge of a sphere still far away (``crossing_s24601_008``: never nearer than
            235 mm), and undoing that at the 1 rad/s cap cost ~3 s; a weight in every
            position-only step instead stalls ``elfin5_static_arm`` under the static hand
            (the freed wrist is how it gets round). 0.1 / 0.3 / 1.0 measured alike on 800
            random crossings (90.2 / 90.6 / 89.4 %); 0.1 keeps the regression set clear
            (``crossing_s1_022``: +15 / −1 / +6 mm). docs/benchmarks.md.
        max_passes: active-set passes of the solver (each adds the violated one-sided rows).
        functional_redundancy: allow the switch to position-only (4.51–4.53).
        delay_compensation: evaluate kinematics at the last command (where the arm will be
            when the new command lands) and obstacles predicted τ_d periods ahead; off =
            thesis: kinematics and integration from the measured, delayed joints.
        measured_feedback: with delay compensation, correct that prediction by the filtered
            offset between the measured joints and the command the model says the arm has
            reached (Smith predictor, :mod:`hrc_avoidance.smith`): kinematics at
            ``q_cmd + d̂``, command ``q_cmd + q̇·T``. Zero for an exact arm (identical
            commands). Off by default: −14 … +28 mm (worst seeds) on the head-on mismatch sweep
            and a longer normalized time (``hrc bench robustness``, ``clikfr+smith``).
        feedback_filter_s: τ_f of the first-order filter on that offset (s); 0 = raw.
        feedback_tracking: let the pose rows see the offset too (classic Smith predictor);
            False = the reference is shifted by the offset's effect on the tool, so only the
            safety rows see it (:mod:`hrc_avoidance.smith`).
        limit_mode: "box" solves inside this period's velocity/acceleration box (4.58–4.59)
            so unsaturated joints compensate; "scale" shrinks the velocity change as a whole
            (direction kept); "clip" is the thesis's per-joint clip only. All three end with
            the exact per-joint clip.
    """

    damping: float = 1e-4
    gain_position: float = 8.0
    gain_orientation: float = 8.0
    feedforward: bool = True
    feedback_speed_m_s: float = 0.5
    feedback_speed_near_m_s: float = 0.25
    feedback_rate_rad_s: float = 1.0
    sphere_center_distance_m: float = 0.0
    sphere_clearance_m: float = 0.03
    sphere_gain: float = 1.0
    sphere_alpha: float = 40.0
    activation_margin_m: float = 0.05
    activation_horizon_s: float = 0.5
    lookahead_s: float = 1.2
    pad_time_s: float = 0.1
    pad_velocity_error: float = 0.2
    safety_weight: float = 100.0
    obstacle_velocity: ObstacleVelocityTerm = ObstacleVelocityTerm.CORRECT
    row_form: RowForm = RowForm.INEQUALITY
    plane_center_distance_m: float = 0.0
    plane_clearance_m: float = 0.02
    plane_gain: float = 4.0
    plane_alpha: float = 40.0
    joint_margin_rad: float = 0.1
    joint_gain: float = 4.0
    joint_stop_rad: float = 0.005
    switch_threshold: float = 0.1
    dropped_orientation_weight: float = 0.01
    dropped_orientation_weight_ahead: float = 0.1
    max_passes: int = 8
    functional_redundancy: bool = True
    delay_compensation: bool = True
    measured_feedback: bool = False
    feedback_filter_s: float = 0.0
    feedback_tracking: bool = False
    limit_mode: str = "box"

    def __post_init__(self) -> None:
        nonneg = (
            "damping",
            "feedback_speed_m_s",
            "feedback_rate_rad_s",
            "sphere_center_distance_m",
            "sphere_clearance_m",
            "activation_margin_m",
            "activation_horizon_s",
            "lookahead_s",
            "pad_time_s",
            "pad_velocity_error",
            "feedback_filter_s",
            "plane_center_distance_m",
            "plane_clearance_m",
            "joint_margin_rad",
            "joint_stop_rad",
            "switch_threshold",
            "dropped_orientation_weight",
            "dropped_orientation_weight_ahead",
            "feedback_speed_near_m_s",
        )
        positive = (
            "gain_position",
            "gain_orientation",
            "sphere_gain",
            "sphere_alpha",
            "safety_weight",
            "plane_gain",
            "plane_alpha",
            "joint_gain",
        )
        check_numbers(self, nonneg + positive, positive=positive)
        try:
            object.__setattr__(
                self, "obstacle_velocity", ObstacleVelocityTerm(self.obstacle_velocity)
            )
            object.__setattr__(self, "row_form", RowForm(self.row_form))
        except ValueError as exc:
            raise InvalidParameter(
                "obstacle_velocity/row_form", str(exc), "unknown choice"
            ) from None
        if (
            isinstance(self.max_passes, bool)
            or not isinstance(self.max_passes, int)
            or self.max_passes < 1
        ):
            raise InvalidParameter("max_passes", self.max_passes, "must be a whole number ≥ 1")
        if self.limit_mode not in ("box", "scale", "clip"):
            raise InvalidParameter(
                "limit_mode", self.limit_mode, "must be 'box', 'scale' or 'clip'"
            )
        for name in (
            "feedforward",
            "functional_redundancy",
            "delay_compensation",
            "measured_feedback",
            "feedback_tracking",
        ):
            if not isinstance(getattr(self, name), bool):
                raise InvalidParameter(name, getattr(self, name), "must be true or false")

    @classmethod
    def from_mapping(cls, raw: Mapping[str, Any]) -> CLIKFRParams:
        """Build from a scenario's ``controller.clikfr`` mapping (unknown keys are errors).

        ``joint_limits`` (an object with lower/upper/velocity/acceleration) is passed
        through by the runner and is not a parameter here.
        """
        return cls(**known_kwargs(cls, raw, "CLIKFR"))


#: CLIKFR as the thesis specifies it (Table 5.4, 4.22–4.27, 4.47–4.53), translated to SI:
#: d_s = 100 mm centre-to-centre, d_p = 60 mm, α = 40 with the sigmoid centred at d_s,
#: equality rows, the printed sign of b_f, kinematics and Euler integration from the
#: measured (delayed) joints, per-joint clipping (4.57–4.59), no feedback cap. The thesis's
#: rows are ``dᵀJ q̇ = K_es·e_s + b_f`` in millimetres next to millimetre position rows:
#: against those they weigh ‖d‖² ≈ (100 mm)² = 10⁴, and ``K_es·e_s/‖d‖`` is a rate gain of
#: about 1/100 per second; hence safety_weight 1e4 and sphere_gain 0.01 (plane: 1/60).
#: α = d_s/2.5 = 40 is computed with d_s in mm, but it multiplies the unitless
#: ``‖d‖/d_s − 1``, so α = 40 in SI too (α = 0.1/2.5 = 0.04 would make w ≈ 0.5 at every
#: distance). λ = 100 mm² next to mm position rows is 1e-4 m². The pose gains are ours: the
#: thesis's K = 10³/10⁴ is unstable at T = 33 ms (K = 1000/s here: never reaches the goal).
#:
#: Reproduction status (elfin5_thesis_dynamic, τd = 0, speeds 10…200 mm/s): NOT reproduced.
#: Thesis min separation 15.6, 12.2, 6.1, 1.8, −2.6, −6.5, −15.6, −25 mm; this preset
#: −23.1, −34.1, −21.6, −29.6, −20.6, −7.7, +6.8, +9.0 mm: the trend is inverted. Why: the
#: forearm (link 4) meets the sphere while the tool cruises at the reference speed
#: (0.45 m/s); the weighted equality row only dominates inside ‖d‖ ≈ 120 mm (1e4·w > 1),
#: i.e. 20 mm from the surface, where it freezes the distance rate; the arm cannot brake
#: from ≈ 0.35 m/s within 20 mm at 250 °/s², and the 0.01/s push-out never undoes the
#: penetration (still −23 mm at the goal). Fast spheres have moved on toward the start
#: before the forearm arrives, hence fewer contacts at high speed. Variants measured (none
#: gives the thesis trend): K = 30/s, K = 1000/s, ρ = 1e6, K_es = 1/s, the derived ċ sign,
#: box limits, delay compensation. Our ``clikfr`` keeps +48…+127 mm at every speed.
#: On the real arm (elfin5_dynamic, same set-up turned by 90°, τd = 0) the preset gives
#: 16.1, 14.8, 14.2, 12.9, 11.2, 9.8, 6.7, 3.6 mm: no collision at low speed and a falling
#: separation reproduce, 10 mm/s within 0.5 mm, but the fall is ~6× flatter than the
#: thesis's (no collision up to 200 mm/s) and the normalized time is 0.98, not 4.4–6.6
#: (the thesis's arm waited for the sphere; ours passes it). With τd = 2 it collides at
#: every speed but 10 mm/s on elfin5_thesis (−52…−94 mm; the thesis reports only 20 mm/s).
THESIS_PRESET: dict[str, Any] = {
    "damping": 1e-4,
    "feedback_speed_m_s": 0.0,
    "feedback_speed_near_m_s": 0.0,
    "feedback_rate_rad_s": 0.0,
    "sphere_center_distance_m": 0.10,
    "sphere_clearance_m": 0.0,
    "sphere_gain": 0.01,
    "sphere_alpha": 40.0,
    "activation_margin_m": 0.0,
    "activation_horizon_s": 0.0,
    "lookahead_s": 0.0,
    "pad_time_s": 0.0,
    "pad_velocity_error": 0.0,
    "safety_weight": 1e4,
    "obstacle_velocity": "thesis",
    "row_form": "equality",
    "plane_center_distance_m": 0.06,
    "plane_clearance_m": 0.0,
    "plane_gain": 0.017,
    "plane_alpha": 40.0,
    "joint_margin_rad": 0.1,
    "joint_gain": 1.0,
    "joint_stop_rad": 0.1,
    "switch_threshold": 0.1,
    "dropped_orientation_weight": 0.0,
    "dropped_orientation_weight_ahead": 0.0,
    "functional_redundancy": True,
    "delay_compensation": False,
    "measured_feedback": False,
    "limit_mode": "clip",
}
