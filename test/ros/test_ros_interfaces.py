"""hrc_interfaces is built into the venv and its messages travel through real DDS."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest


def test_hrc_interfaces_import_in_a_fresh_interpreter():
    code = "from hrc_interfaces.msg import HumanModel, HumanSphere, AvoidanceStatus; print('ok')"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd="/")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_message_constants_name_the_seeding_and_mode_values():
    from hrc_avoidance.interface import Mode
    from hrc_kinematics.obstacles import Seeding

    from hrc_interfaces.msg import AvoidanceStatus, HumanModel

    assert {HumanModel.SEEDING_SKIN, HumanModel.SEEDING_GEOMETRY, HumanModel.SEEDING_NONE,
            HumanModel.SEEDING_GROUND_TRUTH} == {s.value for s in Seeding}  # fmt: skip
    assert {AvoidanceStatus.MODE_FULL_POSE, AvoidanceStatus.MODE_POSITION_ONLY,
            AvoidanceStatus.MODE_STOPPING, AvoidanceStatus.MODE_STOPPED} == {m.value for m in Mode}  # fmt: skip


@pytest.mark.ros
def test_human_model_and_status_round_trip_through_a_publisher_and_subscriber(ros_context):
    from geometry_msgs.msg import Point
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from shape_msgs.msg import Plane

    from hrc_interfaces.msg import AvoidanceStatus, HumanModel, HumanSphere

    node = Node("interfaces_round_trip", context=ros_context)
    got: dict[str, object] = {}
    node.create_subscription(HumanModel, "hm", lambda m: got.setdefault("hm", m), 10)
    node.create_subscription(AvoidanceStatus, "st", lambda m: got.setdefault("st", m), 10)
    pub_hm = node.create_publisher(HumanModel, "hm", 10)
    pub_st = node.create_publisher(AvoidanceStatus, "st", 10)
    hm = HumanModel(seeding=HumanModel.SEEDING_SKIN, plane_inliers=[42])
    hm.header.frame_id = "elfin_base_link"
    hm.spheres = [HumanSphere(id=7, center=Point(x=0.5, y=-0.2, z=1.1), radius=0.12)]
    hm.planes = [Plane(coef=[1.0, 0.0, 0.0, -0.3])]
    st = AvoidanceStatus(controller="clikfr", mode=AvoidanceStatus.MODE_STOPPING,
                         min_distance=0.25, closest_link="forearm", active=["sphere_3"])  # fmt: skip
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    deadline = time.monotonic() + 10.0
    while len(got) < 2 and time.monotonic() < deadline:
        pub_hm.publish(hm)
        pub_st.publish(st)
        ex.spin_once(timeout_sec=0.05)
    ex.shutdown()
    node.destroy_node()
    assert got.get("hm") == hm
    assert got.get("st") == st
