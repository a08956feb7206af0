"""Perception in the loop, offline: a crossing scenario seen by the synthetic D415 and perceived.

:func:`run_perceived` runs a scenario (e.g. from :mod:`hrc_sim.crossings`) through the whole
chain a real arm gets, with the controller never seeing the scenario's spheres:

1. **embodiment** (:class:`EmbodiedPerson`): each moving sphere of the scenario becomes a
   skin-coloured body part of exactly its centre and radius (hand, forearm or head, after the
   sphere's size class); the rest of the person (torso, legs, arms at rest, head) of
   :class:`hrc_sim.camera.Person` stands beyond the end of the table, outside the arm's reach
   and outside the perception workspace. The scenario's torso plane (an infinite wall in the
   generator) is not embodied: it is passed to the controller exactly, and scored exactly;
2. **camera**: the synthetic D415 renders the scene every camera period (1/30 s), with depth
   noise and holes, either from one pose drawn from :class:`CameraFamily` (the graph's
   behind-beside mount and its neighbours) or, for a cell that sees an approach from any side,
   from the three poses of :class:`CellCameras`, fused into one base-frame cloud;
3. **perception**: :class:`hrc_perception.pipeline.Perception` with the graph's configuration
   (``perception_synthetic.yaml``: workspace, base frame, stride) and the sampled extrinsic
   (the cell: its own workspace, and a background model of the empty cell learned at start-up);
4. **timing** (:class:`Timing`): the avoidance node is phase-locked to the model arrivals, so
   each control step at k·T uses the frame captured ``lag_s`` earlier (model age at the step =
   ``lag_s``, 30 ms by default, inside the 20–35 ms the graph measures). ``measured=True``
   makes a frame whose measured perception time (+ transport) exceeds the lag miss its step
   (the step keeps the older model: a dropped model), as in the graph; the default keeps the
   run deterministic for a seed and only counts the frames that would have been late;
5. the same :class:`~hrc_avoidance.loop.AvoidanceLoop` as the node (gates, shield) and the
   τd-delayed arm, through :func:`hrc_sim.runner.run_scenario`;
6. **scoring against the true body** (:meth:`EmbodiedPerson.distance`): arm capsules against
   the body's capsules (and the exact planes), at the samples, between them and for the
   contacts while the arm moves — never against the perceived spheres.

Deviations (docs/thesis-deviations.md): the parts that follow the spheres float (no elbow or
shoulder joins them to the standing body), the arm is not rendered (as in the node graph:
no robot self-filter there, so the arm's own occlusion of the person is not modelled), and the
table carries no objects.
"""

from __future__ import annotations

import dataclasses
import math
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from hrc_avoidance.shield import PERCEIVED_NEW_TRACK_S
from hrc_kinematics.geometry import capsule_capsule, capsule_plane
from hrc_kinematics.obstacles import HumanModel, Plane
from numpy.typing import NDArray

from hrc_sim.camera.colours import SKIN
from hrc_sim.camera.intrinsics import look_at
from hrc_sim.camera.person import Person, TruthCapsule
from hrc_sim.camera.render import SyntheticD415
from hrc_sim.camera.scene import DEFAULT_EYE, DEFAULT_TARGET, Scene
from hrc_sim.camera.shapes import Capsule
from hrc_sim.scenarios import Scenario

__all__ = [
    "NEW_TRACK_S",
    "CameraFamily",
    "CellCameras",
    "EmbodiedPerson",
    "PerceivedObserver",
    "PerceivedRun",
    "Timing",
    "delayed_truth",
    "graph_config",
    "run_perceived",
]

FloatArray = NDArray[np.float64]

#: The graph's perception parameters for the synthetic camera (the demo's config file, in
#: the hrc_bringup package: ``hrc_bringup/config/perception_synthetic.yaml``).
GRAPH_CONFIG = "perception_synthetic.yaml"
#: Where the standing body is (base frame, m): beyond the table's far end (x ≤ 0.72 m), 2.0 m
#: from the base: outside the arm's reach (< 1 m) and the workspace crop (x ≤ 1.3 m; rest wrists at 1.7 m).
BODY_XY = (2.0, 0.0)
#: The shield's ``new_track_s`` for perceived models (s), the node's default too.
NEW_TRACK_S = PERCEIVED_NEW_TRACK_S
#: Half axis of a sphere part (m): a capsule 0.1 mm long (the ray caster needs a length > 0).
_HALF = np.array([0.0, 0.0, 5e-5])


@dataclass(frozen=True)
class CameraFamily:
    """Camera mounts around the shared workspace (the default mount is one member).

    The eye is at ``distance`` from a target near the workspace centre, at an azimuth around
    −130° (behind-beside the robot, as the default mount) or, with ``mirror_probability``,
    around +130° (the other side), and an elevation above the target.
    """

    distance_m: tuple[float, float] = (1.3, 1.8)
    azimuth_deg: float = -130.0
    azimuth_spread_deg: float = 30.0
    mirror_probability: float = 0.5
    elevation_deg: tuple[float, float] = (25.0, 45.0)
    target_jitter_m: tuple[float, float, float] = (0.10, 0.10, 0.05)

    def sample(self, rng: np.random.Generator) -> FloatArray:
        """One ``T_base_camera`` (4×4)."""
        tgt = np.asarray(DEFAULT_TARGET) + rng.uniform(-1, 1, 3) * self.target_jitter_m
        az = self.azimuth_deg + rng.uniform(-1, 1) * self.azimuth_spread_deg
        if rng.random() < self.mirror_probability:
            az = -az
        el = math.radians(rng.uniform(*self.elevation_deg))
        d = rng.uniform(*self.distance_m)
        a = math.radians(az)
        eye = tgt + d * np.array([math.cos(el) * math.cos(a), math.cos(el) * math.sin(a),
                                  math.sin(el)])  # fmt: skip
        return look_at(eye, tgt)

    @staticmethod
    def default_pose() -> FloatArray:
        """The graph's default mount (``hrc_sim.camera.default_camera_pose``)."""
        return look_at(DEFAULT_EYE, DEFAULT_TARGET)


@dataclass(frozen=True)
class CellCameras:
    """Several D415 mounts around the cell, fused into one cloud: the approach seen from every side.

    A crossing can come from any side (:mod:`hrc_sim.crossings`: behind the robot, from the
    wall, overtaking), so one camera behind-beside the robot (:class:`CameraFamily`) leaves
    most approaches unseen until the part is 100–150 mm from the arm (docs/benchmarks.md).
    A real cell is laid out so that its sensors see the protective separation distance around
    the hazard (ISO 13855); here ``count`` cameras stand on a circle around the base at
    azimuths ``first_azimuth_deg + i·360°/count`` (± jitter; the default layout leaves the
    person's side, +x, between two cameras), each looking at the arm's working volume.
    ``max_range_m`` cuts depth the far cameras see too noisily (D415 σ_Z ∝ Z²): the far side
    is another camera's near side.
    """

    count: int = 3
    #: Image divisor of each camera (4: 160×120; three views of a part, and the background
    #: model takes the noise that 160×120 puts on the table top for a single mount).
    decimation: int = 4
    first_azimuth_deg: float = 60.0
    azimuth_jitter_deg: float = 15.0
    radius_m: tuple[float, float] = (1.9, 2.2)
    height_m: tuple[float, float] = (1.3, 1.7)
    target: tuple[float, float, float] = (0.0, 0.0, 0.3)
    target_jitter_m: tuple[float, float, float] = (0.10, 0.10, 0.05)
    max_range_m: float = 3.2
    #: Frames of the empty cell (no person) the background model is learned from at start-up
    #: (``hrc_perception.pipeline.learn_background``; issue 11): the table top, its edges and
    #: the D415 noise on them are the static scene, not obstacles.
    background_frames: int = 20
    #: A voxel occupied in one of the 20 empty frames is static scene: the D415 noise and
    #: the flying pixels on the table's edges (3–6 phantom spheres per frame at 0.3, none at
    #: 0.05 over 3 × 20 test frames). The price: a part within the noise band above the table
    #: top (a few cm, more at the far edges) is masked — unseen surface.
    background_min_fraction: float = 0.05
    #: The perception workspace of the cell (base frame, m): the arm's reach (~1 m) plus
    #: ~0.5 m on every side, the table top (z < 3 cm) dropped; the walls (x 2.5 m, y 2.2 m)
    #: and the standing body (x ≥ 1.75 m) outside it.
    workspace_min: tuple[float, float, float] = (-1.5, -1.5, 0.03)
    workspace_max: tuple[float, float, float] = (1.5, 1.5, 1.6)

    def __post_init__(self) -> None:
        if self.count < 1 or self.decimation < 1 or not self.max_range_m > 0.2:
            raise ValueError(f"cell cameras need count, decimation ≥ 1, max_range_m > 0.2: {self}")

    def sample(self, rng: np.random.Generator) -> tuple[FloatArray, ...]:
        """``count`` ``T_base_camera`` (4×4) poses."""
        poses = []
        for i in range(self.count):
            az = math.radians(self.first_azimuth_deg + 360.0 * i / self.count
                              + rng.uniform(-1, 1) * self.azimuth_jitter_deg)  # fmt: skip
            r, h = rng.uniform(*self.radius_m), rng.uniform(*self.height_m)
            tgt = np.asarray(self.target) + rng.uniform(-1, 1, 3) * self.target_jitter_m
            poses.append(look_at([r * math.cos(az), r * math.sin(az), h], tgt))
        return tuple(poses)


@dataclass(frozen=True)
class Timing:
    """How models reach the control step (s).

    Attributes:
        period_s: camera period (the D415 at 30 Hz).
        lag_s: control step after the frame's capture (phase lock): the model age at the step.
        transport_s: capture → perception callback (DDS, executor), added to the measured time.
        measured: a frame whose measured perception time + transport exceeds ``lag_s`` misses
            its step (non-deterministic: wall clock); else only counted.
    """

    period_s: float = 1.0 / 30.0
    lag_s: float = 0.030
    transport_s: float = 0.002
    measured: bool = False

    def __post_init__(self) -> None:
        if not (0 < self.period_s and 0 <= self.transport_s and 0 < self.lag_s < 0.1):
            raise ValueError(f"timing needs period > 0, transport ≥ 0, 0 < lag < 0.1 s: {self}")


class EmbodiedPerson:
    """A standing :class:`Person` plus body parts that follow a scenario's moving spheres.

    Duck-types the ``Person`` interface the :class:`Scene` renders (``parts``, ``truth``,
    ``torso_plane``, ``floor_z_m``).
    """

    def __init__(self, scenario: Scenario, floor_z_m: float = -0.75) -> None:
        self.scenario = scenario
        self.body = Person(position_xy=np.array(BODY_XY), yaw_rad=math.pi, floor_z_m=floor_z_m)
        self.floor_z_m = floor_z_m
        self.kinds = tuple(_kind(s.name, s.radius) for s in scenario.spheres)
        static = self.body.truth(0.0)
        self._a = np.array([c.a for c in static])
        self._b = np.array([c.b for c in static])
        self._r = np.array([c.radius for c in static])

    def parts(self, t: float) -> tuple[Any, ...]:
        """Surfaces at time t: the standing body and one skin sphere per scenario sphere."""
        obs = self.scenario.obstacles_at(t)
        moving = tuple(
            Capsule(f"{k}_{i}", c - _HALF, c + _HALF, float(r), SKIN)
            for i, (k, c, r) in enumerate(zip(self.kinds, obs.centers, obs.radii, strict=True))
        )
        return self.body.parts(t) + moving

    def truth(self, t: float) -> tuple[TruthCapsule, ...]:
        """Ground-truth capsules at time t (base frame, m, m/s)."""
        obs = self.scenario.obstacles_at(t)
        moving = tuple(
            TruthCapsule(f"{k}_{i}", c - _HALF, c + _HALF, float(r), v, v.copy())
            for i, (k, c, r, v) in enumerate(
                zip(self.kinds, obs.centers, obs.radii, obs.velocities, strict=True)
            )
        )
        return self.body.truth(t) + moving

    def torso_plane(self, t: float) -> Plane:
        """The standing body's torso front."""
        return self.body.torso_plane(t)

    def planes(self) -> tuple[Plane, ...]:
        """The scenario's planes (passed exactly, not embodied)."""
        return tuple(p.plane for p in self.scenario.planes)

    def distance(self, arm: Any, t: float) -> float:
        """Signed separation (m) of the arm's capsules (``robot.state(q)``) from the true body."""
        seg = np.asarray(arm.capsule_segments)
        ra = np.asarray(arm.capsule_radii)
        obs = self.scenario.obstacles_at(t)
        a = np.vstack([self._a, obs.centers - _HALF]) if obs.n_spheres else self._a
        b = np.vstack([self._b, obs.centers + _HALF]) if obs.n_spheres else self._b
        r = np.concatenate([self._r, obs.radii])
        d = float(np.min(capsule_capsule(seg[:, 0], seg[:, 1], ra, a, b, r).distance))
        for p in self.planes():
            d = min(d, float(np.min(capsule_plane(seg[:, 0], seg[:, 1], ra, p).distance)))
        return d


def _kind(name: str, radius: float) -> str:
    for k in ("hand", "forearm", "head"):
        if name.startswith(k):
            return k
    return "head" if radius >= 0.09 else "hand"


def graph_config(T_base_camera: FloatArray, path: str | Path = GRAPH_CONFIG) -> Any:
    """The graph's perception configuration with the camera's extrinsic (its calibration).

    ``path``: a YAML file, or a file name in hrc_bringup's ``config`` folder.
    """
    from importlib.resources import files

    from hrc_perception.config import load_config

    p = Path(path)
    if not p.is_file():
        p = Path(str(files("hrc_bringup").joinpath("config", str(path))))
    cfg = load_config(p)
    return dataclasses.replace(cfg, extrinsic=np.asarray(T_base_camera, dtype=float))


@dataclass
class PerceivedObserver:
    """``run_scenario``'s ``observe``: render, perceive and deliver with the graph's timing.

    Counters: ``frames`` rendered and perceived, ``late`` frames whose measured perception
    time + transport exceeded the lag, ``missed`` models that reached their step too late
    (only with ``timing.measured``; the step then used the older model), ``failed`` frames
    perception rejected. ``perception_s``: measured time per frame; ``used``: per control
    step, the model given to the loop (for the error budget).
    """

    person: EmbodiedPerson
    camera: SyntheticD415 | tuple[SyntheticD415, ...]
    perception: Any
    timing: Timing
    period_s: float
    frames: int = 0
    late: int = 0
    missed: int = 0
    failed: int = 0
    perception_s: list[float] = field(default_factory=list)
    used: list[HumanModel] = field(default_factory=list)
    _last: HumanModel | None = None

    def __call__(self, truth: HumanModel, k: int) -> HumanModel:
        """The model the loop gets at step k (the true obstacles are not looked at)."""
        now = k * self.period_s
        capture = now - self.timing.lag_s
        # A cell renders no floor and walls: both are outside its workspace crop (they would
        # only cost ray casting; the single mount keeps the scene it was measured with).
        cell = not isinstance(self.camera, SyntheticD415)
        scene = Scene(person=self.person, walls=not cell)  # type: ignore[arg-type]
        from hrc_perception.cloud import Cloud
        from hrc_perception.errors import PerceptionError

        if isinstance(self.camera, SyntheticD415):
            frame = self.camera.render(scene, t=capture)
            cloud = Cloud(frame.xyz, frame.rgb, stamp=capture)
        else:  # a cell of cameras: every frame in the base frame, one unorganized cloud
            pts = [c.render(scene, t=capture).points_base() for c in self.camera]
            xyz = np.concatenate([p for p, _ in pts]).astype(np.float32)
            rgb = np.concatenate([c for _, c in pts])
            cloud = Cloud(xyz, rgb, stamp=capture)
        t0 = time.perf_counter()
        try:
            model = self.perception.process(cloud)
        except PerceptionError:
            model = None
        dt = time.perf_counter() - t0
        self.frames += 1
        self.perception_s.append(dt)
        late = dt + self.timing.transport_s > self.timing.lag_s
        self.late += int(late)
        if model is None:
            self.failed += 1
        elif late and self.timing.measured and self._last is not None:
            self.missed += 1  # arrives after this step; the next frame supersedes it
        else:
            planes = tuple(model.planes) + self.person.planes()
            self._last = dataclasses.replace(model, planes=planes)
        out = self._last if self._last is not None else _empty(capture, self.person.planes())
        self.used.append(out)
        return out


def _empty_cell_background(cams: tuple[SyntheticD415, ...], cfg: Any, frames: int) -> Any:
    """The background model of the empty cell, learned from ``frames`` fused frames before t = 0."""
    from hrc_perception.cloud import Cloud
    from hrc_perception.pipeline import learn_background

    if frames <= 0:
        return None
    scene = Scene(person=None, walls=False)
    clouds = []
    for f in range(frames):
        t = -1.0 - f / 30.0  # before the run: other noise draws than any run frame
        pts = [c.render(scene, t=t).points_base() for c in cams]
        xyz = np.concatenate([p for p, _ in pts]).astype(np.float32)
        clouds.append(Cloud(xyz, np.concatenate([c for _, c in pts]), stamp=t))
    return learn_background(clouds, cfg)


def _empty(stamp: float, planes: tuple[Plane, ...]) -> HumanModel:
    return HumanModel(planes=planes, stamp=stamp, frame="base")


def delayed_truth(scenario: Scenario, lag_s: float, period_s: float) -> Any:
    """An ``observe`` giving the exact obstacles as captured ``lag_s`` before each step."""

    def observe(_: HumanModel, k: int) -> HumanModel:
        return scenario.obstacles_at(k * period_s - lag_s)

    return observe


@dataclass(frozen=True)
class PerceivedRun:
    """A run through the camera and perception, with its timing and error budget.

    ``budget`` (m) at the closest approach t* to the true body, for the model the loop used
    at the step before t* (stamp s, age a = t* − s): ``seen`` the separation that model
    predicts at t* (c + v·a), ``true`` the actual one; ``velocity`` = seen − the same model
    predicted with the true velocities of the parts its spheres cover; ``surface`` = that −
    true (> 0: surface the spheres miss, unseen or outside them; < 0: conservative spheres);
    ``latency`` = separation to the body at s, held still, − true (what the age costs
    without prediction); ``shield_margin`` = the shield's inflation (margin and velocity
    error bound over the age) it adds to that model's spheres.
    """

    result: Any
    frames: int
    late: int
    missed: int
    failed: int
    perception_p50_s: float
    perception_p99_s: float
    model_age_s: float
    budget: dict[str, float]
    models: tuple[HumanModel, ...] = ()


def run_perceived(
    scenario: Scenario,
    controller: str = "clikfr",
    *,
    seed: int = 0,
    shield: str = "tracked",
    timing: Timing | None = None,
    camera_family: CameraFamily | CellCameras | None = None,
    T_base_camera: FloatArray | None = None,
    decimation: int = 2,
    noise: bool = True,
    robot: Any = None,
    max_time_s: float | None = None,
    trace: bool = False,
) -> PerceivedRun:
    """Run ``scenario`` through camera → perception → avoidance loop → delayed arm.

    The camera pose is drawn from ``camera_family`` with a generator of (``seed``, scenario
    name) unless ``T_base_camera`` is given (a :class:`CellCameras` family: its poses and
    its own decimation); ``decimation`` divides the 640×480 image (2:
    320×240; at 4, 160×120 as the demo bag, the D415 noise, σ ∝ Z²/f, puts 3–27 phantom
    spheres per frame on the table top through the graph's 3 cm crop; the demo bag is
    noise-free). Deterministic for a seed unless ``timing.measured``.
    """
    from hrc_perception.pipeline import Perception

    from hrc_sim.runner import run_scenario

    if decimation < 1:
        raise ValueError(f"decimation must be ≥ 1, got {decimation}")
    timing = timing or Timing()
    rng = np.random.default_rng([int(seed), zlib.crc32(scenario.name.encode())])
    family = camera_family or CameraFamily()
    base = SyntheticD415()
    i = base.intrinsics
    k = decimation
    small = dataclasses.replace(i, width=i.width // k, height=i.height // k, fx=i.fx / k,
                                fy=i.fy / k, cx=i.cx / k, cy=i.cy / k)  # fmt: skip
    person = EmbodiedPerson(scenario)
    if isinstance(family, CellCameras) and T_base_camera is None:
        k = family.decimation
        small = dataclasses.replace(i, width=i.width // k, height=i.height // k, fx=i.fx / k,
                                    fy=i.fy / k, cx=i.cx / k, cy=i.cy / k,
                                    max_range_m=family.max_range_m)  # fmt: skip
        cams = tuple(
            SyntheticD415(intrinsics=small, T_base_camera=pose, noise=noise, holes=noise,
                          seed=int(rng.integers(2**31)))
            for pose in family.sample(rng)
        )  # fmt: skip
        cfg = dataclasses.replace(
            graph_config(np.eye(4)), workspace_min=np.array(family.workspace_min, float),
            workspace_max=np.array(family.workspace_max, float),
            background_min_fraction=family.background_min_fraction,
        )  # fmt: skip
        bg = _empty_cell_background(cams, cfg, family.background_frames)
        obs = PerceivedObserver(person, cams, Perception(cfg, bg), timing, scenario.period_s)
    else:
        pose = family.sample(rng) if T_base_camera is None else T_base_camera  # type: ignore[union-attr]
        cam = SyntheticD415(intrinsics=small, T_base_camera=np.asarray(pose, float), noise=noise,
                            holes=noise, seed=int(rng.integers(2**31)))  # fmt: skip
        obs = PerceivedObserver(person, cam, Perception(graph_config(pose)), timing,
                                scenario.period_s)  # fmt: skip
    res = run_scenario(scenario, controller, robot=robot, observe=obs, shield=shield,
                       truth=person.distance, max_time_s=max_time_s, trace=trace)  # fmt: skip
    ps = np.asarray(obs.perception_s) if obs.perception_s else np.zeros(1)
    return PerceivedRun(
        result=res, frames=obs.frames, late=obs.late, missed=obs.missed, failed=obs.failed,
        perception_p50_s=float(np.median(ps)), perception_p99_s=float(np.percentile(ps, 99)),
        model_age_s=timing.lag_s, budget=error_budget(res, obs, shield), models=tuple(obs.used),
    )  # fmt: skip


def error_budget(res: Any, obs: PerceivedObserver, shield: str = "tracked") -> dict[str, float]:
    """The closest-approach error budget of :class:`PerceivedRun` (m)."""
    from hrc_avoidance.shield import ShieldParams
    from hrc_kinematics.separation import separation

    robot, person = res.robot, obs.person
    i = int(np.argmin(res.distance))
    t_star = float(res.t[i])
    k = max(i - 1, 0)  # the step that produced the sample at t*
    model = obs.used[min(k, len(obs.used) - 1)] if obs.used else None
    st = robot.state(res.q[i])
    true = float(res.distance[i])
    out = {"true": true, "t": t_star}
    if model is None or model.n_spheres == 0:
        nan = float("nan")
        return {**out, "seen": nan, "velocity": nan, "surface": nan, "latency": nan,
                "shield_margin": nan, "spheres": 0.0}  # fmt: skip
    age = t_star - model.stamp
    seen_m = dataclasses.replace(model, centers=model.centers + model.velocities * age,
                                 stamp=t_star)  # fmt: skip
    seen = separation(st, seen_m).distance
    # True velocity of each perceived sphere: that of the nearest true part at the stamp.
    truth = person.scenario.obstacles_at(model.stamp)
    v_true = np.zeros_like(model.velocities)
    if truth.n_spheres:
        d = np.linalg.norm(model.centers[:, None] - truth.centers[None], axis=-1) - truth.radii
        near = np.argmin(d, axis=1)
        close = d[np.arange(len(near)), near] < 0.1
        v_true[close] = truth.velocities[near[close]]
    tv = dataclasses.replace(model, centers=model.centers + v_true * age, stamp=t_star)
    seen_tv = separation(st, tv).distance
    held = person.distance(st, model.stamp)
    sp = ShieldParams(mode=shield) if isinstance(shield, str) else shield
    speed = np.linalg.norm(model.velocities, axis=1)
    infl = sp.margin + (sp.velocity_error_abs + sp.velocity_error_rel * speed) * max(age, 0.0)
    return {
        **out,
        "seen": float(seen),
        "velocity": float(seen - seen_tv),
        "surface": float(seen_tv - true),
        "latency": float(held - true),
        "shield_margin": float(np.max(infl)) if sp.mode != "off" else 0.0,
        "spheres": float(model.n_spheres),
        "age": float(age),
    }
