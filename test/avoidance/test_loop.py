"""The avoidance loop (pure): gates, freshness, fallback, clamp and the shield's place in it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hrc_avoidance.controllers import make_controller
from hrc_avoidance.gates import GateParams
from hrc_avoidance.interface import Command, Mode
from hrc_avoidance.loop import AvoidanceLoop, ShieldState, StopReason, Task, warm_up
from hrc_avoidance.shield import Shield, ShieldParams
from hrc_kinematics.limits import brake_step
from hrc_kinematics.obstacles import HumanModel

from hrc_kinematics import load_robot

ELFIN = load_robot("elfin5")
T = 1 / 30
Q0 = np.array([-0.852, -0.3, 1.334, 0.0, 1.508, 0.719])
LIM = ELFIN.limits
T0 = 1.8e9  # ROS-like time base: every stamp on it, as in the node


def _goal() -> np.ndarray:
    g = ELFIN.fk(Q0).copy()
    g[:3, 3] += [0.0, 0.25, 0.0]
    return g


def _loop(shield: str = "off", controller: str = "clikfr", **kw) -> AvoidanceLoop:
    ctrl = make_controller(controller, ELFIN, {}, period=T, delay_samples=2)
    return AvoidanceLoop(ELFIN, ctrl, Task(goals=(_goal(),), duration=2.0), period=T,
                         delay_samples=2, shield=ShieldParams(mode=shield), **kw)  # fmt: skip


def _far(t: float) -> HumanModel:
    return HumanModel(centers=[[1.5, 1.5, 1.0]], radii=[0.05], stamp=t)


class _Arm:
    """A delay line of the loop's commands (τ_d = 2), read back as the joint state."""

    def __init__(self, q0: np.ndarray) -> None:
        self.queue = [q0.copy(), q0.copy(), q0.copy()]
        self.q, self.dq = q0.copy(), np.zeros(6)

    def step(self, q: np.ndarray) -> None:
        self.queue.append(q.copy())
        nxt = self.queue.pop(0)
        self.dq, self.q = (nxt - self.q) / T, nxt


def _run(loop: AvoidanceLoop, steps: int, model_at=_far, js_at=None, arm=None):
    arm = arm or _Arm(Q0)
    outs = []
    for k in range(steps):
        now = T0 + k * T
        q = arm.q if js_at is None else js_at(k, arm)
        loop.joint_state(q, arm.dq, now, now)
        m = model_at(now)
        if m is not None:
            loop.human_model(m, now)
        out = loop.tick(now)
        outs.append(out)
        arm.step(out.q)
    return outs


def _assert_within_limits(outs, q0=Q0):
    q_prev, v_prev = q0, np.zeros(6)
    for o in outs:
        v = (o.q - q_prev) / T
        assert np.all(np.abs(v) <= LIM.velocity + 1e-9)
        assert np.all(np.abs(v - v_prev) <= LIM.acceleration * T + 1e-9)
        q_prev, v_prev = o.q, v


def test_on_a_large_time_base_the_arm_moves_to_the_goal_and_commands_respect_the_limits():
    outs = _run(_loop(), 90)
    assert outs[-1].status.goal_reached or outs[-1].status.position_error < 0.01
    assert all(o.status.stop_reason == StopReason.NONE for o in outs)
    _assert_within_limits(outs)


def test_no_model_brakes_then_a_fresh_model_resumes_and_a_stale_one_stops_again():
    loop = _loop()
    outs = _run(loop, 60, model_at=lambda t: _far(t) if 10 <= (t - T0) / T < 30 else None)
    reasons = [o.status.stop_reason for o in outs]
    assert reasons[0] == StopReason.NO_MODEL
    assert reasons[12] == StopReason.NONE
    # the last model is at step 29: stale once older than max_model_age − T (≤ 2 periods)
    assert reasons[31] == StopReason.NONE and reasons[32] == StopReason.STALE_MODEL
    assert outs[-1].status.command.mode == Mode.STOPPED


def test_a_future_stamped_model_is_dropped_and_the_arm_brakes_within_max_age():
    """Issue 13 defect 1: a +1000 s stamp switched the stale stop off for good."""
    loop = _loop()

    def model(t):
        k = round((t - T0) / T)
        return _far(t + 1000.0) if k >= 20 else _far(t)

    outs = _run(loop, 40, model_at=model)
    k_stop = next(k for k, o in enumerate(outs) if k >= 20 and o.status.stop_reason)
    assert outs[k_stop].status.stop_reason == StopReason.STALE_MODEL
    assert (k_stop - 19) * T <= GateParams().max_model_age + 1e-9
    assert dict(outs[-1].status.drops)["model_future"] == 20


@pytest.mark.parametrize(
    ("bad", "reason"),
    [
        (dict(velocities=[[1e9, 0, 0]]), "model_speed"),
        (dict(radii=[2.0]), "model_radius"),
        (dict(centers=[[700e3, 0, 0]]), "model_position"),
    ],
)
def test_an_implausible_model_is_dropped_by_reason(bad, reason):
    """Issue 13 defect 2: v = 1e9 m/s put the person 730 km away while the arm drove in."""
    loop = _loop()

    def model(t):
        base = dict(centers=[[0.4, 0.0, 0.3]], radii=[0.05], velocities=[[0.0, 0, 0]], stamp=t)
        return HumanModel(**{**base, **bad})

    outs = _run(loop, 10, model_at=model)
    assert all(o.status.stop_reason == StopReason.NO_MODEL for o in outs)
    assert dict(outs[-1].status.drops) == {reason: 10}


def test_the_sphere_count_is_checked_before_decoding():
    loop = _loop()
    assert loop.model_size(1000, 1) == "model_size"
    assert loop.model_size(20, 1) is None


def test_from_an_out_of_limit_joint_state_commands_stay_within_velocity_and_acceleration():
    """Issue 13 defect 4: joint 1 at its upper limit + 0.1 rad gave 11 commands at 2·v_max."""
    q_out = Q0.copy()
    q_out[0] = LIM.upper[0] + 0.1
    outs = _run(_loop(shield="tracked"), 60, arm=_Arm(q_out))
    _assert_within_limits(outs, q_out)
    assert outs[-1].q[0] <= LIM.upper[0] + 1e-9  # brought back inside


def test_a_jumping_joint_reading_is_dropped():
    loop = _loop()

    def js(k, arm):
        return arm.q + (np.array([0.5, 0, 0, 0, 0, 0]) if k == 20 else 0.0)

    outs = _run(loop, 30, js_at=js)
    assert dict(outs[-1].status.drops) == {"joint_jump": 2}  # the jump out and back
    _assert_within_limits(outs)


class _Faulty:
    name, period = "faulty", T

    def __init__(self) -> None:
        self.inner = make_controller("clikfr", ELFIN, {}, period=T, delay_samples=2)
        self.k = 0

    def reset(self, state):
        self.inner.reset(state)

    def step(self, state, obstacles, reference):
        self.k += 1
        if self.k % 7 == 0:
            raise RuntimeError("solver exploded")
        cmd = self.inner.step(state, obstacles, reference)
        return cmd if self.k % 11 else Command(q=np.full(6, np.nan), dq=np.zeros(6))


def test_controller_errors_brake_the_period_and_are_counted_apart_from_fallbacks():
    loop = AvoidanceLoop(ELFIN, _Faulty(), Task(goals=(_goal(),)), period=T, delay_samples=2)
    outs = _run(loop, 40)
    errs = [o for o in outs if o.status.stop_reason == StopReason.CONTROLLER_ERROR]
    assert len(errs) == outs[-1].status.controller_errors >= 5
    assert outs[-1].status.fallbacks == 0
    _assert_within_limits(outs)


def _incoming(t: float, speed: float = 1.5) -> HumanModel:
    """A sphere coming at the forearm from +x faster than the arm can dodge (on T0's clock)."""
    c_arm = ELFIN.state(Q0).capsule_segments[1].mean(axis=0)
    start = c_arm + np.array([0.6, 0.0, 0.0])
    v = np.array([-speed, 0.0, 0.0])
    return HumanModel(centers=[start + v * (t - T0)], radii=[0.06], velocities=[v], stamp=t)


@pytest.mark.parametrize("evade", [True, False])
@pytest.mark.parametrize(
    ("mode", "speed"), [("tracked", 1.5), ("worst_case", 1.5), ("tracked", 0.3)]
)
def test_every_published_command_is_verified_or_the_fail_safe_braking(mode, speed, evade):
    """The node never publishes an unverified command: each is the controller's or an
    evasive one, re-verified here by a fresh shield on the same inputs, or exactly
    brake_step of the last one (the verified fail-safe)."""
    ctrl = make_controller("clikfr", ELFIN, {}, period=T, delay_samples=2)
    params = ShieldParams(mode=mode, evade=evade)
    loop = AvoidanceLoop(ELFIN, ctrl, Task(goals=(_goal(),), duration=2.0), period=T,
                         delay_samples=2, shield=params)  # fmt: skip

    def person(t: float) -> HumanModel:
        return _incoming(t, speed)

    outs = _run(loop, 60, model_at=person)
    judge = Shield(ELFIN, LIM, T, 2, params)
    q_prev, v_prev = Q0, np.zeros(6)
    sent: list[np.ndarray] = []
    states = []
    for k, o in enumerate(outs):
        st = o.status
        states.append(st.shield)
        if st.shield in (ShieldState.VERIFIED, ShieldState.EVADING):
            hist = sent[-judge.sent_needed :] or [Q0]
            hist = [hist[0]] * (judge.sent_needed - len(hist)) + hist
            now = T0 + k * T
            assert judge.check(now, hist, o.q, o.dq, person(now)).verified, k
        else:
            qb, _ = brake_step(q_prev, v_prev, LIM, T)
            np.testing.assert_allclose(o.q, qb, atol=1e-12)
        q_prev, v_prev = o.q, o.dq
        sent.append(o.q)
    _assert_within_limits(outs)
    assert ShieldState.INTERVENING in states or ShieldState.EVADING in states
    assert (ShieldState.EVADING in states) == (outs[-1].status.shield_evasions > 0)
    if not evade:
        assert ShieldState.EVADING not in states
    elif speed < 1.0:  # slow enough to dodge: the shield evades instead of only braking
        assert ShieldState.EVADING in states
    assert outs[-1].status.shield_interventions + outs[-1].status.shield_evasions > 0
    assert math.isfinite(outs[0].status.shield_clearance)


@pytest.mark.parametrize("controller", ["clikfr"])
def test_a_warm_up_leaves_the_controller_as_if_new(controller):
    task = Task(goals=(_goal(),), duration=2.0)
    fresh = _loop(controller=controller)
    warmed_ctrl = make_controller(controller, ELFIN, {}, period=T, delay_samples=2)
    assert warm_up(ELFIN, warmed_ctrl, task, period=T, delay_samples=2) > 0.0
    warmed = AvoidanceLoop(ELFIN, warmed_ctrl, task, period=T, delay_samples=2,
                           shield=ShieldParams(mode="off"))  # fmt: skip
    a = [o.q for o in _run(fresh, 20)]
    b = [o.q for o in _run(warmed, 20)]
    np.testing.assert_allclose(b, a, atol=1e-9)
