"""Scenario files load and validate; every thesis scenario runs (smoke length) with 0 limit violations."""

import json

import numpy as np
import pytest
from hrc_sim.errors import InvalidScenario
from hrc_sim.runner import run_scenario, sweep_points
from hrc_sim.scenarios import list_scenarios, load_scenario, rpy_matrix, scenario_from_mapping

THESIS = [n for n in list_scenarios() if not n.endswith("_nmpc")]


def minimal(**extra):
    raw = {
        "name": "t",
        "robot": "planar3",
        "task": {
            "start": {"position_mm": [-200, 400, 0], "rpy_deg": [0, 0, 90]},
            "goal": {"position_mm": [200, 400, 0], "rpy_deg": [0, 0, 90]},
            "duration_s": 3.3,
        },
    }
    raw.update(extra)
    return raw


def test_every_thesis_scenario_is_shipped():
    for name in [
        "planar3_static_sphere",
        "planar3_static_plane",
        "planar3_singularity_undamped",
        "planar3_singularity_damped",
        "planar3_dynamic_sphere",
        "elfin5_thesis_static_arm",
        "elfin5_thesis_torso",
        "elfin5_thesis_dynamic",
        "elfin5_static_arm",
        "elfin5_torso",
        "elfin5_dynamic",
        "elfin5_dynamic_headon",
    ]:
        assert name in THESIS


def test_mm_and_deg_fields_are_converted_to_si_once():
    s = scenario_from_mapping(
        minimal(
            obstacles={
                "spheres": [
                    {"center_mm": [0, 450, 0], "radius_mm": 50, "velocity_mm_s": [-40, 0, 0]}
                ]
            }
        )
    )
    np.testing.assert_allclose(s.spheres[0].center, [0, 0.45, 0])
    assert s.spheres[0].radius == pytest.approx(0.05)
    np.testing.assert_allclose(s.obstacles_at(2.0).centers[0], [-0.08, 0.45, 0])
    np.testing.assert_allclose(s.goal_pose[:3, :3], rpy_matrix([0, 0, np.pi / 2]), atol=1e-12)


def test_direction_spheres_move_at_the_scenario_speed_and_overrides_apply():
    s = scenario_from_mapping(
        minimal(
            speed_mm_s=60,
            obstacles={
                "spheres": [{"center_m": [0, 0, 0], "radius_m": 0.05, "direction": [3, 4, 0]}]
            },
        )
    )
    np.testing.assert_allclose(s.sphere_velocities()[0], [0.036, 0.048, 0])
    fast = s.with_overrides(speed_mm_s=300, delay_samples=2)
    assert fast.delay_samples == 2
    np.testing.assert_allclose(np.linalg.norm(fast.sphere_velocities()[0]), 0.3)


def test_the_thesis_sweep_covers_every_speed_with_both_delays():
    pts = sweep_points(load_scenario("elfin5_thesis_dynamic"))
    assert {v for v, _ in pts} == {10, 20, 40, 60, 80, 100, 150, 200}
    assert {d for _, d in pts} == {0, 2}


def test_reference_numbers_are_matched_by_speed_and_delay():
    s = load_scenario("elfin5_thesis_dynamic")
    assert s.reference_for(80.0, 0)["min_distance_mm"] == -2.6
    assert s.reference_for(80.0, 2) == {}


@pytest.mark.parametrize(
    ("raw", "match"),
    [
        (minimal(robot=""), "robot"),
        (minimal(bogus=1), "unknown field"),
        (minimal(delay_samples=-1), "delay_samples"),
        (
            minimal(obstacles={"spheres": [{"center_mm": [0, 0], "radius_mm": 5}]}),
            r"center_mm.*3 numbers",
        ),
        (minimal(obstacles={"spheres": [{"center_mm": [0, 0, 0], "radius_mm": -5}]}), "positive"),
        (
            minimal(
                obstacles={
                    "spheres": [{"center_mm": [0, 0, 0], "radius_mm": 5, "direction": [1, 0, 0]}]
                }
            ),
            "speed_mm_s",
        ),
        (minimal(obstacles={"clouds": []}), "unknown obstacle kind"),
    ],
)
def test_bad_scenarios_raise_invalid_scenario_naming_the_field(raw, match):
    with pytest.raises(InvalidScenario, match=match):
        scenario_from_mapping(raw, "bad.yaml")


def test_scenario_files_load_from_any_path(tmp_path):
    import yaml

    p = tmp_path / "mine.yaml"
    p.write_text(yaml.safe_dump(minimal()))
    assert load_scenario(p).name == "t"
    with pytest.raises(InvalidScenario, match="no such scenario"):
        load_scenario("does_not_exist")
    bad = tmp_path / "bad.yaml"
    bad.write_text("robot: [unclosed")
    with pytest.raises(InvalidScenario, match="not valid YAML"):
        load_scenario(bad)


@pytest.mark.parametrize("name", THESIS)
@pytest.mark.parametrize("controller", ["clikfr", "clikfr_thesis", "none"])
def test_every_scenario_runs_a_smoke_length_with_zero_limit_violations(name, controller):
    s = load_scenario(name)
    run = run_scenario(s, controller, max_time_s=s.smoke_time_s)
    m = run.metrics
    assert m.limit_violations == 0
    assert m.steps > 10 and len(run.t) == m.steps + 1
    assert np.all(np.isfinite(run.q))
    json.dumps(m.to_dict())  # JSON-ready
    for key in (
        "scenario",
        "robot",
        "controller",
        "speed_mm_s",
        "delay_samples",
        "reached",
        "normalized_time",
        "min_distance_m",
        "compute_time_s",
        "step_time_p50_s",
        "step_time_p99_s",
        "position_error_m",
        "orientation_error_rad",
        "limit_violations",
        "reference",
    ):
        assert key in m.to_dict()


def test_plain_tracking_penetrates_the_headon_sphere_by_at_least_50_mm():
    s = load_scenario("elfin5_dynamic_headon").with_overrides(speed_mm_s=300)
    assert run_scenario(s, "none").metrics.min_distance_m <= -0.05


def test_clikfr_keeps_clear_of_the_headon_sphere_at_300_mm_s_with_delay_2():
    s = load_scenario("elfin5_dynamic_headon").with_overrides(speed_mm_s=300, delay_samples=2)
    m = run_scenario(s, "clikfr").metrics
    assert m.min_distance_m > 0.0
    assert m.reached and m.limit_violations == 0


def test_bench_plan_runs_each_scenario_with_the_controllers_its_file_names():
    from hrc_sim.runner import bench_plan

    plan = bench_plan(["elfin5_dynamic_sphere_nmpc", "planar3_static_sphere"])
    assert [c for _, c in plan] == ["clikfr", "nmpc", "clikfr_thesis", "clikfr"]
    headon = bench_plan(["elfin5_dynamic_headon"])
    speeds = sorted({s.speed_mm_s for s, _ in headon})
    assert speeds[0] == 20 and speeds[-1] == 3000
    assert {c for _, c in headon} == {"none", "clikfr_thesis", "clikfr", "nmpc"}
    assert {s.delay_samples for s, _ in headon} == {2}


def test_run_metrics_count_the_controllers_fallbacks():
    from hrc_avoidance.controllers import make_controller
    from hrc_sim.runner import arm_limits

    from hrc_kinematics import load_robot

    s = load_scenario("planar3_dynamic_sphere_nmpc")
    robot = load_robot(s.robot)
    params = {**s.controllers["nmpc"], "codegen": False, "time_budget_s": 1e-9}
    params["joint_limits"] = arm_limits(robot, s)
    ctrl = make_controller("nmpc", robot, params, period=s.period_s, delay_samples=0)
    m = run_scenario(s, ctrl, max_time_s=0.3, robot=robot).metrics
    assert m.fallbacks == m.steps == 10  # every solve over its (impossible) budget
    assert m.to_dict()["fallbacks"] == 10 and m.limit_violations == 0
    assert run_scenario(s, "clikfr", max_time_s=0.3).metrics.fallbacks == 0


def test_between_samples_distance_is_never_above_the_sampled_minimum():
    from hrc_sim.runner import between_samples_min_distance

    s = load_scenario("elfin5_dynamic_headon").with_overrides(speed_mm_s=2000)
    run = run_scenario(s, "none", max_time_s=1.5)
    between = between_samples_min_distance(run, substeps=4)
    assert between <= run.metrics.min_distance_m
    assert between >= run.metrics.min_distance_m - 0.2  # one sample moves the sphere 67 mm


def test_sweep_table_puts_controllers_side_by_side_and_finds_the_highest_safe_speed(tmp_path):
    from hrc_sim.report import sweep_table, write_html

    def row(ctrl, v, d, between=None, fb=0):
        r = {
            "scenario": "s",
            "controller": ctrl,
            "speed_mm_s": v,
            "delay_samples": 2,
            "min_distance_m": d,
            "reached": True,
            "normalized_time": 1.0,
            "fallbacks": fb,
            "step_time_p50_s": 1e-5,
            "limit_violations": 0,
        }
        if between is not None:
            r["min_distance_between_samples_m"] = between
        return r

    rows = [
        row("a", 20, 0.01),
        row("a", 60, 0.02),
        row("a", 100, -0.01),
        row("a", 200, 0.01),  # safe again, but 100 mm/s was not
        row("b", 20, -0.05),
        row("b", 60, 0.03),
        row("c", 20, 0.01, between=-0.001),  # only the between-samples minimum fails
        row("x", 20, 0.5, fb=3),  # not asked for
    ]
    sw = sweep_table(rows, "s", ["a", "b", "c", "d"])
    assert sw["controllers"] == ["a", "b", "c"]
    assert sw["highest_safe"] == {"a": 60, "b": None, "c": None}
    assert [r["speed_mm_s"] for r in sw["rows"]] == [20, 60, 100, 200]
    assert "b" not in sw["rows"][2] and sw["rows"][0]["c"]["min_distance_between_samples_mm"] == -1
    json.dumps(sw)
    for r in rows:
        r.update(robot="r", compute_time_s=0.1, position_error_m=0.0, orientation_error_rad=0.0)
    page = write_html(rows, tmp_path / "r.html", sweep=sw).read_text()
    assert "Speed sweep" in page and page.count("class='badcell'") == 3


def test_clikfr_passes_under_the_static_forearm_and_reaches_the_goal():
    m = run_scenario(load_scenario("elfin5_static_arm"), "clikfr").metrics
    assert m.reached and m.min_distance_m > 0.02 and m.limit_violations == 0
