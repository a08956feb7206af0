"""CLIKFR rows: the sphere row holds the asked distance rate (finite differences), and each row
type changes the motion as intended in a small targeted case."""

import numpy as np
import pytest
from hrc_avoidance.clikfr import CLIKFR, CLIKFRParams, SphereRows, StepContext, solve_weighted_dls
from hrc_avoidance.controllers import make_controller
from hrc_avoidance.errors import InvalidParameter, UnknownController
from hrc_avoidance.interface import ArmState, Mode
from hrc_kinematics.geometry import capsule_sphere
from hrc_kinematics.obstacles import HumanModel, Plane
from hrc_kinematics.trajectory import LinePoseReference

from hrc_kinematics import load_robot


@pytest.fixture(scope="module")
def elfin():
    return load_robot("elfin5")


@pytest.fixture(scope="module")
def planar():
    return load_robot("planar3")


def context(robot, q, centers, radii, vel):
    st = robot.state(q)
    seg = st.capsule_segments
    return StepContext(
        q=q,
        kin=st,
        seg_a=seg[:, 0],
        seg_b=seg[:, 1],
        cap_radii=st.capsule_radii,
        cap_links=np.array([c.link for c in robot.capsules]),
        centers=centers,
        sphere_radii=radii,
        sphere_vel=vel,
        planes=(),
        dq_prev=np.zeros(robot.n),
        lower=robot.limits.lower,
        upper=robot.limits.upper,
        pose_des=st.tool,
        twist_des=np.zeros(6),
    )


def surface(robot, q, c, r):
    st = robot.state(q)
    seg = st.capsule_segments
    return capsule_sphere(seg[:, 0], seg[:, 1], st.capsule_radii, c, r).distance


@pytest.mark.parametrize("seed", range(6))
def test_sphere_row_holds_the_asked_distance_rate_by_finite_differences(elfin, seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.2, 1.2, 6)
    c = rng.uniform([-0.4, -0.4, 0.3], [0.4, 0.4, 0.9], (1, 3))
    v = rng.uniform(-0.3, 0.3, (1, 3))  # moving obstacle, m/s
    r = np.array([0.05])
    gain, clearance = 2.5, 0.02
    m = len(elfin.capsules)
    rows = SphereRows(
        1,
        m,
        center_distance_m=0.0,
        clearance_m=clearance,
        gain=gain,
        alpha=40,
        margin_m=0.05,
        horizon_s=0.3,
        weight=1.0,
        velocity_term="correct",
    )
    A, b = np.zeros((m, 6)), np.zeros(m)
    rows.fill(context(elfin, q, c, r, v), A, b, np.zeros(m), np.zeros(m))
    h = 1e-6
    for j in elfin.moving_capsules:  # every (sphere, capsule) row a joint can change
        dq = np.linalg.pinv(A[j : j + 1]) @ b[j : j + 1]  # any q̇ with A_j q̇ = b_j
        rate = (
            surface(elfin, q + h * dq, c + h * v, r)[j, 0]
            - surface(elfin, q - h * dq, c - h * v, r)[j, 0]
        ) / (2 * h)
        d = surface(elfin, q, c, r)[j, 0]
        asked = gain * (clearance - d)  # δ̇ = K_es (d_s − δ) with d_s = r_cap + r_sph + clearance
        assert rate == pytest.approx(asked, rel=1e-5, abs=1e-7)


def test_thesis_sign_of_b_f_follows_an_approaching_obstacle(elfin):
    q = np.array([0.3, -0.5, 1.0, 0.2, 0.8, 0.0])
    st = elfin.state(q)
    p = st.capsule_segments[2, 1]
    c = (p + np.array([0.2, 0.0, 0.0]))[None]
    v = np.array([[-0.3, 0.0, 0.0]])  # approaching the wrist capsule
    out = {}
    for term in ("correct", "thesis", "ignore"):
        m = len(elfin.capsules)
        rows = SphereRows(
            1,
            m,
            center_distance_m=0.0,
            clearance_m=0.0,
            gain=1e-9,
            alpha=40,
            margin_m=0.0,
            horizon_s=0.0,
            weight=1.0,
            velocity_term=term,
        )
        A, b = np.zeros((m, 6)), np.zeros(m)
        rows.fill(context(elfin, q, c, np.array([0.05]), v), A, b, np.zeros(m), np.zeros(m))
        out[term] = b[2]
    assert out["correct"] < -0.2 or out["correct"] > 0.2  # the ċ term is there
    assert out["thesis"] == pytest.approx(-out["correct"], abs=1e-6)
    assert abs(out["ignore"]) < 1e-6
    # Correct sign: hold the distance means moving away at the obstacle's speed (n·ċ < 0 seen
    # from the capsule): the distance rate n·(J q̇ − ċ) = b − n·ċ = 0.


def step_once(robot, q0, goal_shift, obstacles, params=None):
    T0 = robot.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += goal_shift
    ref = LinePoseReference(T0, T1, 1.0)
    ctrl = CLIKFR(robot, params or CLIKFRParams(), period=1 / 30)
    state = ArmState(q=q0, dq=np.zeros(robot.n), t=0.0)
    ctrl.reset(state)
    cmds = []
    for k in range(15):
        cmd = ctrl.step(state, obstacles, ref)
        cmds.append(cmd)
        state = ArmState(q=cmd.q, dq=cmd.dq, t=(k + 1) / 30)
    return ctrl, cmds


Q_PLANAR = np.radians([150.0, -120.0, 60.0])  # tool at (0, 0.4) pointing +y


def test_sphere_row_stops_the_tool_short_of_a_sphere_on_its_path(planar):
    tool = planar.fk(Q_PLANAR)[:3, 3]
    sphere = HumanModel(centers=[tool + np.array([0.16, 0, 0])], radii=[0.05])
    _, free = step_once(planar, Q_PLANAR, [0.3, 0, 0], HumanModel())
    _, avoid = step_once(planar, Q_PLANAR, [0.3, 0, 0], sphere)
    d_free = surface(planar, free[-1].q, sphere.centers, sphere.radii).min()
    d_avoid = surface(planar, avoid[-1].q, sphere.centers, sphere.radii).min()
    assert d_free < 0.0  # tracking alone drives the tool into the sphere
    assert d_avoid > 0.01  # the sphere row keeps a clearance
    assert any(c.mode is Mode.POSITION_ONLY for c in avoid)


def test_plane_row_keeps_the_arm_on_the_robot_side(planar):
    tool = planar.fk(Q_PLANAR)[:3, 3]
    wall = HumanModel(planes=(Plane(np.array([-1.0, 0, 0]), tool[0] + 0.1),))  # x = tool_x + 0.1
    _, cmds = step_once(planar, Q_PLANAR, [0.3, 0, 0], wall)
    segs = planar.state(cmds[-1].q).capsule_segments
    s = segs.reshape(-1, 3) @ wall.planes[0].normal + wall.planes[0].offset
    assert s.min() > 0.04  # centre line stays ≥ r_cap + clearance (0.06) minus a little
    _, free = step_once(planar, Q_PLANAR, [0.3, 0, 0], HumanModel())
    s_free = (
        planar.state(free[-1].q).capsule_segments.reshape(-1, 3) @ wall.planes[0].normal
        + wall.planes[0].offset
    )
    assert s_free.min() < 0.0


def test_joint_limit_row_turns_a_joint_back_from_its_limit(planar):
    q0 = np.radians([150.0, -120.0, 60.0])
    q0[2] = planar.limits.upper[2] - 0.003  # inside d_stop = 0.005 (and the d_q = 0.1 band)
    T0 = planar.fk(q0)
    ctrl = CLIKFR(planar, CLIKFRParams(), period=1 / 30)
    state = ArmState(q=q0, dq=np.zeros(3), t=0.0)
    ctrl.reset(state)
    cmd = ctrl.step(state, HumanModel(), LinePoseReference(T0, T0, 1.0))
    assert cmd.dq[2] < 0.0  # pushed out of the band although the pose task asks to stay
    names = ctrl.row_names
    i = names.index("joint3.upper")
    assert ctrl.w[i] > 0 and ctrl.w[names.index("joint2.upper")] == 0


def test_orientation_rows_are_dropped_only_when_an_obstacle_is_close(planar):
    tool = planar.fk(Q_PLANAR)[:3, 3]
    ctrl, cmds = step_once(
        planar,
        Q_PLANAR,
        [0.3, 0, 0],
        HumanModel(centers=[tool + np.array([0.14, 0, 0])], radii=[0.05]),
    )
    assert cmds[0].mode is Mode.POSITION_ONLY
    assert ctrl.w[3:6].max() == pytest.approx(ctrl.params.dropped_orientation_weight)
    ctrl, cmds = step_once(
        planar,
        Q_PLANAR,
        [0.3, 0, 0],
        HumanModel(centers=[tool + np.array([0.0, 1.0, 0])], radii=[0.05]),
    )
    assert all(c.mode is Mode.FULL_POSE for c in cmds)
    assert ctrl.w[3:6].min() == 1.0


def test_box_solve_respects_the_bounds_and_one_sided_rows():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(8, 4))
    b = rng.normal(size=8)
    w = np.ones(8)
    one = np.array([False] * 4 + [True] * 4)
    lo, hi = -0.3 * np.ones(4), 0.3 * np.ones(4)
    sol = solve_weighted_dls(A, b, w, one, 1e-6, lo=lo, hi=hi)
    assert np.all(sol.dq >= lo - 1e-12) and np.all(sol.dq <= hi + 1e-12)
    # Heavy one-sided rows (2 equalities, 2 inequalities, 4 unknowns): all inequalities hold.
    A2, b2 = A[2:6], b[2:6]
    one2 = np.array([False, False, True, True])
    w2 = np.array([1.0, 1.0, 1e6, 1e6])
    sol2 = solve_weighted_dls(A2, b2, w2, one2, 1e-9)
    assert np.all(A2[2:] @ sol2.dq >= b2[2:] - 1e-4)
    plain = np.linalg.lstsq(A2[:2], b2[:2], rcond=None)[0]
    assert np.any(A2[2:] @ plain < b2[2:]) == sol2.active.any()


def test_parameters_are_validated_and_the_registry_knows_the_controllers(planar):
    with pytest.raises(InvalidParameter, match="damping"):
        CLIKFRParams(damping=-1.0)
    with pytest.raises(InvalidParameter, match="unknown CLIKFR parameter"):
        CLIKFRParams.from_mapping({"K": 1000})
    with pytest.raises(InvalidParameter, match="limit_mode"):
        CLIKFRParams(limit_mode="soft")
    with pytest.raises(UnknownController, match=r"known: .*clikfr"):
        make_controller("magic", planar)
    for name in ("clikfr", "clikfr_thesis", "none"):
        assert make_controller(name, planar).name == name


@pytest.mark.parametrize("seed", range(5))
def test_compiled_solver_matches_the_numpy_reference(seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(20, 6))
    b = rng.normal(size=20)
    w = rng.uniform(0, 100, 20) * (rng.uniform(size=20) > 0.3)
    one = rng.uniform(size=20) > 0.4
    one[:6] = False
    w[:6] = 1.0
    lo, hi = -0.5 * np.ones(6), 0.5 * np.ones(6)
    for box in ((None, None), (lo, hi)):
        ref = solve_weighted_dls(A, b, w, one, 1e-3, lo=box[0], hi=box[1], compiled=False)
        fast = solve_weighted_dls(A, b, w, one, 1e-3, lo=box[0], hi=box[1], compiled=True)
        np.testing.assert_allclose(fast.dq, ref.dq, atol=1e-9)
        np.testing.assert_array_equal(fast.active, ref.active)


class _WobbleReference:
    """A reference that is not a straight line (so the controller samples it every step)."""

    def __init__(self, T0):
        self._T0 = T0
        self.duration = 2.0
        self.goal = T0

    def sample(self, t):
        from hrc_kinematics.trajectory import PoseSample

        T = self._T0.copy()
        T[:3, 3] += 0.05 * np.array([np.sin(t), np.cos(2 * t) - 1.0, 0.3 * t])
        return PoseSample(
            pose=T, twist=np.array([0.05 * np.cos(t), -0.1 * np.sin(2 * t), 0.015, 0, 0, 0])
        )


@pytest.mark.parametrize("seed", range(12))
def test_fused_kernel_equals_the_numpy_reference_at_random_states(elfin, seed):
    from hrc_avoidance.clikfr.params import THESIS_PRESET

    rng = np.random.default_rng(seed)
    lim = elfin.limits
    q = rng.uniform(lim.lower * 0.9, lim.upper * 0.9)
    if seed % 4 == 3:
        q[2] = lim.upper[2] - 0.05  # joint-limit rows active
    T0 = elfin.fk(q)
    T1 = T0.copy()
    T1[:3, 3] += rng.uniform(-0.3, 0.3, 3)
    T1[:3, :3] = T1[:3, :3] @ elfin.fk(rng.uniform(-0.3, 0.3, 6))[:3, :3]
    # a line started later (a recovery plan's) on the compiled path too
    t0 = 0.4 if seed % 3 == 1 else 0.0
    ref = _WobbleReference(T0) if seed % 5 == 4 else LinePoseReference(T0, T1, 2.0, t_start=t0)
    k = int(rng.integers(0, 13))  # > max_spheres = 8: the nearest get rows
    human = HumanModel(
        centers=T0[:3, 3] + rng.uniform(-0.3, 0.3, (k, 3)),
        radii=np.full(k, 0.05),
        velocities=rng.uniform(-0.3, 0.3, (k, 3)),
        planes=(Plane(rng.normal(size=3), 0.3),) if seed % 2 else (),
        stamp=0.01,
    )
    params = (
        CLIKFRParams(),
        CLIKFRParams(limit_mode="scale", obstacle_velocity="thesis", delay_compensation=False),
        CLIKFRParams.from_mapping(THESIS_PRESET),
        CLIKFRParams(obstacle_velocity="ignore", row_form="equality", functional_redundancy=False),
        # a reading that stays at q while the commands move: measured offset, reference
        # shift and the separation pad in the activation distance all active
        CLIKFRParams(measured_feedback=True, pad_time_s=0.1, pad_velocity_error=0.2),
        # sphere rows looked ahead down each sphere's path
        CLIKFRParams(lookahead_s=0.5, pad_time_s=0.1, pad_velocity_error=0.2),
    )[seed % 6]
    ctrls = [
        CLIKFR(
            elfin, params, period=1 / 30, delay_samples=2, max_spheres=8, max_planes=1, backend=b
        )
        for b in ("numba", "numpy")
    ]
    assert [c.backend for c in ctrls] == ["numba", "numpy"]
    dq0 = rng.uniform(-0.3, 0.3, 6)
    runs = []
    for c in ctrls:
        c.reset(ArmState(q=q, dq=dq0, t=0.5))
        cmds = [c.step(ArmState(q=q, dq=dq0, t=0.5 + i / 30), human, ref) for i in range(4)]
        runs.append((cmds, c.A.copy(), c.b.copy(), c.w.copy()))
    (fast, *fast_rows), (slow, *slow_rows) = runs
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_allclose(a.q, b.q, atol=1e-9)
        np.testing.assert_allclose(a.dq, b.dq, atol=1e-7)
        assert a.mode is b.mode
        assert a.min_distance == pytest.approx(b.min_distance, abs=1e-12)
        assert a.closest_link == b.closest_link
        assert a.info["passes"] == b.info["passes"]
        assert a.info["active_rows"] == b.info["active_rows"]
    for x, y in zip(fast_rows, slow_rows, strict=True):
        np.testing.assert_allclose(x, y, atol=1e-9)


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_spheres_beyond_max_spheres_are_not_ignored(elfin, backend):
    # Perception sends 10-35 spheres; the rows hold max_spheres (16). The ones that get rows
    # are the nearest (less speed x horizon), not the first 16: a sphere on the tool listed
    # 17th behind 16 far ones still moves the arm, as it does when listed first.
    q = np.radians([-90.0, -47.0, 55.0, 0.0, 78.0, 0.0])
    T0 = elfin.fk(q)
    tool = T0[:3, 3]
    far = tool + np.array([0.0, 0.0, 1.5]) + np.random.default_rng(0).uniform(-0.2, 0.2, (16, 3))
    near = tool + np.array([0.0, 0.0, 0.10])
    ref = LinePoseReference(T0, T0, 3.0)
    cmds = []
    for centers in (np.vstack([near, far]), np.vstack([far, near])):
        human = HumanModel(centers=centers, radii=np.full(17, 0.05), velocities=np.zeros((17, 3)))
        c = CLIKFR(elfin, CLIKFRParams(), period=1 / 30, delay_samples=2, backend=backend)
        state = ArmState(q=q, dq=np.zeros(6), t=0.0)
        c.reset(state)
        cmds.append(c.step(state, human, ref))
    first, last = cmds
    assert first.min_distance < 0.0 and np.abs(first.dq).max() > 0.1
    np.testing.assert_allclose(last.dq, first.dq, atol=1e-12)
    assert last.min_distance == pytest.approx(first.min_distance, abs=1e-12)


def test_a_fast_far_sphere_ranks_with_a_slow_near_one():
    from hrc_avoidance.clikfr._step_kernel import nearest_spheres_kernel

    segs = np.array([[[0.0, 0.0, 0.0], [0.0, 0.0, 0.5]]])
    centers = np.array([[0.30, 0.0, 0.2], [0.60, 0.0, 0.2], [0.35, 0.0, 0.2]])
    still = np.zeros((3, 3))
    fast = still.copy()
    fast[1] = [-1.0, 0.0, 0.0]  # 0.6 m away at 1 m/s toward the capsule
    args = (np.array([0.05]), centers)
    radii = np.full(3, 0.05)
    assert list(nearest_spheres_kernel(segs, *args, still, radii, 0.0, 0.5, 2)) == [0, 2]
    assert list(nearest_spheres_kernel(segs, *args, fast, radii, 0.0, 0.5, 2)) == [0, 1]
    assert list(nearest_spheres_kernel(segs, *args, still, radii, 0.0, 0.5, 5)) == [0, 1, 2]


def test_zero_damping_runs_the_numpy_path(planar):
    ctrl = CLIKFR(planar, CLIKFRParams(damping=0.0), period=1 / 30)
    assert ctrl.backend == "numpy"
    with pytest.raises(InvalidParameter, match="backend"):
        CLIKFR(planar, CLIKFRParams(), backend="fortran")


def test_pose_feedback_is_capped_so_a_far_reference_cannot_outweigh_the_safety_rows(planar):
    q0 = np.radians([150.0, -120.0, 60.0])
    T0 = planar.fk(q0)
    far = T0.copy()
    far[:3, 3] += [0.3, 0.0, 0.0]  # 0.3 m behind: K·e = 2.4 m/s uncapped
    hold = LinePoseReference(far, far, 1.0)
    state = ArmState(q=q0, dq=np.zeros(3), t=0.0)
    for cap, expect in ((0.25, 0.25), (0.0, 8.0 * 0.3)):
        for backend in ("numba", "numpy"):
            ctrl = CLIKFR(planar, CLIKFRParams(feedback_speed_m_s=cap), backend=backend)
            ctrl.reset(state)
            ctrl.step(state, HumanModel(), hold)
            assert np.linalg.norm(ctrl.b[:3]) == pytest.approx(expect, rel=1e-6)


def test_the_separation_pad_widens_the_activation_by_arm_and_sphere_speed(elfin):
    from hrc_avoidance.separation import SeparationPad

    q = np.array([0.3, -0.5, 1.2, 0.1, 0.8, 0.0])
    tool = elfin.fk(q)[:3, 3]
    v = np.array([[-1.0, 0.0, 0.0]])
    ctx = context(elfin, q, tool[None] + [0.25, 0.0, 0.0], np.array([0.05]), v)
    ctx.dq_prev = np.array([0.5, 0.2, -0.3, 0.0, 0.4, 0.0])
    kw = dict(
        center_distance_m=0.0,
        clearance_m=0.03,
        gain=1.0,
        alpha=40.0,
        margin_m=0.05,
        horizon_s=0.5,
        weight=100.0,
        velocity_term="correct",
    )
    rows = []
    for pad in (None, SeparationPad(0.0, 0.1, 0.2)):
        blk = SphereRows(1, len(elfin.capsules), pad=pad, prediction_time_s=0.1, **kw)
        A, b = np.zeros((blk.size, 6)), np.zeros(blk.size)
        w, act = np.zeros(blk.size), np.zeros(blk.size)
        blk.fill(ctx, A, b, w, act)
        rows.append((A, act))
    (A, act0), (_, act1) = rows
    # Invert the sigmoid for the activation distance of every row: the pad adds exactly
    # t_u·‖J_p q̇‖ + (t_u + ε·t_p)·‖ċ‖ (the arm speed at the critical point).
    st = elfin.state(q)
    seg = st.capsule_segments
    cs = capsule_sphere(seg[:, 0], seg[:, 1], st.capsule_radii, ctx.centers, ctx.sphere_radii)
    links = np.array([c.link for c in elfin.capsules])
    pts = cs.point_on_axis[:, 0]
    speed = np.linalg.norm(st.point_jacobians(links, pts) @ ctx.dq_prev, axis=1)
    delta = cs.distance[:, 0] + st.capsule_radii + 0.05
    act_dist = [delta / (1.0 + np.log(1.0 / a - 1.0) / 40.0) for a in (act0, act1)]
    expected = 0.1 * speed + (0.1 + 0.2 * 0.1) * 1.0
    ok = (np.minimum(act0, act1) > 1e-20) & (np.maximum(act0, act1) < 1.0 - 1e-6)
    assert ok.any()  # rows off the sigmoid's clipped tails
    np.testing.assert_allclose((act_dist[1] - act_dist[0])[ok], expected[ok], rtol=1e-5)
    assert np.all(act1 >= act0) and np.any(act1 > act0)


def test_sync_sets_the_command_memory_and_checks_its_input(elfin):
    q0 = np.array([0.3, -0.5, 1.2, 0.1, 0.8, 0.0])
    ctrl = make_controller("clikfr", elfin, {}, period=1 / 30, delay_samples=2)
    ref = LinePoseReference(elfin.fk(q0), elfin.fk(q0 + 0.2), 2.0)
    st = ArmState(q0, np.zeros(6), 0.0)
    ctrl.reset(st)
    q1, dq1 = q0 + 0.05, np.full(6, 0.2)
    ctrl.sync(q1, dq1)
    cmd = ctrl.step(st, HumanModel(), ref)  # integrates from q1, accelerates from dq1
    np.testing.assert_allclose(cmd.q, q1 + cmd.dq / 30, atol=1e-12)
    assert np.all(np.abs(cmd.dq - dq1) <= elfin.limits.acceleration / 30 + 1e-12)
    with pytest.raises(InvalidParameter, match="sync"):
        ctrl.sync(np.zeros(5), np.zeros(6))
    with pytest.raises(InvalidParameter, match="non-finite"):
        ctrl.sync(np.full(6, np.nan), np.zeros(6))


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_step_reports_its_own_solve_time(backend):
    from hrc_avoidance.clikfr import CLIKFR
    from hrc_avoidance.interface import ArmState
    from hrc_kinematics.obstacles import HumanModel
    from hrc_kinematics.trajectory import LinePoseReference

    from hrc_kinematics import load_robot

    robot = load_robot("elfin5")
    q0 = np.array([0.0, -0.6, 1.2, 0.0, 1.0, 0.0])
    T0 = robot.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.1, 0.0, 0.0]
    ctrl = CLIKFR(robot, period=1 / 30, delay_samples=2, backend=backend)
    assert ctrl.backend == backend
    state = ArmState(q=q0, dq=np.zeros(6), t=0.0)
    ctrl.reset(state)
    human = HumanModel(centers=[[0.5, 0.3, 0.4]], radii=[0.05])
    cmd = ctrl.step(state, human, LinePoseReference(T0, T1, 2.0))
    assert 0.0 < cmd.solve_time_s < 1.0


def test_looked_ahead_rows_step_out_of_a_fast_sphere_path_instead_of_running_ahead(elfin):
    """A 1.5 m/s sphere aimed 30 mm beside the tool, 0.45 m away, arm at rest on its goal.

    The present rows push the tool along the sphere's velocity (away from it); the
    looked-ahead rows (lookahead_s) push it across the path, and the present rows alone
    guard the distance now: their activation has no closing-speed widening then.
    """
    q = np.array([0.3, -0.5, 1.2, 0.1, 0.8, 0.0])
    T0 = elfin.fk(q)
    tool = T0[:3, 3]
    u = np.array([0.0, -1.0, 0.0])  # the sphere's direction of travel
    side = np.array([0.0, 0.0, 1.0])
    human = HumanModel(
        centers=(tool - 0.45 * u + 0.03 * side)[None], radii=np.array([0.06]),
        velocities=(1.5 * u)[None], planes=(), stamp=0.5,
    )  # fmt: skip
    ref = LinePoseReference(T0, T0, 1.0)
    moves = {}
    for look in (0.0, 1.2, "wrist"):
        for backend in ("numba", "numpy"):
            # without the pad, 30 mm clearance: the rows alone, before the looked-ahead ones;
            # the wrist as free in position-only mode as with the present rows (weight 0.01)
            # except for "wrist": the default weight when only far looked-ahead rows switch
            wrist = {} if look == "wrist" else {"dropped_orientation_weight_ahead": 0.01}
            par = CLIKFRParams(lookahead_s=1.2 if look == "wrist" else look, pad_time_s=0.0,
                               pad_velocity_error=0.0, sphere_clearance_m=0.03,
                               **wrist)  # fmt: skip
            c = CLIKFR(elfin, par, period=1 / 30, delay_samples=2, backend=backend)
            c.reset(ArmState(q=q, dq=np.zeros(6), t=0.5))
            dq = np.zeros(6)
            for i in range(4):
                dq = c.step(ArmState(q=q, dq=dq, t=0.5 + i / 30), human, ref).dq
            moves[look, backend] = c._q_cmd.copy()
    for look in (0.0, 1.2, "wrist"):
        np.testing.assert_allclose(moves[look, "numba"], moves[look, "numpy"], atol=1e-9)
    along, across = {}, {}
    for look in (0.0, 1.2, "wrist"):
        d = elfin.fk(moves[look, "numba"])[:3, 3] - tool
        along[look], across[look] = float(d @ u), float(np.linalg.norm(d - (d @ u) * u))
    # measured (mm after 4 steps): along / across 30.8 / 13.0 without, 10.0 / 17.2 with
    assert along[0.0] > 2 * across[0.0] > 0  # runs ahead of the sphere
    assert across[1.2] > 1.5 * along[1.2] > 0  # steps out of its path
    assert along[1.2] < 0.5 * along[0.0] and across[1.2] > 1.2 * across[0.0]
    # with the wrist held (default 0.1): 14.9 / 16.4 — less across, still less along than without
    assert along["wrist"] < 0.8 * along[0.0] and across["wrist"] > 1.1 * across[0.0]


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_the_wrist_is_kept_when_only_a_far_looked_ahead_row_drops_orientation(elfin, backend):
    """dropped_orientation_weight_ahead: a fast sphere still 0.45 m away switches to
    position-only through its looked-ahead rows alone — the orientation rows keep 0.3; once
    the present rows are active too (the sphere near), the wrist is freed (0.01)."""
    q = np.array([0.3, -0.5, 1.2, 0.1, 0.8, 0.0])
    T0 = elfin.fk(q)
    tool = T0[:3, 3]
    u = np.array([0.0, -1.0, 0.0])
    ref = LinePoseReference(T0, T0, 1.0)
    weights = {}
    for away in (0.45, 0.12):
        human = HumanModel(centers=(tool - away * u + np.array([0.0, 0.0, 0.03]))[None],
                           radii=np.array([0.06]), velocities=(1.5 * u)[None], planes=(),
                           stamp=0.0)  # fmt: skip
        c = CLIKFR(elfin, CLIKFRParams(), period=1 / 30, delay_samples=0, backend=backend)
        state = ArmState(q=q, dq=np.zeros(6), t=0.0)
        c.reset(state)
        cmd = c.step(state, human, ref)
        assert cmd.mode is Mode.POSITION_ONLY
        weights[away] = float(c.w[3:6].max())
    p = CLIKFRParams()
    assert weights[0.45] == pytest.approx(p.dropped_orientation_weight_ahead)
    assert weights[0.12] == pytest.approx(p.dropped_orientation_weight)
