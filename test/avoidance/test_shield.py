"""The safety shield, checked independently of its own method (dense sampling, plain numpy)."""

from __future__ import annotations

import numpy as np
import pytest
from hrc_avoidance.shield import Shield, ShieldParams, link_reach
from hrc_kinematics.geometry import capsule_capsule, capsule_plane
from hrc_kinematics.limits import brake_step, clamp_command
from hrc_kinematics.obstacles import HumanModel, Plane
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hrc_kinematics import load_robot

ELFIN = load_robot("elfin5")
LIM = ELFIN.limits
T = 1 / 30
DELAY = 2
SUB = 24  # samples per period of the dense check
TOL = 1e-9


def _history(rng: np.random.Generator, n: int) -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """A command history the loop could have sent (random targets through the clamp)."""
    q = ELFIN.random_q(rng, margin=0.3)
    v = np.zeros(6)
    sent = []
    for _ in range(n):
        q, v = clamp_command(q + rng.normal(0, 0.08, 6), q, v, LIM, T)
        sent.append(q)
    return sent, q, v


def _dense_clearance(
    sent: list[np.ndarray], q: np.ndarray, v: np.ndarray, sh: Shield, model: HumanModel, now: float
) -> float:
    """Smallest distance of the arm to the grown occupancy over its path, densely sampled.

    Rebuilt here without the shield's code: path = sent, candidate, brake_step to rest; the
    arm is on path(τ) at any time in [τ, τ + lag]; worst_case balls of radius
    r + margin + v_h·(t − stamp + latency); tracked: centres swept over the window, radius
    r + margin + (e_abs + e_rel·|v|)·(t − stamp + latency); planes moved toward the robot.
    """
    p = sh.params
    path = [*sent, q]
    qq, vv = q, v
    while np.any(vv):
        qq, vv = brake_step(qq, vv, LIM, T)
        path.append(qq)
    while len(path) > len(sent) + 1 and np.allclose(path[-1], path[-2], atol=1e-12, rtol=0):
        path.pop()  # at rest from the first repeated position on
    path = np.array(path)
    i_now = sh.history
    tj = now + (np.arange(len(path)) - i_now) * T
    best = np.inf
    wc = p.mode == "worst_case"
    vel = np.zeros((model.n_spheres, 3)) if wc else np.asarray(model.velocities)
    grow = (
        np.full(model.n_spheres, p.sphere_speed)
        if wc
        else p.velocity_error_abs + p.velocity_error_rel * np.linalg.norm(vel, axis=1)
    )
    plane_speed = p.plane_speed if wc else p.tracked_plane_speed
    for j in range(len(path) - 1):
        for s in np.linspace(0.0, 1.0, SUB + 1):
            tau = tj[j] + s * T
            lo, hi = max(tau, now), tau + p.lag
            if hi < now:
                continue
            st_ = ELFIN.state((1 - s) * path[j] + s * path[j + 1])
            seg, rc = st_.capsule_segments, st_.capsule_radii
            if model.n_spheres:
                c0 = model.centers + vel * (lo - model.stamp)
                c1 = model.centers + vel * (hi - model.stamp)
                r = model.radii + p.margin + grow * (hi - model.stamp + p.latency)
                d = capsule_capsule(seg[:, 0], seg[:, 1], rc, c0, c1, r).distance
                best = min(best, float(d.min()))
            for pl in model.planes:
                off = pl.offset - p.margin - plane_speed * (hi - model.stamp + p.latency)
                moved = Plane(pl.normal, off)
                best = min(
                    best, float(capsule_plane(seg[:, 0], seg[:, 1], rc, moved).distance.min())
                )
    return best


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**31 - 1),
    mode=st.sampled_from(["tracked", "worst_case"]),
    k=st.integers(1, 8),
    plane=st.booleans(),
    age=st.floats(0.0, 0.06),
    spread=st.floats(0.25, 1.2),
)
def test_an_accepted_command_never_meets_the_grown_occupancy_over_its_braking_interval(
    seed, mode, k, plane, age, spread
):
    rng = np.random.default_rng(seed)
    sh = Shield(ELFIN, LIM, T, DELAY, ShieldParams(mode=mode))
    sent, _q_last, _v_last = _history(rng, sh.sent_needed + 1)
    q, v = sent[-1], (sent[-1] - sent[-2]) / T
    sent = sent[:-1][-sh.sent_needed :]
    tool = ELFIN.fk(q)[:3, 3]
    centers = tool + rng.uniform(-spread, spread, (k, 3))
    vel = rng.normal(0, 0.6, (k, 3))
    planes = ()
    if plane:
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        planes = (Plane(n, -float(n @ tool) + rng.uniform(0.2, 1.0)),)
    now = 10.0
    model = HumanModel(centers=centers, radii=rng.uniform(0.03, 0.12, k), velocities=vel,
                       planes=planes, stamp=now - age)  # fmt: skip
    verdict = sh.check(now, sent, q, v, model)
    dense = _dense_clearance(sent, q, v, sh, model, now)
    if verdict.verified:
        assert dense >= -TOL, (verdict, dense)
    # the shield's bound is conservative: it never claims more room than the dense check
    assert verdict.clearance <= dense + 1e-6


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), steps=st.integers(1, 40), scale=st.floats(0.01, 0.5))
def test_the_fail_safe_trajectory_stays_within_position_velocity_and_acceleration_limits(
    seed, steps, scale
):
    """The braking rows of the shield's path (the fail-safe it verifies and then executes)
    are brake_step repeated, inside every elfin5 limit, and end at rest; from any state the
    loop can reach (a random target sequence through the clamp, also pressed on the limits)."""
    rng = np.random.default_rng(seed)
    sh = Shield(ELFIN, LIM, T, DELAY, ShieldParams())
    q, v = ELFIN.random_q(rng, margin=0.0), np.zeros(6)
    for _ in range(steps):  # targets beyond the limits drive joints onto their braking bound
        q, v = clamp_command(q + rng.normal(0, scale, 6) * 20, q, v, LIM, T)
    sent = [q] * sh.sent_needed
    path = sh.path(sent, q, v)
    rows = path[sh.sent_needed :]  # candidate, then the fail-safe braking to rest
    qq, vv = q, v
    for row in rows[1:]:
        qq, vv = brake_step(qq, vv, LIM, T)
        np.testing.assert_allclose(row, qq, atol=1e-12)
    assert np.all(np.abs(vv) <= 1e-9), "the fail-safe ends at rest (up to rounding)"
    vel = np.diff(np.vstack([q - v * T, rows]), axis=0) / T
    acc = np.diff(vel, axis=0) / T
    assert np.all(rows >= LIM.lower - 1e-12) and np.all(rows <= LIM.upper + 1e-12)
    assert np.all(np.abs(vel) <= LIM.velocity + 1e-9)
    assert np.all(np.abs(acc) <= LIM.acceleration + 1e-6)


def test_link_reach_bounds_the_motion_of_every_capsule_point():
    rho = link_reach(ELFIN)
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = ELFIN.random_q(rng)
        dq = rng.normal(0, 0.05, 6)
        moved = np.linalg.norm(ELFIN.capsule_segments(q + dq) - ELFIN.capsule_segments(q), axis=-1)
        assert np.all(moved.max(axis=1) <= np.abs(dq) @ rho + 1e-12)


def test_a_free_workspace_verifies_and_an_arm_inside_the_person_does_not():
    sh = Shield(ELFIN, LIM, T, DELAY, ShieldParams(mode="tracked"))
    q = np.array([-0.852, -0.3, 1.334, 0.0, 1.508, 0.719])
    sent = [q] * sh.sent_needed
    v = np.zeros(6)
    far = HumanModel(centers=[[2.0, 2.0, 1.0]], radii=[0.1], stamp=0.0)
    assert sh.check(0.0, sent, q, v, far).verified
    tool = ELFIN.fk(q)[:3, 3]
    near = HumanModel(centers=[tool], radii=[0.1], stamp=0.0)
    assert not sh.check(0.0, sent, q, v, near).verified
    assert sh.check(0.0, sent, q, v, HumanModel()).verified  # nobody there


@pytest.mark.parametrize("mode", ["tracked", "worst_case"])
def test_the_check_is_fast_enough_for_a_30_hz_loop(mode):
    """Median well under the 0.2 ms budget (p99 is in `hrc bench shield`; the CI machine is
    shared, so only the median is asserted here)."""
    import time

    rng = np.random.default_rng(0)
    sh = Shield(ELFIN, LIM, T, DELAY, ShieldParams(mode=mode))
    sent, q, v = _history(rng, sh.sent_needed + 1)
    model = HumanModel(centers=ELFIN.fk(q)[:3, 3] + rng.uniform(-0.5, 0.5, (8, 3)),
                       radii=np.full(8, 0.08), velocities=rng.normal(0, 0.5, (8, 3)),
                       planes=(Plane(np.array([1.0, 0, 0]), 1.0),), stamp=0.0)  # fmt: skip
    sh.check(0.01, sent[:-1], q, v, model)
    times = []
    for _ in range(300):
        t0 = time.perf_counter()
        sh.check(0.01, sent[:-1], q, v, model)
        times.append(time.perf_counter() - t0)
    assert np.median(times) < 2e-4


def test_the_repel_proposal_moves_the_nearest_point_straight_away_from_the_person():
    """The compiled gradient equals Jᵀn from the kinematics and separation modules, and the
    first proposal increases the separation to first order (a step along it)."""
    from hrc_kinematics.separation import separation

    rng = np.random.default_rng(5)
    sh = Shield(ELFIN, LIM, T, DELAY, ShieldParams())
    for _ in range(30):
        q = ELFIN.random_q(rng, margin=0.3)
        tool = ELFIN.fk(q)[:3, 3]
        model = HumanModel(centers=tool + rng.uniform(-0.4, 0.4, (3, 3)), radii=[0.05] * 3,
                           stamp=0.0)  # fmt: skip
        st_ = ELFIN.state(q)
        sep = separation(st_, model)
        a, b = st_.capsule_segments[sep.capsule]
        c = model.centers[sep.obstacle]
        s = np.clip((c - a) @ (b - a) / ((b - a) @ (b - a)), 0, 1)
        p = a + s * (b - a)
        n = (p - c) / np.linalg.norm(p - c)
        g_ref = st_.capsule_point_jacobian(sep.capsule, p).T @ n
        v = sh.evasive_velocities(q, np.zeros(6), np.zeros(6), model, None)[0]
        big = np.abs(g_ref) >= 0.5 * np.abs(g_ref).max() + 1e-9  # REPEL_SHARES[0]
        small = np.abs(g_ref) < 0.5 * np.abs(g_ref).max() - 1e-9
        np.testing.assert_allclose(v[big], LIM.acceleration[big] * T * np.sign(g_ref[big]))
        assert np.all(v[small] == 0.0)  # from rest: the other joints stay
        d1 = separation(ELFIN.state(q + 1e-4 * v / np.abs(v).max()), model).distance
        assert d1 > sep.distance
