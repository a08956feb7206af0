"""``hrc scenario run --trace OUT.npz``: every control sample of a run.

Enough to recompute the separation and the arm speed at contact without hrc.

Arrays (SI units, robot base frame; n samples, 6 joints, k spheres, p planes):

* ``t`` (n,) sample time (s);
* ``q`` (n, 6) actual joint positions (rad); ``q_cmd`` (n, 6) the command the arm last
  applied at that sample (after its limits);
* ``sphere_centers`` (n, k, 3), ``sphere_radii`` (n, k): the true obstacles at each sample;
* ``plane_normals`` (n, p, 3), ``plane_offsets`` (n, p): true planes, as
  :class:`hrc_kinematics.obstacles.Plane` — signed distance ``n·x + offset``, positive on the
  robot's side;
* ``capsule_radii`` (c,), ``joint_names``, ``capsule_names``, ``robot`` for the arm model.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def write_trace(run: Any, path: str | Path) -> Path:
    """Write ``run`` (a :class:`~hrc_sim.runner.RunResult` with ``q_cmd``) to ``path`` (.npz)."""
    sc, t = run.scenario, np.asarray(run.t, dtype=float)
    obs = [sc.obstacles_at(float(x)) for x in t]
    p = len(sc.planes)
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        out,
        t=t,
        q=np.asarray(run.q, dtype=float),
        q_cmd=np.asarray(run.q_cmd, dtype=float),
        sphere_centers=np.array([o.centers for o in obs]).reshape(len(t), -1, 3),
        sphere_radii=np.array([o.radii for o in obs]).reshape(len(t), -1),
        plane_normals=np.array([[pl.normal for pl in o.planes] for o in obs]).reshape(
            len(t), p, 3
        ),
        plane_offsets=np.array([[pl.offset for pl in o.planes] for o in obs]).reshape(len(t), p),
        capsule_radii=np.asarray(run.robot.capsule_radii, dtype=float),
        joint_names=np.array(run.robot.joint_names),
        capsule_names=np.array([c.name for c in run.robot.capsules]),
        robot=np.array(run.robot.name),
    )
    return out
