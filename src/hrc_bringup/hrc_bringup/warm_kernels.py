"""Compile every numba kernel the nodes run, once, into the on-disk cache (``make setup``).

The nodes warm up before they subscribe (``hrc_perception.warmup``, ``hrc_avoidance.loop``), but
on a fresh clone that means compiling: measured here 8.3 s for perception and 14.5 s for the
avoidance node (CLIKFR + the tracked shield), longer than the demo's 20 s replay leaves before
the arm must move. Compiled here at set-up, the nodes load the cache in well under a second.

The cache is cleared first: numba keys a cached kernel on its own file only, so a kernel that
calls one from another file (the shield's ``period_kernel`` → ``hrc_kinematics._kernels``)
would keep running the old callee after that file changed. ``make`` runs this whenever a
source file of these packages changed; a run that skips ``make`` (``python -m …``, pytest, a
node after ``git pull``) is covered at import by ``hrc_kinematics._numba_cache``, which flushes
only the kernels whose callees' files changed.

Usage: ``python -m hrc_bringup.warm_kernels`` (prints the seconds per part).
"""

from __future__ import annotations

import sys
import time
from importlib import resources

import numpy as np

__all__ = ["main"]


#: The packages whose numba kernels the nodes run.
PACKAGES = ("hrc_kinematics", "hrc_avoidance", "hrc_perception")


def clear_cache() -> int:
    """Remove the numba cache files (index ``.nbi``, code ``.nbc``) of :data:`PACKAGES`."""
    from pathlib import Path

    gone = 0
    for name in PACKAGES:
        root = Path(str(resources.files(name)))
        for f in [*root.rglob("__pycache__/*.nbi"), *root.rglob("__pycache__/*.nbc")]:
            try:
                f.unlink(missing_ok=True)
                gone += 1
            except OSError:  # a read-only install: numba caches elsewhere then
                pass
    return gone


def main() -> int:
    """Warm the perception pipeline (the demo's config) and the avoidance loop (CLIKFR, NMPC)."""
    cleared = clear_cache()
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
    print(f">> compiled kernels ({done}; {time.perf_counter() - t0:.1f} s; {cleared} stale "
          f"cache files removed first)", file=sys.stderr)  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
