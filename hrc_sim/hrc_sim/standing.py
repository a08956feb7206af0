"""A standing person seen by the synthetic D415: how still do the perceived spheres and plane stay?

A person who does not move should read as not moving (issue 11: sphere speed p90 ≤ 0.05 m/s).
Each case draws a position across the table (x 0.78–0.95 m, |y| ≤ 0.2 m, the reach target out
of the person's reach is redrawn) and a camera noise seed, runs the real :class:`Perception`
(steady spheres and plane on, the default) over ``frames`` frames and scores the frames after
the first ``settle`` (track start-up): the p90 of the person spheres' tracked speeds and the
largest frame-to-frame step of the torso plane's offset (its distance from the robot base).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["StandingCase", "standing_person_case", "standing_person_cases"]

#: The person's positions drawn (base frame, m): across the table from the robot.
X_RANGE_M = (0.78, 0.95)
Y_RANGE_M = (-0.2, 0.2)


@dataclass(frozen=True)
class StandingCase:
    """One standing person, scored.

    Attributes:
        position_xy: where the person stands (m).
        camera_seed: noise seed of the synthetic D415.
        speed_p50: median tracked speed of the person spheres (m/s).
        speed_p90: their p90 (m/s).
        speed_p90_all: p90 over every sphere, unknown objects too (m/s).
        plane_step_max_m: largest frame-to-frame change of the torso plane's offset (m).
        frames_without_plane: scored frames with no torso plane.
    """

    position_xy: tuple[float, float]
    camera_seed: int
    speed_p50: float
    speed_p90: float
    speed_p90_all: float
    plane_step_max_m: float
    frames_without_plane: int


def standing_person_cases(
    n: int, seed: int = 7, *, frames: int = 45, settle: int = 10
) -> list[StandingCase]:
    """``n`` standing-person cases drawn from ``seed`` (see the module docstring)."""
    from hrc_sim.camera.errors import UnreachableTarget

    if n < 0 or frames <= settle + 1 or settle < 0:
        raise ValueError(f"need n >= 0 and frames > settle + 1 >= 1, got {n}, {frames}, {settle}")
    rng = np.random.default_rng(seed)
    out: list[StandingCase] = []
    while len(out) < n:
        pos = (float(rng.uniform(*X_RANGE_M)), float(rng.uniform(*Y_RANGE_M)))
        cam_seed = int(rng.integers(1000))
        try:
            out.append(standing_person_case(pos, cam_seed, frames=frames, settle=settle))
        except UnreachableTarget:
            continue
    return out


def standing_person_case(
    position_xy: tuple[float, float],
    camera_seed: int,
    *,
    frames: int = 45,
    settle: int = 10,
    config: Mapping[str, Any] | None = None,
) -> StandingCase:
    """One standing person at ``position_xy`` (base frame, m) seen with noise ``camera_seed``.

    ``config``: :class:`PerceptionConfig` fields to set beside the cell's camera and workspace.

    Raises ``hrc_sim.camera.errors.UnreachableTarget`` where the person's reach target (never
    used) cannot be placed, as :func:`standing_person_cases` redraws.
    """
    from hrc_perception.cloud import Cloud
    from hrc_perception.config import PerceptionConfig
    from hrc_perception.pipeline import Perception

    from hrc_sim.camera import SyntheticD415, default_scene, reaching_person
    from hrc_sim.camera.obstacle_scenes import CELL_WORKSPACE

    if frames <= settle + 1 or settle < 0:
        raise ValueError(f"need frames > settle + 1 >= 1, got {frames}, {settle}")
    pos = (float(position_xy[0]), float(position_xy[1]))
    person = reaching_person(start_s=1e3, position_xy=pos)  # never starts its reach
    cam = SyntheticD415(seed=int(camera_seed))
    scene = default_scene(person)
    cfg = PerceptionConfig(
        extrinsic=cam.T_base_camera,
        workspace_min=np.array(CELL_WORKSPACE[0]),
        workspace_max=np.array(CELL_WORKSPACE[1]),
        **dict(config or {}),
    )
    perc = Perception(cfg)
    person_sp: list[NDArray[np.float64]] = []
    all_sp: list[NDArray[np.float64]] = []
    offsets: list[float] = []
    missing = 0
    for k in range(frames):
        fr = cam.render(scene, t=k / 30)
        m = perc.process(Cloud(fr.xyz, fr.rgb, stamp=fr.stamp))
        if k < settle:
            continue
        sp = np.linalg.norm(m.velocities, axis=1)
        person_sp.append(sp[m.is_person])
        all_sp.append(sp)
        if m.planes:
            offsets.append(m.planes[0].offset)
        else:
            missing += 1
    ps, al = np.concatenate(person_sp), np.concatenate(all_sp)
    steps = np.abs(np.diff(offsets)) if len(offsets) > 1 else np.zeros(1)
    return StandingCase(
        pos, int(camera_seed),
        float(np.median(ps)) if ps.size else float("nan"),
        float(np.percentile(ps, 90)) if ps.size else float("nan"),
        float(np.percentile(al, 90)) if al.size else float("nan"),
        float(steps.max()), missing,
    )  # fmt: skip
