"""Make the shipped bags (bags/README.md): a synthetic reach into the arm's path, and five_people.

``synthetic_reach``: 160×120 organized x, y, z, rgb clouds — a 640×480 D415 after a RealSense
decimation filter of magnitude 4 — of the default scene's person reaching in and back out
again (the frames played forward, then backward), so a looping replay has no jump where the
bag starts over (a jump made the tracker's spheres leap into the arm in the first demo runs).
Depth noise is off (noise floats do not compress); stereo holes stay on.

``five_people``: the real PCL ``five_people.pcd`` Kinect frame (640×480, decimated by 2 to
320×240), 8 times at 30 Hz (0.5 MB each after zstd; loop it for a steady stream).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from hrc_ros.conversions import arrays_to_pointcloud2
from hrc_ros.stamps import sec_to_stamp
from rclpy.serialization import serialize_message

from hrc_ros import topics
from hrc_sim.ros.bags import BagMessage, BagRecorder

__all__ = [
    "CLOUD_TOPIC",
    "make_five_people_bag",
    "make_scenario_bag",
    "make_synthetic_bag",
    "scenario_task",
]

CLOUD_TOPIC = topics.absolute(topics.CLOUD)
_T0_NS = 1_000_000_000


def _write_clouds(path: str | Path, frames: Iterable[tuple[np.ndarray, np.ndarray | None]],
                  rate_hz: float, frame_id: str, compress: bool = True) -> dict[str, int]:  # fmt: skip
    with BagRecorder(path, compress=compress) as rec:
        for j, (xyz, rgb) in enumerate(frames):
            stamp = _T0_NS + round(j * 1e9 / rate_hz)
            msg = arrays_to_pointcloud2(xyz, rgb, frame_id=frame_id,
                                        stamp=sec_to_stamp(stamp * 1e-9))  # fmt: skip
            rec.write_all([BagMessage(CLOUD_TOPIC, "sensor_msgs/msg/PointCloud2", stamp,
                                      serialize_message(msg))])  # fmt: skip
        return dict(rec.counts)


def synthetic_times(duration_s: float, rate_hz: float, t0_s: float, bounce: bool) -> np.ndarray:
    """Scene times of the frames: forward from ``t0_s``, then back (end frames not repeated)."""
    fwd = t0_s + np.arange(round(duration_s * rate_hz)) / rate_hz
    return np.concatenate([fwd, fwd[-2:0:-1]]) if bounce else fwd


def step_back_offsets(step_m: float, rest_s: float, walk_m_s: float, rate_hz: float) -> np.ndarray:
    """How far (m) the person stands behind their place in each frame after the reach.

    At ``walk_m_s`` back by ``step_m``, ``rest_s`` there, and at ``walk_m_s`` forward again
    (end points not repeated, so a looping replay never jumps); empty when ``step_m`` is 0.
    """
    if step_m <= 0:
        return np.zeros(0)
    n = max(1, round(step_m / walk_m_s * rate_hz))
    back = step_m * np.arange(1, n + 1) / n
    return np.concatenate([back, np.full(round(rest_s * rate_hz), step_m), back[-2::-1]])


def make_synthetic_bag(
    path: str | Path, *, duration_s: float = 1.6, rate_hz: float = 30.0, decimation: int = 4,
    t0_s: float = 0.3, noise: bool = False, bounce: bool = True, step_back_m: float = 0.0,
    rest_s: float = 3.5, walk_m_s: float = 0.5, frame_id: str = "camera_color_optical_frame",
    compress: bool = True,
) -> dict[str, int]:  # fmt: skip
    """Render the default scene (reach from t = 0.5 s, 0.54 s long) into a new MCAP bag.

    ``step_back_m`` > 0: after the reach the person steps back that far, stands there for
    ``rest_s`` and steps in again (:func:`step_back_offsets`), so the arm can get past.
    """
    from hrc_sim.camera import SyntheticD415, default_scene

    i = SyntheticD415().intrinsics
    k = decimation
    small = dataclasses.replace(i, width=i.width // k, height=i.height // k, fx=i.fx / k,
                                fy=i.fy / k, cx=i.cx / k, cy=i.cy / k)  # fmt: skip
    cam = SyntheticD415(intrinsics=small, noise=noise, seed=0)
    scene = default_scene()
    me = scene.person
    assert me is not None and me.reach is not None

    def standing_back(dx: float) -> Any:  # the same person dx further away (not reaching yet)
        reach = dataclasses.replace(me.reach, target=me.reach.target + np.array([dx, 0.0, 0.0]))
        person = dataclasses.replace(me, position_xy=me.position_xy + np.array([dx, 0.0]),
                                     reach=reach)  # fmt: skip
        return dataclasses.replace(scene, person=person)

    shots = [(scene, float(t)) for t in synthetic_times(duration_s, rate_hz, t0_s, bounce)]
    shots += [(standing_back(float(dx)), t0_s)
              for dx in step_back_offsets(step_back_m, rest_s, walk_m_s, rate_hz)]  # fmt: skip
    frames = ((f.xyz, f.rgb) for f in (cam.render(sc, t=t) for sc, t in shots))
    return _write_clouds(path, frames, rate_hz, frame_id, compress)


def make_scenario_bag(
    path: str | Path, scenario: Any, *, extra_s: float = 1.0, rate_hz: float = 30.0,
    decimation: int = 4, noise: bool = False, frame_id: str = "camera_color_optical_frame",
    compress: bool = True,
) -> dict[str, int]:  # fmt: skip
    """A scenario's obstacles embodied (:class:`hrc_sim.perceived.EmbodiedPerson`) and rendered.

    Frames from scene time 0 for the scenario's duration + ``extra_s`` at ``rate_hz``, seen
    from the graph's default mount (so ``perception_synthetic.yaml`` fits), 160×120 and
    noise-free as ``synthetic_reach``; the bag's first frame is scene time 0, so the arm must
    start with it (``scenario_task`` gives the avoidance and sim parameters). The scenario's
    planes are not in the bag (the perceived runs pass them exactly; the graph has no input
    for them).
    """
    from hrc_sim.camera import Scene, SyntheticD415
    from hrc_sim.perceived import CameraFamily, EmbodiedPerson

    i = SyntheticD415().intrinsics
    k = decimation
    small = dataclasses.replace(i, width=i.width // k, height=i.height // k, fx=i.fx / k,
                                fy=i.fy / k, cx=i.cx / k, cy=i.cy / k)  # fmt: skip
    cam = SyntheticD415(intrinsics=small, T_base_camera=CameraFamily.default_pose(),
                        noise=noise, holes=True, seed=0)  # fmt: skip
    scene = Scene(person=EmbodiedPerson(scenario))  # type: ignore[arg-type]
    n = round((scenario.duration_s + extra_s) * rate_hz)
    frames = ((f.xyz, f.rgb) for f in (cam.render(scene, t=j / rate_hz) for j in range(n)))
    return _write_clouds(path, frames, rate_hz, frame_id, compress)


def scenario_task(scenario: Any) -> dict[str, Any]:
    """The avoidance node's ``poses`` / ``duration`` and the sim node's ``q0`` for a scenario."""
    from hrc_kinematics.transforms import matrix_to_rpy

    from hrc_kinematics import load_robot
    from hrc_sim.runner import arm_limits, start_configuration

    robot = load_robot(scenario.robot)
    q0 = start_configuration(robot, scenario, arm_limits(robot, scenario))
    g = np.asarray(scenario.goal_pose, dtype=float)
    pose = [*(float(v) for v in g[:3, 3]), *(float(v) for v in matrix_to_rpy(g[:3, :3]))]
    return {"poses": pose, "duration": float(scenario.duration_s),
            "q0": [float(v) for v in q0]}  # fmt: skip


def make_five_people_bag(
    path: str | Path, pcd: str | Path, *, frames: int = 8, rate_hz: float = 30.0,
    decimation: int = 2, frame_id: str = "camera_depth_optical_frame",
) -> dict[str, int]:  # fmt: skip
    """The five_people PCD frame, every ``decimation``-th pixel, ``frames`` times at ``rate_hz``."""
    from hrc_perception.files import read_pcd

    cloud = read_pcd(pcd, frame=frame_id)
    k = decimation
    xyz = np.ascontiguousarray(cloud.xyz[::k, ::k])
    rgb = None if cloud.rgb is None else np.ascontiguousarray(cloud.rgb[::k, ::k])
    return _write_clouds(path, ((xyz, rgb) for _ in range(frames)), rate_hz, frame_id)
