"""Compile every numba kernel the nodes run, once, into the on-disk cache (``make setup``).

The nodes warm up before they subscribe (``hrc_perception.warmup``, ``hrc_avoidance.loop``), but
on a fresh clone that means compiling: measured here 8.3 s for perception and 14.5 s for the
avoidance node (CLIKFR + the tracked shield), longer than the demo's 20 s replay leaves before
the arm must move. Compiled here at set-up, the nodes load the cache in well under a second.

Usage: ``python -m hrc_bringup.warm_kernels`` (prints the seconds per part).
"""

from __future__ import annotations

import sys
import time
from importlib import resources

import numpy as np

__all__ = ["main"]


def main() -> int:
    """Warm the perception pipeline (the demo's config) and the avoidance loop (CLIKFR, NMPC)."""
    from hrc_avoidance.controllers import make_controller
    from hrc_avoidance.loop import Task, warm_up
    from hrc_kinematics.transforms import homogeneous, rpy_to_matrix
    from hrc_perception.config import load_config
    from hrc_perception.warmup import warm_up as warm_perception

    from hrc_kinematics import load_robot

    t0 = time.perf_counter()
    cfg = load_config(resources.files("hrc_bringup") / "config" / "perception_synthetic.yaml")
    parts = {"perception": warm_perception(cfg)}
    robot = load_robot("elfin5")
    task = Task(goals=(homogeneous(rpy_to_matrix([np.pi, 0.0, np.pi / 2]), [0.4, 0.1, 0.3]),))
    for name in ("clikfr", "nmpc"):
        ctrl = make_controller(name, robot, {}, period=1 / 30, delay_samples=2)
        parts[name] = warm_up(robot, ctrl, task, period=1 / 30, delay_samples=2)
    done = ", ".join(f"{k} {v:.1f} s" for k, v in parts.items())
    print(f">> compiled kernels ({done}; {time.perf_counter() - t0:.1f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
