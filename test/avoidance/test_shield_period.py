"""The shield's period in one compiled call decides exactly as the Python composition it replaced.

The reference below is the loop's code before ``Shield.decide``: ``clamp_command`` (numpy) →
``Shield.check`` → on failure ``Shield.evasive_velocities`` (numpy around ``repel_kernel``),
each proposal clamped and checked with ``stop_below=0``, the first verified one published.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hrc_avoidance._shield_kernel import repel_kernel, verify_kernel
from hrc_avoidance.loop import AvoidanceLoop, ShieldState, Task
from hrc_avoidance.shield import (
    PROPOSAL_CONTROLLER,
    REPEL_SHARES,
    Shield,
    ShieldMode,
    ShieldParams,
)
from hrc_kinematics.limits import JointLimits, brake_step, braking_speed, clamp_command
from hrc_kinematics.obstacles import HumanModel, Plane
from hypothesis import given, settings
from hypothesis import strategies as st

from hrc_kinematics import load_robot

ELFIN = load_robot("elfin5")
LIM = ELFIN.limits
T = 1 / 30
DELAY = 2

# ----------------------------------------------------------------- the reference (numpy)


def _clamp_ref(q_cmd, q_last, v_last, limits, period):
    """``clamp_command`` as it was in numpy (its numba twin must agree)."""
    q_last = np.asarray(q_last, dtype=float)
    v_last = np.asarray(v_last, dtype=float)
    want = np.asarray(q_cmd, dtype=float)
    want = np.where(np.isfinite(want), want, q_last)
    v = (np.clip(want, limits.lower, limits.upper) - q_last) / period
    vmax, amax = limits.velocity, limits.acceleration
    box_lo = np.maximum(-vmax, v_last - amax * period)
    box_hi = np.minimum(vmax, v_last + amax * period)
    box_lo, box_hi = np.minimum(box_lo, box_hi), np.maximum(box_lo, box_hi)
    brk_hi = braking_speed(limits.upper - q_last, amax, period)
    brk_lo = -braking_speed(q_last - limits.lower, amax, period)
    lo = np.clip(brk_lo, box_lo, box_hi)
    hi = np.maximum(lo, np.clip(brk_hi, box_lo, box_hi))
    v = np.clip(v, lo, hi)
    q = q_last + v * period
    inside = (q_last >= limits.lower) & (q_last <= limits.upper)
    q = np.where(inside, np.clip(q, limits.lower, limits.upper), q)
    return q, (q - q_last) / period


def _check_ref(sh, now, sent, q, v, model, stop_below=-math.inf):
    """``Shield.check`` as it was: (verified, clearance, point)."""
    if model is None or model.is_empty:
        return True, math.inf, -1
    p, lim = sh.params, sh.limits
    k = model.n_spheres
    if p.mode == ShieldMode.WORST_CASE:
        vel = np.zeros((k, 3))
        grow = np.full(k, p.sphere_speed)
        plane_grow = p.plane_speed
    else:
        vel = np.ascontiguousarray(model.velocities, dtype=float)
        grow = p.velocity_error_abs + p.velocity_error_rel * np.linalg.norm(vel, axis=1)
        plane_grow = p.tracked_plane_speed
        if p.new_track_s > 0 and k:
            grow = grow + p.sphere_speed * sh._young(model)
    if model.planes:
        normals = np.array([pl.normal for pl in model.planes], dtype=float)
        offsets = np.array([pl.offset - p.margin for pl in model.planes], dtype=float)
    else:
        normals, offsets = np.zeros((0, 3)), np.zeros(0)
    best, j = verify_kernel(
        np.ascontiguousarray(np.array(sent, dtype=float)), np.asarray(q, dtype=float),
        np.asarray(v, dtype=float), lim.lower, lim.upper, lim.acceleration, sh.period,
        sh.history, now - model.stamp, p.lag, p.latency, p.settle, sh.rho, *sh._args,
        np.ascontiguousarray(model.centers, dtype=float), vel,
        np.ascontiguousarray(model.radii + p.margin, dtype=float), grow,
        normals, offsets, float(plane_grow), float(stop_below),
    )  # fmt: skip
    return bool(best >= 0.0), float(best), int(j)


def _evasive_ref(sh, q_last, v_last, v_candidate, model, t_model):
    """``Shield.evasive_velocities`` as it was."""
    dv = sh.limits.acceleration * sh.period
    v_last = np.asarray(v_last, dtype=float)
    out = []
    if not model.is_empty:
        centers = model.centers if t_model is None else model.predicted_centers(t_model)
        if model.planes:
            normals = np.array([pl.normal for pl in model.planes], dtype=float)
            offsets = np.array([pl.offset for pl in model.planes], dtype=float)
        else:
            normals, offsets = np.zeros((0, 3)), np.zeros(0)
        g = repel_kernel(np.asarray(q_last, dtype=float), *sh._args[:4], sh._args[4],
                         sh._cap_last, np.ascontiguousarray(centers, dtype=float),
                         np.ascontiguousarray(model.radii, dtype=float), normals, offsets)  # fmt: skip
        top = float(np.max(np.abs(g)))
        if top > 0.0:
            brake = np.sign(v_last) * np.maximum(np.abs(v_last) - dv, 0.0)
            for share in REPEL_SHARES:
                out.append(np.where(np.abs(g) >= share * top, v_last + dv * np.sign(g), brake))
    d = np.asarray(v_candidate, dtype=float) - v_last
    scale = float(np.max(np.abs(d) / dv))
    if scale > 1e-9:
        out.append(v_last + d / scale)
    return out


def _period_ref(sh, now, want, q0, v0, sent, model):
    """The loop's period as it was: (q, v, verified, clearance, point, evaded)."""
    q, v = _clamp_ref(want, q0, v0, sh.limits, sh.period)
    ok, best, j = _check_ref(sh, now, sent, q, v, model)
    if ok or not sh.params.evade:
        return q, v, ok, best, j, False
    t_model = None
    if sh.params.mode == ShieldMode.TRACKED:
        t_model = now + (sh.delay + 1) * sh.period
    for vel in _evasive_ref(sh, q0, v0, v, model, t_model):
        qe, ve = _clamp_ref(q0 + vel * sh.period, q0, v0, sh.limits, sh.period)
        ok_e, best_e, j_e = _check_ref(sh, now, sent, qe, ve, model, stop_below=0.0)
        if ok_e:
            return qe, ve, True, best_e, j_e, True
    return q0, v0, False, best, j, False


# ----------------------------------------------------------------- random inputs


def _state(rng):
    """A last command (q, v) inside, at or just outside the limits, any speed up to v_max."""
    lo, up, vmax = LIM.lower, LIM.upper, LIM.velocity
    q = rng.uniform(lo + 0.2, up - 0.2)
    edge = rng.random(6) < 0.25  # some joints at or near a limit (a few beyond it)
    q[edge] = np.where(rng.random(6) < 0.5, lo, up)[edge] + rng.normal(0, 0.02, 6)[edge]
    v = rng.uniform(-1, 1, 6) * vmax * rng.choice([0.1, 0.7, 1.0])
    return q, v


def _want(rng, q, v):
    kind = rng.integers(4)
    if kind == 0:  # the controller continues
        w = q + v * T + rng.normal(0, 0.01, 6)
    elif kind == 1:  # a far target (the clamp decides)
        w = q + rng.normal(0, 1.0, 6)
    elif kind == 2:  # beyond the limits
        w = np.where(rng.random(6) < 0.5, LIM.lower - 0.3, LIM.upper + 0.3)
    else:  # a small step
        w = q + rng.normal(0, 0.003, 6)
    w[rng.random(6) < 0.05] = rng.choice([np.nan, np.inf, -np.inf])
    return w


def _sent(rng, q, v, h):
    """h commands, oldest first, ending at q (roughly the path that led there)."""
    rows = [q - v * T * (h - 1 - i) + rng.normal(0, 0.002, 6) for i in range(h)]
    rows[-1] = q.copy()
    return np.array(rows)


def _model(rng, q, stamp, k, plane, ids, dist=(0.15, 0.7)):
    """k spheres ``dist`` m from random points of the arm at q, moving up to ~1 m/s."""
    segs = ELFIN.capsule_segments(q)
    centers = []
    for _ in range(k):
        a, b = segs[rng.integers(len(segs))]
        d = rng.normal(size=3)
        centers.append(a + rng.random() * (b - a) + d / np.linalg.norm(d) * rng.uniform(*dist))
    planes = ()
    if plane:  # a torso plane 0–0.8 m beyond the arm's nearest capsule
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        near = float(np.min(segs.reshape(-1, 3) @ n)) - 0.1
        planes = (Plane(n, -near + rng.uniform(0.0, 0.8)),)
    return HumanModel(centers=np.reshape(centers, (k, 3)), radii=rng.uniform(0.02, 0.1, k),
                      velocities=rng.normal(0, 0.4, (k, 3)), ids=ids, planes=planes,
                      stamp=stamp)  # fmt: skip


def _near_miss(rng, model, ref, now, want, q0, v0, sent):
    """The model grown (radii, planes moved) until the candidate's clearance is −10…+4 mm:
    the periods where the check, the proposals and their early stops all matter."""
    judge = Shield(ELFIN, LIM, T, DELAY, ref.params)
    judge._first_seen = dict(ref._first_seen)  # the track ages ref will see
    q, v = _clamp_ref(want, q0, v0, LIM, T)
    _, best, _ = _check_ref(judge, now, sent, q, v, model)
    grow = best - rng.uniform(-0.01, 0.004)
    if not math.isfinite(grow):
        return model
    radii = np.maximum(model.radii + grow, 0.0)
    planes = tuple(Plane(pl.normal, pl.offset - grow) for pl in model.planes)
    return HumanModel(centers=model.centers, radii=radii, velocities=model.velocities,
                      ids=model.ids, planes=planes, stamp=model.stamp)  # fmt: skip


# ----------------------------------------------------------------- the tests


@settings(max_examples=400, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    far=st.floats(0.0, 0.5),
    scale=st.sampled_from([1.0, 5.0, 1e3]),
    nonfinite=st.booleans(),
)
def test_the_numba_clamp_equals_the_numpy_one_also_outside_the_limits(seed, far, scale, nonfinite):
    """Bit for bit: the compiled clamp (``clamp_command``) against the numpy composition it
    replaced, from states inside, on and outside the position limits (``far``), at and beyond
    v_max, with non-finite wanted entries holding the joint; also infinite position limits."""
    rng = np.random.default_rng(seed)
    lim = LIM if rng.random() < 0.8 else LIM.with_overrides(lower=-np.inf, upper=np.inf)
    lo = np.where(np.isfinite(lim.lower), lim.lower, -3.0)
    up = np.where(np.isfinite(lim.upper), lim.upper, 3.0)
    q_last = rng.uniform(lo - far, up + far)
    at = rng.random(6) < 0.2  # exactly on a limit
    q_last[at] = np.where(rng.random(6) < 0.5, lo, up)[at]
    v_last = rng.uniform(-1.2, 1.2, 6) * lim.velocity
    want = q_last + rng.normal(0, 0.05, 6) * scale
    if nonfinite:
        want[rng.random(6) < 0.3] = rng.choice([np.nan, np.inf, -np.inf])
    q_ref, v_ref = _clamp_ref(want, q_last, v_last, lim, T)
    q, v = clamp_command(want, q_last, v_last, lim, T)
    np.testing.assert_array_equal(q, q_ref)
    np.testing.assert_array_equal(v, v_ref)
    assert np.all(np.isfinite(q)) and np.all(np.abs(v) <= lim.velocity * 1.2 + 1e-12)


def test_the_clamp_broadcasts_scalars_and_refuses_wrong_lengths():
    lim = JointLimits(lower=[-1.0] * 3, upper=[1.0] * 3, velocity=[0.5] * 3,
                      acceleration=[2.0] * 3)  # fmt: skip
    q, _ = clamp_command(0.01, np.zeros(3), 0.0, lim, T)
    np.testing.assert_array_equal(
        q, _clamp_ref(np.full(3, 0.01), np.zeros(3), np.zeros(3), lim, T)[0]
    )
    with pytest.raises(ValueError):
        clamp_command(np.zeros(4), np.zeros(3), np.zeros(3), lim, T)


@pytest.mark.parametrize("mode", ["tracked", "worst_case"])
@pytest.mark.parametrize("new_track_s", [0.0, 0.2])
def test_one_compiled_period_decides_exactly_as_the_python_composition(mode, new_track_s):
    """Random periods (states inside and near the limits, 0–8 spheres, 0–1 plane, evasion on
    and off, model sequences whose tracks appear and end, histories that move on as in the
    loop or not): the same published (q, v), the same verdict (clearance, point) and the same
    verified / evading / intervening outcome."""
    rng = np.random.default_rng(7 if mode == "tracked" else 8)
    outcomes = {"verified": 0, "evading": 0, "intervening": 0}
    for case in range(160):
        evade = case % 5 != 0
        params = ShieldParams(mode=mode, new_track_s=new_track_s, evade=evade)
        new = Shield(ELFIN, LIM, T, DELAY, params)
        ref = Shield(ELFIN, LIM, T, DELAY, params)
        q0, v0 = _state(rng)
        sent = _sent(rng, q0, v0, new.sent_needed)
        k, plane = int(rng.integers(0, 9)), bool(rng.random() < 0.5)
        now = 5.0
        ids = rng.choice(20, size=k, replace=False)
        for _step in range(4):  # a track sequence: some tracks stay (and age), some are new
            want = _want(rng, q0, v0)
            if rng.random() < 0.6:
                far = (0.8, 2.0) if mode == "tracked" else (2.2, 3.5)  # beyond the growth
                model = _model(rng, q0, now - rng.uniform(0, 0.06), k, plane, ids, dist=far)
                model = _near_miss(rng, model, ref, now, want, q0, v0, sent)
            else:
                model = _model(rng, q0, now - rng.uniform(0, 0.06), k, plane, ids)
            exp = _period_ref(ref, now, want, q0, v0, list(sent), model)
            got = new.decide(now, want, q0, v0, sent, model)
            np.testing.assert_allclose(got.q, exp[0], rtol=0, atol=1e-12)
            np.testing.assert_allclose(got.v, exp[1], rtol=0, atol=1e-12)
            assert got.verdict.verified == exp[2], case
            assert got.verdict.clearance == exp[3] and got.verdict.point == exp[4], case
            assert got.evaded == exp[5], case
            if got.evaded:
                assert got.proposal in (0, 1, PROPOSAL_CONTROLLER)
            outcomes[
                "evading" if got.evaded else "verified" if got.verdict.verified else "intervening"
            ] += 1
            # the public pieces still agree with their old composition
            np.testing.assert_array_equal(
                np.array(new.evasive_velocities(q0, v0, got.v, model, now + 0.1)).reshape(-1, 6),
                np.array(_evasive_ref(ref, q0, v0, got.v, model, now + 0.1)).reshape(-1, 6),
            )
            if rng.random() < 0.5:  # the loop's next period: the published command sent
                if not got.verdict.verified:
                    got = got._replace(q=brake_step(q0, v0, LIM, T)[0])
                    v_next = brake_step(q0, v0, LIM, T)[1]
                else:
                    v_next = got.v
                sent = np.vstack([sent[1:], got.q])
                q0, v0 = got.q, v_next
            now += rng.choice([T, 0.12, 0.25])
            keep = rng.random(k) < 0.8
            ids = np.where(keep, ids, rng.choice(np.arange(20, 40), size=k, replace=False))
    # every outcome is exercised
    assert outcomes["verified"] >= 10 and outcomes["intervening"] >= 10, outcomes
    assert outcomes["evading"] >= 10, outcomes


@pytest.mark.parametrize(
    ("mode", "speed", "start"),
    [("tracked", 0.3, 0.6), ("tracked", 1.5, 0.8), ("worst_case", 0.5, 1.6)],
)
def test_the_loop_publishes_what_the_python_composition_would(mode, speed, start):
    """The loop through ``Shield.decide`` against the same loop whose shield period is the
    reference composition (and whose history is the old deque padded with its oldest entry):
    the same commands, statuses, clearances and counters, period by period."""
    from hrc_avoidance.controllers import make_controller
    from hrc_avoidance.shield import ShieldDecision, ShieldVerdict

    q_start = np.array([-0.852, -0.3, 1.334, 0.0, 1.508, 0.719])
    goal = ELFIN.fk(q_start).copy()
    goal[:3, 3] += [0.0, 0.25, 0.0]
    c_arm = ELFIN.fk(q_start)[:3, 3]

    def person(t):
        v = np.array([-speed, 0.0, 0.0])
        return HumanModel(centers=[c_arm + [start, 0.0, 0.0] + v * t], radii=[0.06],
                          velocities=[v], stamp=t)  # fmt: skip

    def make():
        ctrl = make_controller("clikfr", ELFIN, {}, period=T, delay_samples=DELAY)
        return AvoidanceLoop(ELFIN, ctrl, Task(goals=(goal,), duration=2.0), period=T,
                             delay_samples=DELAY, shield=ShieldParams(mode=mode))  # fmt: skip

    new, old = make(), make()
    published: list[np.ndarray] = []
    sh = old.shield

    def decide(now, want, q_last, v_last, sent, model):
        hist = published[-sh.sent_needed :] or [q_last]
        hist = [hist[0]] * (sh.sent_needed - len(hist)) + hist  # the old loop's _sent()
        np.testing.assert_array_equal(sent, np.array(hist))
        q, v, ok, best, j, evaded = _period_ref(sh, now, want, q_last, v_last, hist, model)
        return ShieldDecision(q, v, ShieldVerdict(ok, best, j, 1e-6), 0 if evaded else -1)

    old.shield.decide = decide  # type: ignore[method-assign]
    arm = {id(lp): (q_start.copy(), [q_start.copy()] * 3) for lp in (new, old)}
    states = []
    for k in range(70):
        now = k * T
        outs = []
        for lp in (new, old):
            q_arm, queue = arm[id(lp)]
            lp.joint_state(q_arm, np.zeros(6), now, now)
            lp.human_model(person(now), now)
            outs.append(lp.tick(now))
            queue.append(outs[-1].q.copy())
            arm[id(lp)] = (queue.pop(0), queue)
        published.append(outs[1].q.copy())
        a, b = outs
        np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(a.dq, b.dq, rtol=0, atol=1e-12)
        sa, sb = a.status, b.status
        assert (sa.shield, sa.stop_reason) == (sb.shield, sb.stop_reason), k
        assert sa.shield_clearance == sb.shield_clearance, k
        assert (sa.shield_interventions, sa.shield_evasions) == (
            sb.shield_interventions, sb.shield_evasions,
        )  # fmt: skip
        assert sa.shield_check_s > 0
        states.append(sa.shield)
    assert ShieldState.VERIFIED in states
    assert ShieldState.INTERVENING in states or ShieldState.EVADING in states
