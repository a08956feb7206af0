"""A generated crossing rendered into a bag (``hrc bags make --scenario``) through the launched
graph: bag replay → perception → avoidance (shield tracked) → simulated Elfin. Lean: one
crossing, the graph as ``hrc demo`` launches it with the scenario's task."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import yaml

pytestmark = pytest.mark.ros

CROSSING = Path(__file__).parents[1] / "data/crossings/crossing_s0_000.yaml"


def _graph(bag: Path, task: dict, out: Path) -> list:
    from hrc_bringup.launcher import NodeSpec, load_graph
    from hrc_bringup.run_report import RUN_TOPICS

    cfg_dir = Path(str(resources.files("hrc_bringup") / "config"))
    text = Path(str(resources.files("hrc_bringup") / "graphs" / "demo.yaml")).read_text()
    data = yaml.safe_load(text.replace("BAG", str(bag)).replace("CONFIG_DIR", str(cfg_dir)))
    for n in data["nodes"]:
        if n["name"] == "bag_replay":
            # Looped as the demo (perception may start seconds after the replay on a loaded
            # machine); the run ends when the arm has reached the goal.
            n["params"]["loop"] = True
        if n["name"] == "avoidance_node":
            n["params"].update(poses=task["poses"], duration=task["duration"], shield="tracked")
        if n["name"] == "sim_node":
            n["params"]["q0"] = task["q0"]
    specs, _ = load_graph(data, "scenario")
    rec = NodeSpec("bag_record", "hrc_sim.ros.recorder", {"output": str(out), "topics": RUN_TOPICS},
                   on_exit="ignore", group="control")  # fmt: skip
    return [rec, *specs]


def test_a_crossing_bag_runs_through_the_graph(tmp_path, domain_id):
    from hrc_bringup.launcher import run_graph
    from hrc_bringup.run_report import load_run
    from hrc_sim.ros.make_bags import make_scenario_bag, scenario_task
    from hrc_sim.scenarios import load_scenario

    scn = load_scenario(CROSSING)
    bag = tmp_path / "bag"
    counts = make_scenario_bag(bag, scn, extra_s=0.5)
    assert sum(counts.values()) == round((scn.duration_s + 0.5) * 30)
    task = scenario_task(scn)
    out = tmp_path / "run"
    lines: list[str] = []
    code = run_graph(_graph(bag, task, out), domain_id=domain_id, timeout_s=90.0,
                     log=lines.append)  # fmt: skip
    assert code == 0, lines
    rows = load_run(out)
    models = [m for _, m in rows["/hrc/human_model"]]
    assert len(models) > 30
    # The crossing hand was perceived in the replayed frames.
    assert any(len(m.spheres) > 0 for m in models)
    st = [s for _, s in rows["/hrc/status"]]
    assert st and st[-1].goal_reached, "the arm did not reach the scenario's goal in 90 s"
    v = np.array([m.velocity for _, m in rows["/hrc/joint_command"]])
    assert np.abs(v).max() <= 1.57 + 1e-9  # within the Elfin's velocity limit
