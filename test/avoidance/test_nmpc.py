"""NMPC controller: symbolic model = robot model, plan constraints, delay model, fallbacks."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from hrc_avoidance.errors import InvalidParameter
from hrc_avoidance.interface import ArmState, Mode
from hrc_avoidance.nmpc import InvalidNmpcParameter, NmpcController, NmpcParams, make_nmpc
from hrc_avoidance.nmpc.symbolic import (
    Chain,
    capsule_endpoints,
    fk_all,
    segment_sphere_sq_distance,
)
from hrc_kinematics.geometry import capsule_plane, capsule_sphere
from hrc_kinematics.transforms import homogeneous, rpy_to_matrix
from hrc_sim.arm import ArmLimits, DelayedArm

from hrc_kinematics import HumanModel, LinePoseReference, Plane, load_robot

ELFIN = load_robot("elfin5")
T_S = 1.0 / 30.0


def _elfin_task() -> tuple[np.ndarray, LinePoseReference]:
    """A reachable straight line with the tool pointing down (0.78 m in 2 s)."""
    T0 = homogeneous(rpy_to_matrix([np.pi, 0, 0]), [-0.45, -0.2, 0.3])
    T1 = homogeneous(rpy_to_matrix([np.pi, 0, 0]), [0.1, -0.5, 0.3])
    ik = ELFIN.ik(T0)
    assert ik.success
    return ik.q, LinePoseReference(T0, T1, 2.0)


def _controller(**kw: object) -> NmpcController:
    kw.setdefault("codegen", False)  # tests use the CasADi VM; codegen is tested on its own
    # A loaded 2-core machine must not turn a solve into an overrun: the budget tests set
    # their own budget; every other test gets a generous one (the VM is ~10× slower than C).
    kw.setdefault("time_budget_s", 1.0)
    return NmpcController(ELFIN, NmpcParams(**kw))  # type: ignore[arg-type]


def _sphere_on_path(ref: LinePoseReference, t: float) -> np.ndarray:
    return ref.sample(t).pose[:3, 3] + np.array([0.0, 0.0, 0.02])


@pytest.mark.parametrize("name", ["elfin5", "elfin5_thesis", "planar3"])
def test_symbolic_fk_and_capsules_equal_the_robot_model_at_random_q(name: str) -> None:
    robot = load_robot(name)
    chain = Chain.from_robot(robot)
    q = ca.SX.sym("q", robot.n)
    frames = fk_all(chain, q)
    ends = capsule_endpoints(chain, frames)
    f = ca.Function("f", [q], [*frames, *[ca.horzcat(a, b).T for a, b in ends]])
    rng = np.random.default_rng(7)
    for _ in range(10):
        qq = robot.random_q(rng)
        out = [np.array(x) for x in f(qq)]
        np.testing.assert_allclose(np.array(out[: robot.n + 2]), robot.fk_all(qq), atol=1e-12)
        np.testing.assert_allclose(
            np.array(out[robot.n + 2 :]),
            robot.capsule_segments(qq)[list(robot.moving_capsules)],  # no rows for link 0
            atol=1e-12,
        )


def test_squared_segment_distance_matches_geometry_and_has_a_continuous_gradient() -> None:
    a, b, c = ca.SX.sym("a", 3), ca.SX.sym("b", 3), ca.SX.sym("c", 3)
    d2 = segment_sphere_sq_distance(a, b, c)
    f = ca.Function("f", [a, b, c], [d2, ca.gradient(d2, c)])
    rng = np.random.default_rng(3)
    A, B = np.zeros(3), np.array([1.0, 0.0, 0.0])
    for _ in range(50):
        C = rng.uniform(-1, 2, 3)
        ref = capsule_sphere(A[None], B[None], np.zeros(1), C[None], np.zeros(1)).distance[0, 0]
        assert float(f(A, B, C)[0]) == pytest.approx(ref**2, abs=1e-12)
    # across the clamp at t = 1 the gradient is continuous (C¹): both sides → 2(c − b)
    left = np.array(f(A, B, [1.0 - 1e-7, 0.3, 0.0])[1]).ravel()
    right = np.array(f(A, B, [1.0 + 1e-7, 0.3, 0.0])[1]).ravel()
    np.testing.assert_allclose(left, right, atol=1e-5)


def test_predicted_plan_keeps_distance_and_joint_limits_near_a_moving_sphere() -> None:
    q0, ref = _elfin_task()
    ctrl = _controller(horizon=9, delay_steps=2)
    arm = DelayedArm(q0, ArmLimits.from_robot(ELFIN), period=T_S, delay=2)
    ctrl.reset(arm.state)
    v = np.array([-0.3, 0.0, 0.0])
    c0 = _sphere_on_path(ref, 1.0) - v * 1.0  # crosses the path at t = 1 s
    lim = ELFIN.limits
    checked = 0
    for _ in range(45):
        st = arm.state
        hm = HumanModel(centers=[c0 + v * st.t], radii=[0.05], velocities=[v], stamp=st.t)
        cmd = ctrl.step(st, hm, ref)
        assert cmd.info["qp_success"], cmd.info["qp_status"]
        plan, fixed = cmd.info["plan"], cmd.info["fixed_states"]
        off = ctrl.problem.offsets  # the knots: N_p samples, then every coarse_factor-th
        assert len(plan) == off[-1] == 9 + ctrl.params.coarse_steps * ctrl.params.coarse_factor
        if cmd.info["max_slack_m"] < 1e-6:  # rows hard-satisfied: check them independently
            for i, qi in zip(off, plan[off - 1], strict=True):
                t_i = st.t + (2 + i) * T_S
                seg = ELFIN.capsule_segments(qi)
                d = capsule_sphere(
                    seg[:, 0], seg[:, 1], ELFIN.capsule_radii, hm.predicted_centers(t_i), hm.radii
                )
                assert d.distance.min() >= ctrl.params.sphere_margin_m - 2e-3
            # tail rows: x_N also clear of where the sphere will be after the horizon: every
            # tail_s/L, the last point where its path comes nearest (tail_lookahead_s)
            prm, t_n = ctrl.params, st.t + (2 + len(plan)) * T_S
            seg = ELFIN.capsule_segments(plan[-1])
            tail = cmd.info["tail_centers"]
            assert tail.shape == (prm.tail_points, 1, 3)
            for j in range(1, prm.tail_points + 1):
                c = hm.predicted_centers(t_n + prm.tail_s * j / prm.tail_points)
                if j < prm.tail_points:
                    np.testing.assert_allclose(tail[j - 1], c, atol=1e-9)
                else:  # on the sphere's path, tail_s … tail_lookahead_s after t_N
                    tau = ((tail[j - 1] - hm.predicted_centers(t_n)) @ v)[0] / (v @ v)
                    assert prm.tail_s - 1e-9 <= float(tau) <= prm.tail_lookahead_s + 1e-9
                    c = tail[j - 1]
                d = capsule_sphere(seg[:, 0], seg[:, 1], ELFIN.capsule_radii, c, hm.radii)
                assert d.distance.min() >= prm.sphere_margin_m - 2e-3
            checked += 1
        # per sample over the N_p fine steps; over the knots with each step's length after
        xs = np.vstack([fixed, plan[:9]])
        vel, acc = np.diff(xs, axis=0) / T_S, np.diff(xs, 2, axis=0) / T_S**2
        assert np.all(plan >= lim.lower - 1e-9) and np.all(plan <= lim.upper + 1e-9)
        # DAQP's tolerance: up to ~1e-6 rad per sample (the clamp guarantees the command)
        assert np.all(np.abs(vel) <= lim.velocity + 1e-4)
        assert np.all(np.abs(acc) <= lim.acceleration + 1e-3)
        _assert_knots_within_limits(ctrl, fixed, plan)
        arm.step(cmd.q)
    assert checked > 30
    assert arm.clamp_events == 0  # the arm never had to limit an NMPC command


def _assert_knots_within_limits(ctrl: NmpcController, fixed: np.ndarray, plan: np.ndarray) -> None:
    """The plan at its knots: |Δx| ≤ v_max·dt_i, |Δv| ≤ a_max·(dt_i + dt_{i−1})/2."""
    lim, prob = ELFIN.limits, ctrl.problem
    knots = np.vstack([fixed, plan[prob.offsets - 1]])
    dts = np.concatenate([[T_S], prob.dts])
    v = np.diff(knots, axis=0) / dts[:, None]
    assert np.all(np.abs(v[1:]) <= lim.velocity + 1e-4)
    mid = 0.5 * (dts[1:] + dts[:-1])
    assert np.all(np.abs(np.diff(v, axis=0)) <= lim.acceleration * mid[:, None] + 1e-4)


@pytest.mark.parametrize("delay", [0, 1, 2])
def test_predicted_states_equal_the_delayed_arm_when_nothing_moves(delay: int) -> None:
    q0, ref = _elfin_task()
    ctrl = _controller(horizon=9, delay_steps=delay)
    arm = DelayedArm(q0, ArmLimits.from_robot(ELFIN), period=T_S, delay=delay)
    ctrl.reset(arm.state)
    static = HumanModel(centers=[[0.5, 0.5, 1.5]], radii=[0.05])  # far away, not moving
    for _ in range(12):  # get moving
        arm.step(ctrl.step(arm.state, static, ref).q)
    cmd = ctrl.step(arm.state, static, ref)
    plan, fixed = cmd.info["plan"], cmd.info["fixed_states"]
    plan = plan[: ctrl.params.horizon]  # the fine steps (per sample; coarse knots after them)
    # open loop: send the plan; the arm's actual states must be x_1 … x_N, τ_d samples later
    states = [arm.step(u).q for u in plan]
    assert arm.clamp_events == 0  # the arm applied the plan unchanged
    v_end = plan[-1] - plan[-2]
    states += [arm.step(plan[-1] + v_end * (j + 1)).q for j in range(delay)]  # flush the delay
    if delay >= 1:  # the fixed state x_0 is the arm's position after the commands in flight
        np.testing.assert_allclose(states[delay - 1], fixed[1], atol=1e-12)
    np.testing.assert_allclose(np.array(states[delay : delay + len(plan)]), plan, atol=1e-12)


@pytest.mark.parametrize("fallback", ["brake", "clikfr"])
def test_forced_qp_failure_falls_back_and_commands_stay_within_limits(fallback: str) -> None:
    q0, ref = _elfin_task()
    ctrl = _controller(horizon=9, delay_steps=2, fallback=fallback)
    arm = DelayedArm(q0, ArmLimits.from_robot(ELFIN), period=T_S, delay=2)
    ctrl.reset(arm.state)
    empty = HumanModel()
    for _ in range(20):  # moving at speed
        arm.step(ctrl.step(arm.state, empty, ref).q)
    # from now on DAQP gets one active-set iteration: a real solver failure every step
    failing = _controller(horizon=9, delay_steps=2, qp_max_iter=1)
    ctrl.problem._qp = failing.problem._qp
    lim, modes, kinds = ELFIN.limits, [], []
    for k in range(30):
        cmd = ctrl.step(arm.state, empty, ref)
        assert not cmd.info["qp_success"] and cmd.info["qp_status"] == "iteration limit"
        assert cmd.fallbacks == k + 1 == sum(ctrl.fallback_counts.values())
        modes.append(cmd.mode)
        kinds.append(cmd.info["fallback_kind"])
        x_1, x0 = cmd.info["fixed_states"]
        assert np.all(np.abs(cmd.q - x0) <= lim.velocity * T_S + 1e-12)
        assert np.all(np.abs(cmd.q - 2 * x0 + x_1) <= lim.acceleration * T_S**2 + 1e-12)
        assert np.all(cmd.q >= lim.lower) and np.all(cmd.q <= lim.upper)
        arm.step(cmd.q)
    assert kinds[:8] == ["shifted_plan"] * 8  # first: the rest of the last solved plan
    assert modes[0] is Mode.FULL_POSE
    if fallback == "brake":  # then a controlled stop
        assert kinds[8:] == ["brake"] * 22
        assert Mode.STOPPING in modes and modes[-1] is Mode.STOPPED
        assert np.allclose(arm.state.dq, 0.0, atol=1e-9)
    else:  # then CLIKFR steps: the arm keeps following the line
        assert kinds[8:] == ["clikfr"] * 22 and Mode.STOPPING not in modes
        err = np.linalg.norm(ELFIN.fk(arm.state.q)[:3, 3] - ref.sample(arm.state.t).pose[:3, 3])
        assert err < 0.05
    assert arm.clamp_events == 0


def test_over_budget_solves_are_discarded_and_counted() -> None:
    q0, ref = _elfin_task()
    ctrl = _controller(horizon=4, delay_steps=0, time_budget_s=1e-9, fallback="brake")
    arm = DelayedArm(q0, ArmLimits.from_robot(ELFIN), period=T_S, delay=0)
    ctrl.reset(arm.state)
    for _ in range(5):
        cmd = ctrl.step(arm.state, HumanModel(), ref)
        assert cmd.info["over_budget"] and cmd.info["fallback"] == "brake (over budget)"
        np.testing.assert_allclose(cmd.q, q0)  # at rest: braking = stay
        arm.step(cmd.q)
    assert ctrl.fallbacks == 5 == ctrl.fallback_counts["brake"]


@pytest.mark.parametrize("clock", ["wall", "thread"])
def test_the_budget_is_measured_on_the_chosen_clock(clock: str) -> None:
    q0, ref = _elfin_task()
    ctrl = _controller(horizon=4, budget_clock=clock)
    st = ArmState(q0, np.zeros(ELFIN.n), 0.0)
    ctrl.reset(st)
    cmd = ctrl.step(st, HumanModel(), ref)
    expected = cmd.info["solve_cpu_s"] if clock == "thread" else cmd.solve_time_s
    assert cmd.info["budget_clock"] == clock and cmd.info["budget_time_s"] == expected > 0.0
    assert not cmd.info["over_budget"] and ctrl.fallbacks == 0
    ctrl.budget_s = 1e-9  # a real overrun of the solver itself counts on either clock
    assert ctrl.step(st, HumanModel(), ref).info["over_budget"] and ctrl.fallbacks == 1


def test_offline_runs_time_the_nmpc_budget_on_the_thread_clock() -> None:
    from hrc_sim.runner import OFFLINE_PARAMS

    assert NmpcParams().budget_clock == "wall"  # the ROS node's default
    assert NmpcParams.from_mapping(OFFLINE_PARAMS["nmpc"]).budget_clock == "thread"


@pytest.mark.parametrize("fallback", ["brake", "clikfr"])
def test_shifted_plan_is_not_followed_into_a_sphere_that_appeared(fallback: str) -> None:
    q0, ref = _elfin_task()
    ctrl = _controller(horizon=9, delay_steps=0, fallback=fallback)
    arm = DelayedArm(q0, ArmLimits.from_robot(ELFIN), period=T_S, delay=0)
    ctrl.reset(arm.state)
    for _ in range(15):
        cmd = ctrl.step(arm.state, HumanModel(), ref)
        arm.step(cmd.q)
    plan = cmd.info["plan"]
    seg = ELFIN.capsule_segments(plan[ctrl.params.horizon - 1])
    # on the tool at the end of the plan's fine steps (the window a fallback is scored on)
    blocker = HumanModel(centers=[seg[2, 1]], radii=[0.05])
    ctrl.force_failure = True
    cmd = ctrl.step(arm.state, blocker, ref)
    assert cmd.info["fallback"] == f"{fallback} (forced)"
    assert (cmd.mode is Mode.STOPPING) == (fallback == "brake")


def test_plane_rows_keep_every_capsule_on_the_robot_side() -> None:
    q0, ref = _elfin_task()
    y_plane = -0.35  # the goal (y = −0.5) lies behind a wall at y = −0.35
    wall = Plane(normal=np.array([0.0, 1.0, 0.0]), offset=-y_plane)
    ctrl = _controller(horizon=9, delay_steps=0)
    arm = DelayedArm(q0, ArmLimits.from_robot(ELFIN), period=T_S, delay=0)
    ctrl.reset(arm.state)
    d_min = np.inf
    for _ in range(90):
        cmd = ctrl.step(arm.state, HumanModel(planes=(wall,)), ref)
        arm.step(cmd.q)
        seg = ELFIN.capsule_segments(arm.state.q)
        d_min = min(
            d_min, capsule_plane(seg[:, 0], seg[:, 1], ELFIN.capsule_radii, wall).distance.min()
        )
    assert d_min >= ctrl.params.plane_margin_m - 2e-3
    assert ELFIN.fk(arm.state.q)[1, 3] > y_plane  # it stopped short of the goal


def test_codegen_path_compiles_once_caches_and_equals_the_vm(tmp_path: object) -> None:
    planar = load_robot("planar3")
    prm = dict(horizon=4, delay_steps=1, max_spheres=2, max_planes=1)
    vm = NmpcController(planar, NmpcParams(codegen=False, **prm))
    cg = NmpcController(planar, NmpcParams(codegen=True, cache_dir=str(tmp_path), **prm))
    assert cg.problem.codegen_used and not vm.problem.codegen_used
    libs = list(tmp_path.iterdir())  # type: ignore[attr-defined]
    assert len(libs) == 1 and libs[0].suffix == ".so"
    again = NmpcController(planar, NmpcParams(codegen=True, cache_dir=str(tmp_path), **prm))
    assert again.problem.codegen_used and list(tmp_path.iterdir()) == libs  # type: ignore[attr-defined]
    rng = np.random.default_rng(0)
    w, p = rng.normal(size=vm.problem.nw), rng.normal(size=vm.problem._fn_sx.size1_in(1))
    for a, b in zip(vm.problem.qp_data(w, p), cg.problem.qp_data(w, p), strict=True):
        np.testing.assert_allclose(np.array(a), np.array(b), rtol=1e-12, atol=1e-12)


def test_parameters_are_validated_with_typed_errors() -> None:
    with pytest.raises(InvalidNmpcParameter, match="horizon"):
        NmpcParams(horizon=0)
    with pytest.raises(InvalidParameter, match="qp_solver"):
        NmpcParams(qp_solver="osqp")
    with pytest.raises(InvalidNmpcParameter, match="unknown"):
        make_nmpc(ELFIN, {"horizn": 9}, T_S, 0)
    with pytest.raises(InvalidNmpcParameter, match="pose_weights"):
        NmpcController(ELFIN, NmpcParams(pose_weights=(1.0, 2.0), codegen=False))
    ctrl = make_nmpc(ELFIN, {"codegen": False}, 0.05, 2)
    assert (ctrl.params.horizon, ctrl.params.delay_steps, ctrl.period) == (9, 2, 0.05)
    with pytest.raises(InvalidNmpcParameter, match="state"):
        ctrl.step(ArmState(np.zeros(5), np.zeros(5), 0.0), HumanModel(), _elfin_task()[1])


@pytest.mark.parametrize(
    ("scenario", "speed_mm_s"),
    [
        ("planar3_dynamic_sphere_nmpc", None),
        ("elfin5_dynamic_sphere_nmpc", None),
        ("elfin5_dynamic_headon", 1000.0),
        # 0.5 m away at 3 m/s: the coarse knots' rows against the receding sphere pulled
        # the arm back into it (−35 mm) before they were dropped (NmpcController._receding)
        ("elfin5_dynamic_headon", 3000.0),
    ],
)
def test_closed_loop_runs_keep_separation_and_reference_time(
    scenario: str, speed_mm_s: float | None
) -> None:
    from hrc_sim.runner import arm_limits, run_scenario
    from hrc_sim.scenarios import load_scenario

    sc = load_scenario(scenario)
    if speed_mm_s is not None:
        sc = sc.with_overrides(speed_mm_s=speed_mm_s, delay_samples=2)
    robot = load_robot(sc.robot)
    params = dict(
        sc.controllers.get("nmpc", {}), codegen=False, joint_limits=arm_limits(robot, sc)
    )
    ctrl = make_nmpc(robot, params, sc.period_s, sc.delay_samples)
    m = run_scenario(sc, ctrl, robot=robot).metrics
    assert m.reached and m.normalized_time is not None and m.normalized_time <= 1.3
    assert m.min_distance_m >= 0.0
    assert m.limit_violations == 0 and m.clamp_events == 0


def test_only_the_closest_spheres_and_planes_fill_the_fixed_slots() -> None:
    q0, ref = _elfin_task()
    ctrl = _controller(max_spheres=2, max_planes=1)
    st = ArmState(q0, np.zeros(ELFIN.n), 0.0)
    ctrl.reset(st)
    tool = ELFIN.fk(q0)[:3, 3]
    far = [tool + np.array([0.0, 0.0, 2.0]), tool + np.array([0.0, 2.0, 0.0])]
    near = [tool + np.array([0.2, 0.0, 0.0]), tool + np.array([0.0, 0.0, 0.25])]
    walls = (Plane(np.array([0.0, 0.0, 1.0]), 5.0), Plane(np.array([0.0, 0.0, 1.0]), 0.1))
    hm = HumanModel(
        centers=[far[0], near[0], far[1], near[1]], radii=np.full(4, 0.05), planes=walls
    )
    data = ctrl._data(st, ctrl._fixed_states(st, q0), hm, ref)
    np.testing.assert_allclose(data.centers[0], np.array(near))
    assert data.sphere_active.all() and data.plane_active.all()
    assert data.plane_offsets[0] == pytest.approx(0.1)


class _FailingWindow:
    """The real NMPC, with its solves failing (or overrunning) for steps [k0, k1) of a run."""

    name = "nmpc"

    def __init__(self, ctrl: NmpcController, k0: int, k1: int, how: str) -> None:
        self.ctrl, self.k0, self.k1, self.how = ctrl, k0, k1, how
        self.period, self.k, self.budget = ctrl.period, 0, ctrl.budget_s

    def reset(self, state: ArmState) -> None:
        self.k = 0
        self.ctrl.reset(state)

    def step(self, state: ArmState, obstacles: HumanModel, reference: object) -> object:
        inside = self.k0 <= self.k < self.k1
        if self.how == "failure":
            self.ctrl.force_failure = inside
        else:  # every solve of the window takes longer than the budget
            self.ctrl.budget_s = 1e-9 if inside else self.budget
        self.k += 1
        cmd = self.ctrl.step(state, obstacles, reference)  # type: ignore[arg-type]
        assert cmd.info["fallback"] != "" if inside else cmd.info["fallback"] == ""
        return cmd


@pytest.mark.parametrize(
    ("speed_mm_s", "k0", "k1", "how"),
    [
        (750.0, 22, 32, "failure"),  # the worst 10-step window of a scan at 750 mm/s
        (1000.0, 16, 1000, "failure"),  # every solve fails from 0.53 s on (the worst start)
        (1000.0, 16, 26, "overrun"),
    ],
)
def test_failing_solves_during_a_headon_pass_are_caught_by_the_clikfr_fallback(
    speed_mm_s: float, k0: int, k1: int, how: str
) -> None:
    """Shifted plan → brake gave −8 … −83 mm at 750–1000 mm/s (nmpc/README.md)."""
    from hrc_sim.runner import arm_limits, between_samples_min_distance, run_scenario
    from hrc_sim.scenarios import load_scenario

    sc = load_scenario("elfin5_dynamic_headon").with_overrides(
        speed_mm_s=speed_mm_s, delay_samples=2
    )
    lim = arm_limits(ELFIN, sc)
    params = dict(codegen=False, joint_limits=lim, budget_clock="thread")
    ctrl = make_nmpc(ELFIN, params, sc.period_s, sc.delay_samples)
    res = run_scenario(sc, _FailingWindow(ctrl, k0, k1, how), robot=ELFIN)
    m = res.metrics
    counts = ctrl.fallback_counts
    assert sum(counts.values()) == m.fallbacks == min(k1, m.steps) - k0
    assert m.limit_violations == 0 and m.clamp_events == 0  # commands within limits
    d_min = min(m.min_distance_m, between_samples_min_distance(res, 5))
    assert counts["clikfr"] > 0 and counts["brake"] == 0
    assert d_min >= 0.0 and m.reached


def test_with_every_solve_failing_the_nmpc_commands_what_clikfr_alone_would() -> None:
    from hrc_avoidance.controllers import make_controller

    q0, ref = _elfin_task()
    lim = ArmLimits.from_robot(ELFIN)
    nmpc = _controller(horizon=4, delay_steps=2)
    nmpc.force_failure = True
    # the bare NMPC has no goal recovery: nor this CLIKFR (its re-plan during the task differs)
    clik = make_controller("clikfr", ELFIN, {"recovery": False}, period=T_S, delay_samples=2)
    arms = [DelayedArm(q0, lim, period=T_S, delay=2) for _ in range(2)]
    nmpc.reset(arms[0].state)
    clik.reset(arms[1].state)
    v = np.array([-0.3, 0.0, 0.0])
    c0 = _sphere_on_path(ref, 1.0) - v * 1.0
    modes = set()
    for _ in range(45):
        t = arms[0].state.t
        hm = HumanModel(centers=[c0 + v * t], radii=[0.05], velocities=[v], stamp=t)
        a = nmpc.step(arms[0].state, hm, ref)
        b = clik.step(arms[1].state, hm, ref)
        assert a.info["fallback_kind"] == "clikfr"
        np.testing.assert_allclose(a.q, b.q, atol=1e-9)  # synced memory = CLIKFR's own
        modes.add(b.mode)
        for arm, cmd in zip(arms, (a, b), strict=True):
            arm.step(cmd.q)
    assert Mode.POSITION_ONLY in modes  # the sphere rows were active on the way


def test_a_budget_tighter_than_the_solver_keeps_the_headon_pass_safe() -> None:
    """0.5 ms of CPU per solve (the VM needs more): most steps take the fallback chain."""
    from hrc_sim.runner import arm_limits, between_samples_min_distance, run_scenario
    from hrc_sim.scenarios import load_scenario

    sc = load_scenario("elfin5_dynamic_headon").with_overrides(speed_mm_s=1000.0, delay_samples=2)
    params = dict(
        codegen=False,
        joint_limits=arm_limits(ELFIN, sc),
        budget_clock="thread",
        time_budget_s=5e-4,
    )
    ctrl = make_nmpc(ELFIN, params, sc.period_s, sc.delay_samples)
    res = run_scenario(sc, ctrl, robot=ELFIN)
    m = res.metrics
    assert m.fallbacks > m.steps // 2 and ctrl.fallback_counts["clikfr"] > 0
    assert min(m.min_distance_m, between_samples_min_distance(res, 5)) >= 0.0
    assert m.reached and m.limit_violations == 0 and m.clamp_events == 0


def test_tail_rows_are_the_last_step_against_later_sphere_positions() -> None:
    """tail_points = L adds L·m·K sphere rows (step N's slack); 0 gives the old problem."""
    with_tail, without = (
        _controller(horizon=4, tail_points=3),
        _controller(horizon=4, tail_points=0),
    )
    m, K, N = with_tail.problem.m, with_tail.problem.K, with_tail.problem.N
    assert N == 4 + with_tail.params.coarse_steps
    assert with_tail.problem.n_rows_sph == (N + 3) * m * K
    assert without.problem.n_rows_sph == N * m * K
    assert np.all(with_tail.problem._sph_step[N * m * K :] == N - 1)
    with pytest.raises(InvalidNmpcParameter):
        NmpcParams(tail_points=-1)


def test_the_last_tail_point_is_where_a_slow_spheres_path_comes_nearest() -> None:
    """tail_lookahead_s: a 0.3 m/s sphere over the tool 0.8 s after t_N is seen there."""
    q0, _ = _elfin_task()
    v = np.array([0.0, -0.3, 0.0])
    for look in (1.2, 0.0):
        ctrl = _controller(horizon=4, tail_lookahead_s=look)
        ctrl.reset(ArmState(q0, np.zeros(6), 0.0))
        t_n = (ctrl.params.delay_steps + ctrl.problem.offsets[-1]) * T_S  # the last knot
        tool = ELFIN.fk(q0)[:3, 3]
        c0 = tool + np.array([0.0, 0.0, 0.1]) - v * (t_n + 0.8)  # over the tool at t_N + 0.8 s
        hm = HumanModel(centers=[c0], radii=[0.05], velocities=[v], stamp=0.0)
        still = LinePoseReference(ELFIN.fk(q0), ELFIN.fk(q0), 1.0)  # hold: x_N ≈ q0
        tail = ctrl.step(ArmState(q0, np.zeros(6), 0.0), hm, still).info["tail_centers"]
        tau = float((tail[-1, 0] - c0) @ v / (v @ v)) - t_n
        if look:
            assert abs(tau - 0.8) <= 0.05 + 1e-9
        else:
            assert tau == pytest.approx(ctrl.params.tail_s)
    with pytest.raises(InvalidNmpcParameter):
        NmpcParams(tail_lookahead_s=-1.0)


def test_coarse_steps_extend_the_horizon_in_time_with_rows_scaled_to_each_step() -> None:
    """9 steps of T, then 4 of 3T: the plan reaches 21 samples (0.7 s) with 13 steps."""
    ctrl = _controller(horizon=9, coarse_steps=4, coarse_factor=3)
    prob = ctrl.problem
    assert prob.N == 13 and list(prob.offsets) == [*range(1, 10), 12, 15, 18, 21]
    n = prob.n
    v_rows = prob.ubg_const[: prob.N * n].reshape(prob.N, n)
    a_rows = prob.ubg_const[prob.N * n : 2 * prob.N * n].reshape(prob.N, n)
    v, a = ELFIN.limits.velocity, ELFIN.limits.acceleration
    np.testing.assert_allclose(v_rows[:9], np.tile(v * T_S, (9, 1)))
    np.testing.assert_allclose(v_rows[9:], np.tile(v * 3 * T_S, (4, 1)))  # |Δx| ≤ v·3T
    np.testing.assert_allclose(a_rows[:9], np.tile(a * T_S**2, (9, 1)))
    np.testing.assert_allclose(a_rows[9], a * T_S * 2 * T_S)  # knot between T and 3T
    np.testing.assert_allclose(a_rows[10:], np.tile(a * T_S * 3 * T_S, (3, 1)))
    uniform = _controller(horizon=9, coarse_steps=0)
    assert uniform.problem.N == 9 and list(uniform.problem.offsets) == list(range(1, 10))
    # the per-sample plan is linear between knots, through them
    q0, ref = _elfin_task()
    ctrl.reset(ArmState(q0, np.zeros(6), 0.0))
    for _ in range(3):
        cmd = ctrl.step(ArmState(q0, np.zeros(6), 0.0), HumanModel(), ref)
    plan = cmd.info["plan"]
    assert plan.shape == (21, 6)
    for k0 in (9, 12, 15, 18):  # knots at samples k0 and k0 + 3: plan index k−1
        lo, hi = plan[k0 - 1], plan[k0 + 2]
        np.testing.assert_allclose(plan[k0], lo + (hi - lo) / 3, atol=1e-12)
        np.testing.assert_allclose(plan[k0 + 1], lo + 2 * (hi - lo) / 3, atol=1e-12)
    for bad in ({"coarse_steps": -1}, {"coarse_factor": 0}, {"coarse_steps": 1.5}):
        with pytest.raises(InvalidNmpcParameter):
            NmpcParams(**bad)  # type: ignore[arg-type]


def test_the_distance_row_keeps_its_gradient_deep_inside_where_the_squared_row_goes_flat() -> None:
    """√(d² + ε²) − D: value ≈ d − D, slope ≈ 1; (d² − D²)/2D: slope d/D, → −D/2."""
    from hrc_avoidance.nmpc.problem import SPHERE_ROW_EPS_M

    d, D = ca.SX.sym("d"), 0.5
    for form, value, slope in (
        ("distance", np.sqrt(0.05**2 + SPHERE_ROW_EPS_M**2) - D, 0.995),
        ("squared", (0.05**2 - D**2) / (2 * D), 0.1),
    ):
        prob = _controller(horizon=2, coarse_steps=0, sphere_row=form).problem
        row = prob._sphere_row(d**2, D)
        f = ca.Function("f", [d], [row, ca.jacobian(row, d)])
        val, grad = (float(x) for x in f(0.05))
        assert val == pytest.approx(value, abs=1e-12)
        assert grad == pytest.approx(slope, abs=1e-3)
    # so one linearized row asks for −value/slope of motion: 0.45 m (distance), 2.5 m (squared)
    with pytest.raises(InvalidNmpcParameter):
        NmpcParams(sphere_row="cubic")


def test_coarse_knots_keep_only_d_s_for_receding_spheres() -> None:
    """At a coarse knot a sphere moving away from the arm's nearest point keeps d_s, no pad.

    Every row stays on (with none, the plan between fine re-plans ran 4 mm from a slow
    sphere on the planar thesis row); the approaching sphere keeps its speed pad.
    """
    q0, _ = _elfin_task()
    ctrl = _controller(horizon=9, coarse_steps=4)
    ctrl.reset(ArmState(q0, np.zeros(6), 0.0))
    tool = ELFIN.fk(q0)[:3, 3]
    away, toward = np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -0.2])
    hm = HumanModel(  # both 0.5 m above the tool: one rising, one sinking slowly
        centers=[tool + np.array([0.0, 0.0, 0.5]), tool + np.array([0.3, 0.0, 0.5])],
        radii=[0.05, 0.05],
        velocities=[away, toward],
        stamp=0.0,
    )
    x_prev = ctrl._fixed_states(ArmState(q0, np.zeros(6), 0.0), q0)
    data = ctrl._data(ArmState(q0, np.zeros(6), 0.0), x_prev, hm, LinePoseReference(
        ELFIN.fk(q0), ELFIN.fk(q0), 1.0))  # fmt: skip
    pads = data.sphere_pads
    d_s = ctrl.params.sphere_margin_m
    assert pads is not None and pads.shape == (13, ctrl.chain.m, ctrl.problem.K)
    assert np.all(pads[:9, :, :2] > d_s)  # the fine steps: both padded for their speeds
    assert np.all(pads[9:, :, 0] == d_s)  # receding at the coarse knots: d_s only
    assert np.all(pads[9:, :, 1] > d_s)  # approaching: still padded
    lbg, _ = ctrl.problem.row_bounds(data)
    sph = lbg[ctrl.problem.n_rows_lin : ctrl.problem.n_rows_lin + 13 * ctrl.chain.m * 8]
    rows = sph.reshape(13, ctrl.chain.m, 8)
    assert np.all(rows[:, :, :2] == 0.0)  # every row of both spheres on


def test_the_plan_says_which_samples_are_knots() -> None:
    """``info["plan_knots"]``: the N_p fine samples and the coarse steps' ends are knots,
    the samples between them linear; a braking fallback's samples are all real."""
    q0, ref = _elfin_task()
    ctrl = _controller(horizon=9, coarse_steps=4, coarse_factor=3, delay_steps=0)
    arm = DelayedArm(q0, ArmLimits.from_robot(ELFIN), period=T_S, delay=0)
    ctrl.reset(arm.state)
    cmd = ctrl.step(arm.state, HumanModel(), ref)
    knots = cmd.info["plan_knots"]
    assert knots.shape == (len(cmd.info["plan"]),) == (21,)
    assert knots[:9].all() and list(np.flatnonzero(~knots)) == [9, 10, 12, 13, 15, 16, 18, 19]
    ctrl.force_failure = True  # the shifted plan is followed: its knots one sample nearer
    arm.step(cmd.q)
    cmd = ctrl.step(arm.state, HumanModel(), ref)
    assert cmd.info["fallback_kind"] == "shifted_plan"
    assert list(np.flatnonzero(~cmd.info["plan_knots"])) == [8, 9, 11, 12, 14, 15, 17, 18]
    blocker = HumanModel(centers=[ELFIN.fk(arm.state.q)[:3, 3]], radii=[0.05])
    arm.step(cmd.q)
    cmd = ctrl.step(arm.state, blocker, ref)  # the shifted plan runs into it: CLIKFR or brake
    assert cmd.info["fallback_kind"] in ("clikfr", "brake")
    assert cmd.info["plan_knots"].all()
