"""PredictiveGuard: plain CLIKFR while nothing is near, a safer behaviour when its rollout
is unsafe, commands inside the limits, and the parameters validated."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hrc_avoidance.controllers import make_controller
from hrc_avoidance.errors import InvalidParameter
from hrc_avoidance.guard import GuardParams, PredictiveGuard, WarpedReference
from hrc_avoidance.interface import ArmState, Mode
from hrc_kinematics.obstacles import HumanModel, Plane
from hrc_kinematics.trajectory import LinePoseReference
from hrc_sim.runner import arm_limits, between_samples_min_distance, run_scenario
from hrc_sim.scenarios import load_scenario

from hrc_kinematics import load_robot

DATA = Path(__file__).resolve().parents[1] / "data" / "crossings"


@pytest.fixture(scope="module")
def elfin():
    return load_robot("elfin5")


def _with(scn, **clikfr):
    return dataclasses.replace(scn, controllers={**scn.controllers, "clikfr": clikfr})


def test_params_are_validated():
    assert GuardParams.from_mapping(None).enabled
    assert not GuardParams.from_mapping(False).enabled
    assert GuardParams.from_mapping({"horizon_s": 1}).horizon_s == 1.0
    for bad in ({"horizon_s": 0}, {"safe_m": -0.01}, {"gate_m": float("nan")}, {"brake": 1}):
        with pytest.raises(InvalidParameter):
            GuardParams.from_mapping(bad)
    with pytest.raises(InvalidParameter):
        GuardParams.from_mapping({"horizon": 1.0})  # unknown key
    with pytest.raises(InvalidParameter):
        make_controller("clikfr", load_robot("elfin5"), {"guard": {"horizon_s": -1}})


def test_warped_reference_pauses_and_delays(elfin):
    q0 = np.radians([0, -20, 80, 0, 60, 0])
    T0 = elfin.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.2, 0.1, 0.0]
    ref = LinePoseReference(T0, T1, 2.0)
    late = WarpedReference(ref, t_anchor=0.5, delay=0.3, rate=1.0)
    for t in (0.4, 1.0, 1.7):
        assert np.allclose(late.sample(t).pose, ref.sample(t - 0.3).pose)
        assert np.allclose(late.sample(t).twist, ref.sample(t - 0.3).twist)
    paused = WarpedReference(ref, t_anchor=1.0, delay=0.2, rate=0.0)
    for t in (1.0, 1.5, 3.0):
        assert np.allclose(paused.sample(t).pose, ref.sample(0.8).pose)
        assert np.allclose(paused.sample(t).twist, 0.0)
    back = WarpedReference(ref, t_anchor=1.0, delay=0.0, rate=-1.0)
    assert np.allclose(back.sample(1.25).pose, ref.sample(0.75).pose)
    assert np.allclose(back.sample(1.25).twist, -ref.sample(0.75).twist)
    assert late.duration == pytest.approx(2.3)


def test_nothing_near_is_plain_clikfr(elfin):
    """With every sphere beyond the gate the guarded controller sends CLIKFR's commands."""
    scn = load_scenario(DATA / "crossing_s61803_068.yaml")
    far = HumanModel(centers=[[3.0, 3.0, 3.0]], radii=[0.1], velocities=[[0.0, 0.0, 0.0]])
    lim = arm_limits(elfin, scn)
    guarded = make_controller("clikfr", elfin, {"joint_limits": lim, "recovery": False},
                              period=scn.period_s, delay_samples=2)  # fmt: skip
    plain = make_controller("clikfr", elfin, {"joint_limits": lim, "recovery": False,
                            "guard": False}, period=scn.period_s, delay_samples=2)  # fmt: skip
    assert isinstance(guarded, PredictiveGuard)
    q0 = np.asarray(scn.start_q, dtype=float)
    T0 = elfin.fk(q0)
    T1 = T0.copy()
    T1[:3, 3] += [0.15, -0.1, 0.05]
    ref = LinePoseReference(T0, T1, 1.5)
    st = ArmState(q0, np.zeros(6), 0.0)
    guarded.reset(st)
    plain.reset(st)
    for k in range(60):
        st = ArmState(q0, np.zeros(6), k * scn.period_s)
        a, b = guarded.step(st, far, ref), plain.step(st, far, ref)
        assert np.array_equal(a.q, b.q) and np.array_equal(a.dq, b.dq)
    assert guarded.rollouts == 0


@pytest.mark.parametrize("name", ["crossing_s61803_068", "crossing_s17320_058"])
def test_the_guard_is_what_clears_these(name):
    """Plain CLIKFR is hit here; the guard switches behaviour and clears (the test can fail)."""
    scn = load_scenario(DATA / f"{name}.yaml")
    plain = run_scenario(_with(scn, guard=False), "clikfr")
    assert between_samples_min_distance(plain, substeps=4) < 0.0
    run = run_scenario(scn, "clikfr")
    assert between_samples_min_distance(run, substeps=4) >= 0.0
    assert run.metrics.reached and run.metrics.limit_violations == 0


@pytest.mark.parametrize("controller", ["clikfr", "nmpc"])
def test_the_evade_behaviour_is_what_clears_a_sweep_past_the_base(controller, monkeypatch):
    """A 110 mm sphere sweeps over the base at 0.56 m/s: every other behaviour (and the
    NMPC's plan) is predicted inside it; the evading one clears (the test can fail)."""
    from hrc_avoidance.guard import DEFAULT_BEHAVIOURS

    assert DEFAULT_BEHAVIOURS[-1].name == "evade"
    scn = load_scenario(DATA / "crossing_s1920_092.yaml")
    run = run_scenario(scn, controller)
    assert between_samples_min_distance(run, substeps=4) >= 0.0
    assert run.metrics.reached and run.metrics.limit_violations == 0
    kw = PredictiveGuard.__init__.__kwdefaults__
    monkeypatch.setitem(kw, "behaviours", DEFAULT_BEHAVIOURS[:-1])
    assert between_samples_min_distance(run_scenario(scn, controller), substeps=4) < -0.05


def test_switches_are_counted_and_the_brake_stays_in_the_limits(elfin):
    scn = load_scenario(DATA / "crossing_s61803_068.yaml")
    params = {"joint_limits": arm_limits(elfin, scn), "recovery": False}
    ctrl = make_controller("clikfr", elfin, params, period=scn.period_s, delay_samples=2)
    run_scenario(scn, ctrl, robot=elfin)
    assert ctrl.rollouts > 0 and ctrl.switches > 0
    assert set(ctrl.picks) - {"track"}, ctrl.picks
    # one braking step from a moving command: slower by at most a_max·T, inside the limits
    lim = params["joint_limits"]
    q = np.array(lim.upper) - 0.5  # v²/(2a) = 0.06 rad: room to brake at a_max
    dq = np.array(lim.velocity) * 0.5
    cmd = ctrl._brake_step(q, dq)
    assert cmd.mode is Mode.STOPPING
    assert np.all(cmd.q <= np.array(lim.upper)) and np.all(cmd.q >= np.array(lim.lower))
    assert np.all(np.abs(cmd.dq) <= np.abs(dq) + 1e-12)
    assert np.all(np.abs(cmd.dq - dq) <= np.array(lim.acceleration) * scn.period_s + 1e-9)


def test_measured_feedback_leaves_the_guard_off_unless_asked(elfin):
    """The Smith predictor's filter cannot be rolled out: guard off by default, an error if asked."""
    ctrl = make_controller("clikfr", elfin, {"measured_feedback": True, "recovery": False})
    assert not isinstance(ctrl, PredictiveGuard)
    with pytest.raises(InvalidParameter, match="measured_feedback"):
        make_controller("clikfr", elfin, {"measured_feedback": True, "guard": True})


def test_sync_sets_the_memory_and_the_nmpc_fallback_is_unguarded(elfin):
    """sync() moves the guard's start like CLIKFR's; the NMPC's fallback CLIKFR has no guard."""
    from hrc_avoidance.clikfr import CLIKFR

    nmpc = make_controller("nmpc", elfin, {})
    assert isinstance(nmpc.clikfr, CLIKFR)  # no guard, no recovery of its own (stop 27)
    q0 = np.radians([-90.0, -47.0, 55.0, 0.0, 78.0, 0.0])
    ref = LinePoseReference(elfin.fk(q0), elfin.fk(q0 + 0.05), 1.0)
    far = HumanModel(centers=[[3.0, 3.0, 3.0]], radii=[0.1])
    g = make_controller("clikfr", elfin, {"recovery": False})
    p = make_controller("clikfr", elfin, {"recovery": False, "guard": False})
    st = ArmState(q0, np.zeros(6), 0.2)
    for c in (g, p):
        c.reset(st)
        c.sync(q0 + 0.01, np.full(6, 0.05))
    a, b = g.step(st, far, ref), p.step(st, far, ref)
    assert np.array_equal(a.q, b.q)
    with pytest.raises(InvalidParameter):
        g.sync(np.zeros(5), np.zeros(5))


ESCAPE = Path(__file__).resolve().parents[1] / "data" / "escape" / "crossing_s41_001.yaml"


def test_the_nmpc_under_the_guard_clears_the_escape_case():
    """NMPC −131 mm here (the escape found swings joint 2 by 105°); with the guard's CLIKFR
    behaviours beside its plan it clears and reaches (test/sim/test_escape.py: hit without)."""
    scn = load_scenario(ESCAPE)
    run = run_scenario(
        dataclasses.replace(scn, controllers={**scn.controllers, "nmpc": {"guard": True}}), "nmpc"
    )
    assert between_samples_min_distance(run, substeps=4) >= 0.0
    assert run.metrics.reached and run.metrics.limit_violations == 0


def test_no_behaviour_holds_the_nmpc_off_without_a_clear_gain():
    """Head-on at 3080 mm/s nothing is predicted safe; a CLIKFR behaviour picked at the start
    used to be kept while the NMPC's plan was less than 10 mm better: 6.5 mm (the NMPC
    alone 43 mm). The primary within the hysteresis of the best is taken (the test can fail)."""
    scn = load_scenario("elfin5_dynamic_headon").with_overrides(speed_mm_s=3080)
    run = run_scenario(scn, "nmpc")
    assert run.metrics.min_distance_m > 0.03
    assert run.metrics.reached and run.metrics.limit_violations == 0


def test_nmpc_override_replaces_the_command_in_flight(elfin):
    from hrc_avoidance.nmpc import make_nmpc

    n = make_nmpc(elfin, {}, 1 / 30, 2)
    q0 = np.radians([-90.0, -47.0, 55.0, 0.0, 78.0, 0.0])
    st = ArmState(q0, np.zeros(6), 0.0)
    n.reset(st)
    ref = LinePoseReference(elfin.fk(q0), elfin.fk(q0 + 0.05), 1.0)
    n.step(st, HumanModel(centers=[[3.0, 3.0, 3.0]], radii=[0.1]), ref)
    u = q0 + 0.001
    n.override(u)
    assert np.array_equal(n._sent[-1], u) and not n._plan_solved
    with pytest.raises(InvalidParameter):
        n.override(np.zeros(5))


def test_the_loop_can_resync_either_guarded_controller(elfin):
    """AvoidanceLoop resyncs with sync() when offered, else resets: clikfr offers it, the
    guarded NMPC (whose NMPC has none) does not, so the loop resets it after the shield."""
    assert callable(getattr(make_controller("clikfr", elfin, {}), "sync", None))
    assert getattr(make_controller("nmpc", elfin, {}), "sync", None) is None


def test_the_guarded_nmpc_runs_through_shield_interventions():
    """The loop resets the guarded NMPC after each intervention (it offers no sync)."""
    run = run_scenario(load_scenario(DATA / "crossing_s42_010.yaml"), "nmpc", shield="tracked")
    assert run.metrics.shield_interventions > 0 and run.metrics.limit_violations == 0


def test_the_gate_sees_a_fast_sphere_crossing_between_samples(elfin):
    """The gate tests each sphere's whole predicted path: a 1.6 m/s sphere 1.2 m to one side
    now and 1.2 m to the other side at the horizon's end crosses the arm in between."""
    g = make_controller("clikfr", elfin, {"recovery": False})
    q0 = np.radians([-90.0, -47.0, 55.0, 0.0, 78.0, 0.0])
    g.reset(ArmState(q0, np.zeros(6), 0.0))
    tool = elfin.fk(q0)[:3, 3]
    H = g._steps * g.period  # 1.5 s: the sphere covers 2.4 m
    side = np.array([0.0, -1.0, 0.0])  # away from the base (the tool is at y = −0.69 m)
    crossing = HumanModel(
        centers=[tool + 1.2 * side], radii=[0.05], velocities=[-(2.4 / H) * side]
    )
    leaving = HumanModel(centers=[tool + 1.2 * side], radii=[0.05], velocities=[(2.4 / H) * side])
    assert g._near(0.0, crossing)
    assert not g._near(0.0, leaving)


@pytest.mark.parametrize("seed", range(6))
def test_compiled_rollouts_equal_the_python_loop(elfin, seed):
    """Every behaviour's rollout in one compiled call = the same steps one at a time:
    more spheres than CLIKFR's rows (the nearest get rows), a plane, a held-back task."""
    rng = np.random.default_rng(100 + seed)
    lim = elfin.limits
    g = make_controller("clikfr", elfin, {"recovery": False}, period=1 / 30, delay_samples=2)
    assert isinstance(g, PredictiveGuard) and g.compiled
    q = rng.uniform(lim.lower * 0.8, lim.upper * 0.8)
    T0 = elfin.fk(q)
    T1 = T0.copy()
    T1[:3, 3] += rng.uniform(-0.3, 0.3, 3)
    ref = LinePoseReference(T0, T1, 2.0, t_start=0.05 * (seed % 3))  # a recovery plan's start
    k = int(rng.integers(1, 30))
    tool = T0[:3, 3]
    human = HumanModel(
        centers=tool + rng.uniform(-0.4, 0.4, (k, 3)),
        radii=rng.uniform(0.03, 0.12, k),
        velocities=rng.uniform(-0.5, 0.5, (k, 3)),
        planes=(Plane(np.array([0.0, 1.0, 0.0]), 0.6),) if seed % 2 else (),
        stamp=0.02,
    )
    st = ArmState(q, np.zeros(6), 0.1)
    g.reset(st)
    g._task, g._delay_s = ref, 0.1 * seed  # as if held back by earlier pauses
    g._dq = rng.uniform(-0.3, 0.3, 6)
    for i in [*range(len(g.behaviours)), -1]:
        for bound in (-np.inf, 0.05):
            a = g._rollout_compiled(i, st, human, ref, bound, 0, None)
            b = g._rollout_python(i, st, human, ref, bound, 0, None)
            assert a is not None and b[1] is not None
            assert a[0] == pytest.approx(b[0], abs=1e-9), (i, bound)
            np.testing.assert_allclose(a[1].q, b[1].q, atol=1e-12)
            np.testing.assert_allclose(a[1].dq, b[1].dq, atol=1e-10)
            assert a[1].mode is b[1].mode
            if i >= 0:
                assert a[1].min_distance == pytest.approx(b[1].min_distance, abs=1e-12)
                assert a[1].info["active_rows"] == b[1].info["active_rows"]
