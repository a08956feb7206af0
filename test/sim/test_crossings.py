"""Crossing generator invariants: plain tracking penetrates, the start is clear, the path is IK-feasible."""

import math
import subprocess
import sys

import numpy as np
import pytest
from hrc_kinematics.trajectory import LinePoseReference
from hrc_sim.crossings import CrossingConfig, generate, write
from hrc_sim.runner import (
    arm_limits,
    between_samples_min_distance,
    run_scenario,
    start_configuration,
)
from hrc_sim.scenarios import load_scenario

from hrc_kinematics import load_robot


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    out = tmp_path_factory.mktemp("crossings")
    return [write(raw, out) for raw in generate(seed=7, count=3)]


@pytest.fixture(scope="module")
def robot():
    return load_robot("elfin5")


def test_files_are_ordinary_scenarios(files):
    for f in files:
        s = load_scenario(f)
        assert s.robot == "elfin5" and s.delay_samples == 2
        assert s.period_s == pytest.approx(1 / 30, rel=1e-6)
        assert 2.0 <= s.duration_s <= 4.0
        assert 1 <= len(s.spheres) <= 3 and len(s.planes) <= 1
        for sp in s.spheres:
            assert 0.04 - 1e-9 <= sp.radius <= 0.12 + 1e-9
        v = np.linalg.norm(s.sphere_velocities(), axis=1)
        assert np.all((v >= 0.2 - 1e-6) & (v <= 1.6 + 1e-6))


def test_plain_tracking_penetrates_and_start_is_clear(files, robot):
    for f in files:
        s = load_scenario(f)
        run = run_scenario(s, "none", max_time_s=s.duration_s + 0.5, robot=robot)
        assert run.distance[0] >= 0.05, f.name
        assert between_samples_min_distance(run) < 0.0, f.name
        assert run.metrics.limit_violations == 0


def test_no_sphere_runs_into_a_capsule_no_joint_moves(files, robot):
    """Rule (d): link 1 (on the joint-1 axis) stays ≥ 50 mm clear of every sphere path."""
    from hrc_kinematics.geometry import capsule_sphere

    static = [i for i in range(len(robot.capsules)) if i not in robot.moving_capsules]
    assert [robot.capsules[i].name for i in static] == ["link1"]
    seg = robot.capsule_segments(np.zeros(6))[static]
    for f in files:
        s = load_scenario(f)
        for t in np.arange(0.0, s.max_time_s, 0.005):  # finer than the generator's 10 ms
            o = s.obstacles_at(float(t))
            d = capsule_sphere(seg[:, 0], seg[:, 1], robot.capsule_radii[static], o.centers,
                               o.radii).distance  # fmt: skip
            assert d.min() >= 0.05 - 0.0081, (f.name, t)  # 1.6 m/s × 5 ms between checks


def test_no_sphere_passes_through_the_table_top(files):
    """Rule (e), checked every 1 ms against the camera scene's own table slab (a box)."""
    from hrc_sim.camera.scene import Scene

    sc = Scene()
    x0, x1, y0, y1 = sc.table_bounds_xy
    lo = np.array([x0, y0, sc.table_top_z_m - sc.table_thickness_m])
    hi = np.array([x1, y1, sc.table_top_z_m])
    for f in files:
        s = load_scenario(f)
        for t in np.arange(0.0, s.max_time_s, 0.001):
            o = s.obstacles_at(float(t))
            gap = np.linalg.norm(o.centers - np.clip(o.centers, lo, hi), axis=1)
            assert np.all(gap >= o.radii - 0.0016), (f.name, t)  # 1.6 m/s × 1 ms


def test_a_hand_rising_through_the_table_is_rejected():
    """crossing_s1_006 (family 1): the hand comes up from z = −0.62 m through the table top."""
    from pathlib import Path

    import yaml
    from hrc_sim.crossings import through_table

    data = Path(__file__).resolve().parents[1] / "data" / "crossings"
    raw = yaml.safe_load((data / "crossing_s1_006.yaml").read_text())
    assert through_table(raw["obstacles"]["spheres"], raw["max_time_s"])
    assert not through_table(raw["obstacles"]["spheres"], 1.0)  # still far below at 1 s


def test_path_is_ik_feasible_inside_the_limits(files, robot):
    cfg = CrossingConfig()
    lo = robot.limits.lower + cfg.path_margin_rad - 1e-6
    hi = robot.limits.upper - cfg.path_margin_rad + 1e-6
    for f in files:
        s = load_scenario(f)
        q = start_configuration(robot, s, arm_limits(robot, s))
        ref = LinePoseReference(robot.fk(q), s.goal_pose, s.duration_s)
        for t in np.linspace(0, s.duration_s, 31)[1:]:
            res = robot.ik(ref.sample(t).pose, q_seed=q)  # independent analytic IK
            assert res.success, (f.name, t)
            assert np.max(np.abs(res.q - q)) < 0.5, (f.name, t)  # same branch, continuous
            q = res.q
            assert np.all(q >= lo) and np.all(q <= hi), (f.name, t)
            assert abs(math.sin(q[4])) >= cfg.wrist_min_sin - 1e-6
            assert np.linalg.svd(robot.jacobian(q), compute_uv=False)[-1] >= cfg.sigma_min - 1e-3


def test_same_seed_same_files_other_seed_other_files():
    a, b = generate(seed=11, count=1), generate(seed=11, count=1)
    assert a == b
    assert generate(seed=12, count=1)[0]["obstacles"] != a[0]["obstacles"]


def test_cli_generates_files(tmp_path):
    out = tmp_path / "gen"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "hrc_bringup.cli",
            "scenario",
            "generate",
            "crossings",
            "--seed",
            "5",
            "--count",
            "1",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    (f,) = out.glob("*.yaml")
    assert load_scenario(f).extra["generator"] == "hrc_sim.crossings"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "hrc_bringup.cli",
            "scenario",
            "generate",
            "crossings",
            "--count",
            "0",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
    )
    assert r.returncode != 0 and "count" in r.stderr


def test_bench_rows_and_summaries(files):
    from hrc_bringup.commands.bench_crossings import escape_bound, run_crossings, splits, summarize

    rows = run_crossings(files[:2], ["none"], workers=1)
    assert [r["file"] for r in rows] == [f.name for f in files[:2]]
    s = summarize(rows)
    assert s["n"] == 2 and s["collision_free"] == 0.0 and s["min_mm"] < 0
    assert s["limit_violations"] == 0 and s["step_p99_s"] >= s["step_p50_s"] > 0
    sp = splits(rows)
    assert sum(sp[f"{n} sphere(s)"]["n"] for n in (1, 2, 3)) == 2
    assert sp["plane"]["n"] + sp["no plane"]["n"] == 2
    b = escape_bound(files[0])
    assert isinstance(b["feasible"], bool) and b["escape_margin_m"] is not None
