"""The offline escape search (hrc_sim.escape): a verified escape where both controllers are hit,
and none where a sphere sits on the column no joint moves."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from hrc_sim.escape import EscapeParams, find_escape, verify
from hrc_sim.runner import arm_limits, between_samples_min_distance, run_scenario
from hrc_sim.scenarios import SphereSpec, load_scenario

from hrc_kinematics import load_robot

FILE = Path(__file__).resolve().parents[1] / "data" / "escape" / "crossing_s41_001.yaml"
QUICK = EscapeParams(random_starts=0, controller_starts=())


@pytest.fixture(scope="module")
def robot():
    return load_robot("elfin5")


@pytest.fixture(scope="module")
def scn():
    return load_scenario(FILE)


@pytest.mark.parametrize("controller", ["clikfr", "nmpc"])
def test_both_controllers_are_hit_here(scn, robot, controller):
    """What makes the case worth a test: a collision a controller could have avoided.

    Without the predictive guard (hrc_avoidance.guard), which clears it for both.
    """
    plain = dataclasses.replace(scn, controllers={**scn.controllers, controller: {"guard": False}})
    run = run_scenario(plain, controller, robot=robot)
    assert between_samples_min_distance(run, substeps=4) < 0.0


def test_an_escape_exists_and_is_executable(scn, robot):
    res = find_escape(scn, robot, QUICK)
    assert res.escapable and res.best_separation_m >= 0.0
    assert res.start == "held"  # the NLP from the held arm, not a replayed run
    lim = arm_limits(robot, scn)
    q, T, d = res.q, scn.period_s, scn.delay_samples
    assert np.allclose(q[: d + 1], q[0])  # the commands in flight when it starts
    v = np.diff(q, axis=0) / T
    a = np.diff(np.vstack([q[:1], q]), n=2, axis=0) / T**2
    assert np.all(np.abs(v) <= lim.velocity + 1e-6)
    assert np.all(np.abs(a) <= lim.acceleration + 1e-6)
    assert np.all((q >= lim.lower) & (q <= lim.upper))
    # Replaying the verified trajectory gives the same separation (the bench's metric).
    sep, q2 = verify(scn, robot, q)
    assert np.allclose(q2, q) and sep == pytest.approx(res.best_separation_m, abs=1e-9)
    # The window ends when every sphere has left reach (nothing later can touch the arm).
    after = scn.obstacles_at(res.window_s + T).centers
    assert np.all(np.linalg.norm(after, axis=1) > EscapeParams().reach_m)


def test_no_escape_from_a_sphere_on_the_column(scn, robot):
    """Link 1 sits on the joint-1 axis: no joint moves it away from a sphere resting there."""
    column = SphereSpec(name="on_column", center=np.array([0.0, 0.0, 0.17]), radius=0.06,
                        velocity=np.zeros(3))  # fmt: skip
    blocked = dataclasses.replace(scn, spheres=(*scn.spheres, column))
    res = find_escape(blocked, robot, QUICK)
    assert res.static_separation_m < 0.0
    assert not res.escapable and res.best_separation_m < 0.0


def test_the_deadline_lies_before_the_contact(scn, robot):
    """Tracking plainly until ``decide_s`` still leaves an escape; ``lead_s`` is what is owed."""
    from hrc_sim.escape import escape_deadline

    dl = escape_deadline(scn, robot)
    assert dl is not None
    assert 0.0 <= dl.decide_s < dl.contact_s
    assert dl.lead_s == pytest.approx(dl.contact_s - dl.decide_s)
    assert dl.separation_m >= 0.0
    plain = run_scenario(scn, "none", robot=robot)
    assert between_samples_min_distance(plain, substeps=4) < 0.0  # plain tracking is hit


def test_cli_reports_and_writes_json(tmp_path):
    import json
    import subprocess
    import sys

    out = tmp_path / "escape.json"
    cmd = [sys.executable, "-m", "hrc_bringup.cli", "scenario", "escape", str(FILE), "no_such_file",
           "--random-starts", "0", "--controller-starts", "--json", str(out)]  # fmt: skip
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 2  # one unreadable input: reported, the rest still searched
    assert "no_such_file" in r.stderr and "1 of 1 escapable" in r.stdout
    (row,) = json.loads(out.read_text())["rows"]
    assert row["escapable"] and row["best_separation_m"] >= 0.0 and row["start"] == "held"
