"""Bags written by BagRecorder read back byte for byte (MCAP, zstd), for standard and hrc types."""

from __future__ import annotations

import numpy as np
import pytest
from hrc_kinematics.obstacles import HumanModel
from hrc_ros.conversions import arrays_to_pointcloud2, human_model_to_msg
from hrc_ros.stamps import sec_to_stamp
from hrc_sim.ros.bags import BagMessage, BagRecorder, bag_topics, read_bag
from hrc_sim.ros.errors import BagError
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Writer
from sensor_msgs.msg import PointCloud2


def _messages():
    cloud = arrays_to_pointcloud2(
        np.zeros((4, 8, 3), np.float32), frame_id="cam", stamp=sec_to_stamp(1)
    )
    hm = human_model_to_msg(
        HumanModel(centers=np.ones((2, 3)), radii=[0.1, 0.2], frame="base", stamp=1.0)
    )
    out = []
    for i in range(5):
        out.append(
            BagMessage(
                "/camera/points",
                "sensor_msgs/msg/PointCloud2",
                1_000_000_000 + i * 33_000_000,
                serialize_message(cloud),
            )
        )
        out.append(
            BagMessage(
                "/hrc/human_model",
                "hrc_interfaces/msg/HumanModel",
                1_010_000_000 + i * 33_000_000,
                serialize_message(hm),
            )
        )
    return out, cloud


def test_recorded_mcap_bag_reads_back_identical_bytes_in_time_order(tmp_path):
    msgs, cloud = _messages()
    with BagRecorder(tmp_path / "b") as rec:
        rec.write_all(msgs)
    assert (tmp_path / "b" / "b.mcap").is_file()
    assert bag_topics(tmp_path / "b") == {
        "/camera/points": ("sensor_msgs/msg/PointCloud2", 5),
        "/hrc/human_model": ("hrc_interfaces/msg/HumanModel", 5),
    }
    back = list(read_bag(tmp_path / "b"))
    assert back == sorted(msgs, key=lambda m: m.t_ns)
    assert deserialize_message(back[0].data, PointCloud2) == cloud


def test_topic_filter_and_missing_topics(tmp_path):
    msgs, _ = _messages()
    with BagRecorder(tmp_path / "b") as rec:
        rec.write_all(msgs)
    assert {m.topic for m in read_bag(tmp_path / "b", ["/hrc/human_model"])} == {
        "/hrc/human_model"
    }
    with pytest.raises(BagError, match=r"topics \['/nope'\] not in bag"):
        list(read_bag(tmp_path / "b", ["/nope"]))


def test_sqlite3_bags_are_read_too(tmp_path):
    from hrc_sim.ros.bags import hrc_typestore
    from rosbags.rosbag2.enums import StoragePlugin

    msgs, _ = _messages()
    w = Writer(tmp_path / "s", version=8, storage_plugin=StoragePlugin.SQLITE3)
    w.open()
    c = w.add_connection(
        "/camera/points", "sensor_msgs/msg/PointCloud2", typestore=hrc_typestore()
    )
    for m in msgs[::2]:
        w.write(c, m.t_ns, m.data)
    w.close()
    assert [m.data for m in read_bag(tmp_path / "s")] == [m.data for m in msgs[::2]]


def test_recorder_refuses_to_overwrite_and_unknown_types(tmp_path):
    (tmp_path / "x").mkdir()
    with pytest.raises(BagError, match="exists already"):
        BagRecorder(tmp_path / "x")
    with BagRecorder(tmp_path / "y") as rec, pytest.raises(BagError, match="unknown message type"):
        rec.add_topic("/t", "nope_msgs/msg/Nope")


def test_missing_bag_is_a_bag_error(tmp_path):
    with pytest.raises(BagError, match="no such bag"):
        list(read_bag(tmp_path / "missing"))
