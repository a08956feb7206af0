"""Fuzzed messages through the ROS conversions (issue 13): hypothesis builds PointCloud2,
JointState and HumanModel messages with random layouts, lengths and values (NaN, inf, huge,
negative). Each conversion either raises the layer's MessageError or returns only finite
values of the right shapes; no other exception escapes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hrc_perception.ros.conversions import cloud_from_msg
from hrc_ros.conversions import (
    human_model_from_msg,
    joint_state_to_arrays,
    pointcloud2_from_cdr,
    pointcloud2_to_arrays,
)
from hrc_ros.errors import MessageError
from hrc_ros.stamps import cdr_header_stamp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState, PointCloud2, PointField
from shape_msgs.msg import Plane as PlaneMsg

from hrc_interfaces.msg import HumanModel as HumanModelMsg
from hrc_interfaces.msg import HumanSphere

FUZZ = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324, math.nan, math.inf, -math.inf]),
)
small = st.floats(-3.0, 3.0)

# PointCloud2 ---------------------------------------------------------------------------------


@st.composite
def clouds(draw) -> PointCloud2:
    h, w = draw(st.integers(0, 4)), draw(st.integers(0, 6))
    names = draw(st.lists(st.sampled_from(["x", "y", "z", "rgb", "rgba", "intensity"]),
                          max_size=6))  # fmt: skip
    if draw(st.booleans()):  # most clouds have x, y, z: get past the first checks often
        names = ["x", "y", "z", *names]
    fields, off = [], 0
    for n in names:
        dt = draw(st.sampled_from([PointField.FLOAT32] * 4 + list(range(0, 10))))
        count = draw(st.sampled_from([1, 1, 1, 0, 2]))
        off = draw(st.sampled_from([off, off, 0, off + 1, off + 64]))
        fields.append(PointField(name=n, offset=off, datatype=dt, count=count))
        off += 4
    step = draw(st.sampled_from([off, off, 16, 0, 3, off + 4]))
    row = draw(st.sampled_from([w * step, w * step, w * step + 4, 0]))
    n_bytes = draw(st.sampled_from([h * row, h * row, max(h * row - 1, 0), h * row + 7]))
    if draw(st.booleans()):
        vals = draw(st.lists(st.floats(width=32, allow_nan=True, allow_infinity=True),
                             min_size=(n_bytes + 3) // 4, max_size=(n_bytes + 3) // 4))  # fmt: skip
        data = np.asarray(vals, np.float32).tobytes()[:n_bytes]
    else:
        data = draw(st.binary(min_size=n_bytes, max_size=n_bytes))
    msg = PointCloud2(height=h, width=w, fields=fields, is_bigendian=draw(st.booleans()),
                      point_step=step, row_step=row, data=data, is_dense=draw(st.booleans()))  # fmt: skip
    msg.header.frame_id = draw(st.sampled_from(["cam", "", "c", "camera_depth_optical_frame"]))
    msg.header.stamp.sec = draw(st.integers(-(2**31), 2**31 - 1))
    msg.header.stamp.nanosec = draw(st.integers(0, 2**32 - 1))
    return msg


@FUZZ
@given(clouds())
def test_fuzzed_pointcloud2_is_a_message_error_or_a_finite_cloud(msg):
    try:
        cloud = cloud_from_msg(msg)
    except MessageError:
        return
    finite = np.isfinite(cloud.xyz).all(axis=-1)
    assert finite.any()  # "no finite point" is the node's rule (and hrc perceive's)
    # every point is finite or NaN in all three coordinates (an invalid pixel)
    assert (finite | np.isnan(cloud.xyz).all(axis=-1)).all()
    assert np.isfinite(cloud.xyz[cloud.valid_mask()]).all()
    if not cloud.organized:  # unorganized: every point kept is finite
        assert np.isfinite(cloud.xyz).all()
    assert math.isfinite(cloud.stamp)


@FUZZ
@given(clouds(), st.integers(0, 64))
def test_fuzzed_raw_bytes_give_a_finite_stamp_or_a_message_error(msg, cut):
    data = serialize_message(msg)
    for raw in (data, data[:cut], bytes(reversed(data[:cut]))):
        try:
            t = cdr_header_stamp(raw)
        except MessageError:
            continue
        assert math.isfinite(t)


@FUZZ
@given(clouds(), st.integers(0, 200))
def test_a_cloud_read_in_place_is_the_deserialized_message(msg, cut):
    """pointcloud2_from_cdr (the perception node's decode, no copy of the points) gives the
    fields deserialize_message gives and the same arrays or the same error; cut or
    corrupted bytes are a MessageError, never another exception."""
    data = serialize_message(msg)
    ref, got = deserialize_message(data, PointCloud2), pointcloud2_from_cdr(data)
    assert got.header.frame_id == ref.header.frame_id
    assert (got.header.stamp.sec, got.header.stamp.nanosec) == (
        ref.header.stamp.sec, ref.header.stamp.nanosec)  # fmt: skip
    for k in ("height", "width", "is_bigendian", "point_step", "row_step", "is_dense"):
        assert getattr(got, k) == getattr(ref, k), k
    assert list(got.fields) == list(ref.fields)
    assert bytes(got.data) == bytes(ref.data)
    out = []
    for m in (ref, got):
        try:
            out.append(pointcloud2_to_arrays(m))
        except MessageError as exc:
            out.append(str(exc))
    if isinstance(out[0], str):
        assert out[1] == out[0]
    else:
        for a, b in zip(out[0], out[1], strict=True):
            assert (a is None and b is None) or np.array_equal(a, b, equal_nan=True)
    for raw in (data[:cut], data[: len(data) - cut], bytes(reversed(data[:cut]))):
        try:
            pointcloud2_from_cdr(raw)
        except MessageError:
            pass


# JointState ----------------------------------------------------------------------------------

NAMES = [f"elfin_joint{i}" for i in range(1, 7)]


@st.composite
def joint_states(draw) -> JointState:
    names = draw(st.lists(st.sampled_from([*NAMES, "gripper", ""]), max_size=9))
    if draw(st.booleans()):
        names = draw(st.permutations(NAMES))
    n = len(names)
    size = st.sampled_from([n, n, n, 0, n + 1, max(n - 1, 0)])
    pos = draw(st.lists(st.one_of(small, floats), min_size=draw(size), max_size=n + 1))
    vel = draw(st.lists(st.one_of(small, floats), min_size=draw(size), max_size=n + 1))
    return JointState(name=list(names), position=pos[: max(len(pos), 0)], velocity=vel)


@FUZZ
@given(joint_states(), st.booleans())
def test_fuzzed_joint_states_are_a_message_error_or_finite_arrays(msg, need_velocity):
    try:
        q, dq = joint_state_to_arrays(msg, NAMES, need_velocity=need_velocity)
    except MessageError:
        return
    assert q.shape == dq.shape == (6,)
    assert np.isfinite(q).all() and np.isfinite(dq).all()


# HumanModel ----------------------------------------------------------------------------------


@st.composite
def human_models(draw) -> HumanModelMsg:
    msg = HumanModelMsg()
    msg.header.frame_id = draw(st.sampled_from(["elfin_base_link", "", "base"]))
    msg.header.stamp.sec = draw(st.integers(-(2**31), 2**31 - 1))
    msg.header.stamp.nanosec = draw(st.integers(0, 2**32 - 1))
    msg.seeding = draw(st.sampled_from(["skin", "geometry", "none", "ground_truth", "", "x"]))
    value = st.one_of(small, floats)
    for _ in range(draw(st.integers(0, 6))):
        s = HumanSphere(id=draw(st.integers(-(2**63), 2**63 - 1)), radius=draw(value))
        s.center.x, s.center.y, s.center.z = draw(value), draw(value), draw(value)
        s.velocity.x, s.velocity.y, s.velocity.z = draw(value), draw(value), draw(value)
        msg.spheres.append(s)
    n_planes = draw(st.integers(0, 3))
    msg.planes = [PlaneMsg(coef=[draw(value) for _ in range(4)]) for _ in range(n_planes)]
    msg.plane_inliers = draw(st.lists(st.integers(0, 2**32 - 1), max_size=4))
    k = draw(st.integers(0, 3))
    msg.timing_names = [f"t{i}" for i in range(k)]
    msg.timing_values = draw(st.lists(value, min_size=draw(st.sampled_from([k, k, k + 1])),
                                      max_size=k + 1))  # fmt: skip
    return msg


@FUZZ
@given(human_models())
def test_fuzzed_human_models_are_a_message_error_or_finite(msg):
    try:
        m = human_model_from_msg(msg)
    except MessageError:
        return
    k = len(msg.spheres)
    assert m.centers.shape == m.velocities.shape == (k, 3) and m.radii.shape == (k,)
    assert np.isfinite(m.centers).all() and np.isfinite(m.velocities).all()
    assert np.isfinite(m.radii).all() and (m.radii >= 0).all()
    for p in m.planes:
        assert np.isfinite(p.normal).all() and math.isfinite(p.offset)
        assert np.linalg.norm(p.normal) == pytest.approx(1.0)
    assert math.isfinite(m.stamp) and m.frame
