"""Model files: shipped values, the thesis-table reproduction, and clear errors for bad files."""

import numpy as np
import pytest

from hrc_kinematics import InvalidRobotModel, load_robot

ELFIN5_YAML_MINIMAL = """
name: tiny
chain:
  convention: dh
  joints:
    - {name: j1, d: 0, a: 0.5, alpha: 0}
limits: {lower: [-1], upper: [1], velocity: [1], acceleration: [1]}
"""


def test_elfin5_has_the_vendor_limits_and_thesis_rates(robots):
    r = robots["elfin5"]
    assert r.joint_names == tuple(f"elfin_joint{i}" for i in range(1, 7))
    assert r.base_frame == "elfin_base_link"
    np.testing.assert_allclose(r.limits.upper, [3.14, 2.35, 2.61, 3.14, 2.56, 3.14])
    np.testing.assert_allclose(r.limits.velocity, np.deg2rad(85))
    np.testing.assert_allclose(r.limits.acceleration, np.deg2rad(250))
    np.testing.assert_allclose(r.capsule_radii, [0.059, 0.050, 0.041, 0.0535, 0.0646])
    assert not r.limits.upper.flags.writeable


def test_elfin5_capsules_cover_upper_arm_forearm_and_wrist_to_tool(robots, rng):
    r = robots["elfin5"]
    for _ in range(20):
        st = r.state(r.random_q(rng))
        f = st.frames
        upper, fore, wrist, elbow, link1 = st.capsule_segments
        # upper arm: shoulder → elbow, shifted 0.129 m along the joint-2 axis (mesh centre)
        np.testing.assert_allclose(np.linalg.norm(upper[1] - upper[0]), 0.38, atol=1e-4)
        np.testing.assert_allclose(upper[0], f[2][:3, 3] + 0.12875 * f[2][:3, 2], atol=1e-12)
        np.testing.assert_allclose(fore, [f[4][:3, 3], f[5][:3, 3]], atol=1e-12)
        np.testing.assert_allclose(wrist, [f[6][:3, 3], f[7][:3, 3]], atol=1e-12)
        # elbow housing: on the joint-3 axis, caps touching the mesh box (z −0.089 … 0.0744)
        z3 = f[3][:3, 2]
        np.testing.assert_allclose(elbow, [f[3][:3, 3] - 0.0355 * z3, f[3][:3, 3] + 0.0209 * z3])
        # link 1: on the joint-1 axis, base z 0.064 … 0.285 with its caps
        np.testing.assert_allclose(link1, [[0, 0, 0.1286], [0, 0, 0.2204]], atol=1e-12)
    assert [c.link for c in r.capsules] == [2, 3, 5, 2, 0]
    assert r.moving_capsules == (0, 1, 2, 3)  # link 1: no joint moves it


def test_elfin5_new_capsules_follow_the_shipped_mesh_boxes(robots):
    """Elbow and link-1 capsules: caps touch the mesh box ends, radius = its half-width."""
    import json
    from importlib import resources

    boxes = json.loads(
        (resources.files("hrc_kinematics.models") / "elfin5_mesh_boxes.json").read_text()
    )
    assert "BSD-3-Clause" in boxes["licence"] and "e1e8e1d1" in boxes["source"]
    caps = {c.name: c for c in robots["elfin5"].capsules}
    for name, link in (("elbow", "elfin_link3"), ("link1", "elfin_link1")):
        c, lo, hi = (
            caps[name],
            boxes["links"][link]["aabb_min_m"],
            boxes["links"][link]["aabb_max_m"],
        )
        np.testing.assert_allclose(c.offset_a[2] - c.radius, lo[2], atol=1e-4)
        np.testing.assert_allclose(c.offset_b[2] + c.radius, hi[2], atol=1e-4)
        np.testing.assert_allclose(c.radius, -lo[0], atol=1e-4)


def test_thesis_table_reproduces_the_documented_tool_error(robots, rng):
    real, thesis = robots["elfin5"], robots["elfin5_thesis"]
    e0 = np.linalg.norm(thesis.fk(np.zeros(6))[:3, 3] - real.fk(np.zeros(6))[:3, 3])
    np.testing.assert_allclose(e0, 0.1027, atol=5e-4)  # 100 mm sideways + 23.5 mm along the tool
    errs = [
        np.linalg.norm(thesis.fk(q)[:3, 3] - real.fk(q)[:3, 3])
        for q in real.random_q(rng, size=200)
    ]
    assert 0.09 < np.min(errs) and 0.25 < np.max(errs) < 0.35
    assert 0.15 < np.sqrt(np.mean(np.square(errs))) < 0.25


def test_corrected_dh_reproduces_the_urdf_exactly(robots, rng, tmp_path):
    """The D-H table from the data notes (d2 = d3 = d5 = 0, d6 = 256.5 mm) matches the URDF."""
    text = (
        "name: elfin5_dh\nlength_unit: mm\nchain:\n  convention: dh\n  joints:\n"
        "    - {name: j1, d: 220, a: 0, alpha: pi/2}\n"
        "    - {name: j2, d: 0, a: 380, alpha: pi, theta_offset: pi/2}\n"
        "    - {name: j3, d: 0, a: 0, alpha: pi/2, theta_offset: pi/2}\n"
        "    - {name: j4, d: 420, a: 0, alpha: -pi/2}\n"
        "    - {name: j5, d: 0, a: 0, alpha: pi/2}\n"
        "    - {name: j6, d: 256.5, a: 0, alpha: 0}\n"
        "limits: {lower_deg: [-180, -135, -150, -180, -147, -180], upper_deg: [180, 135, 150, 180, 147, 180],"
        " velocity_deg: [85, 85, 85, 85, 85, 85], acceleration_deg: [250, 250, 250, 250, 250, 250]}\n"
    )
    path = tmp_path / "elfin5_dh.yaml"
    path.write_text(text)
    dh = load_robot(path)
    for q in robots["elfin5"].random_q(rng, size=50):
        # the URDF rounds π/2 to 1.5708, so the exact-π/2 table agrees to 2e-5 m
        np.testing.assert_allclose(dh.fk(q)[:3, 3], robots["elfin5"].fk(q)[:3, 3], atol=2e-5)


def test_thesis_limits_are_table_5_3_verbatim(robots):
    r = robots["elfin5_thesis"]
    np.testing.assert_allclose(np.rad2deg(r.limits.upper), [180, 135, 156, 180, 180, 180])
    np.testing.assert_allclose(r.capsule_radii, [0.05, 0.05, 0.04])


def test_planar3_is_tables_5_1_and_5_2(robots):
    r = robots["planar3"]
    np.testing.assert_allclose(r.fk(np.zeros(3))[:3, 3], [0.7, 0, 0], atol=1e-15)
    np.testing.assert_allclose(np.rad2deg(r.limits.upper), [270, 180, 180])
    np.testing.assert_allclose(np.rad2deg(r.limits.velocity), 100)
    np.testing.assert_allclose(np.rad2deg(r.limits.acceleration), 500)
    np.testing.assert_allclose(r.capsule_radii, 0.04)


def test_a_minimal_yaml_loads(tmp_path):
    p = tmp_path / "tiny.yaml"
    p.write_text(ELFIN5_YAML_MINIMAL)
    r = load_robot(p)
    np.testing.assert_allclose(r.fk([np.pi / 2])[:3, 3], [0, 0.5, 0], atol=1e-15)


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("convention: dh", "convention: xyz", r"tiny.yaml: field 'chain.convention'"),
        ("a: 0.5", "a: lots", r"field 'chain.joints\[0\].a': expected a number"),
        ("alpha: 0", "alpha: pie/2", r"chain.joints\[0\].alpha"),
        ("velocity: [1]", "velocity: [1, 2]", r"limits.velocity.*list of 1"),
        ("lower: [-1]", "lower: [2]", r"limits.lower.*below"),
        ("acceleration: [1]", "acceleration: [-1]", r"limits.acceleration.*positive"),
        ("name: tiny", "", r"field 'name': missing"),
        ("limits:", "limitz:", r"field 'limits': missing"),
    ],
)
def test_bad_yaml_names_the_file_and_the_field(tmp_path, old, new, match):
    p = tmp_path / "tiny.yaml"
    p.write_text(ELFIN5_YAML_MINIMAL.replace(old, new))
    with pytest.raises(InvalidRobotModel, match=match):
        load_robot(p)


def test_bad_capsule_fields_are_rejected(tmp_path):
    p = tmp_path / "tiny.yaml"
    p.write_text(ELFIN5_YAML_MINIMAL + "capsules:\n  - {name: c, frames: [0, 5], radius: 0.1}\n")
    with pytest.raises(InvalidRobotModel, match=r"capsules\[0\].frames"):
        load_robot(p)
    p.write_text(ELFIN5_YAML_MINIMAL + "capsules:\n  - {name: c, frames: [0, 1], radius: -1}\n")
    with pytest.raises(InvalidRobotModel, match=r"capsules\[0\].radius.*positive"):
        load_robot(p)


def test_a_capsule_across_a_moving_joint_is_rejected(tmp_path):
    p = tmp_path / "two.yaml"
    p.write_text(
        "name: two\nchain:\n  convention: dh\n  joints:\n"
        "    - {name: j1, d: 0, a: 0.5, alpha: 0}\n    - {name: j2, d: 0, a: 0.5, alpha: 0}\n"
        "limits: {lower: [-1, -1], upper: [1, 1], velocity: [1, 1], acceleration: [1, 1]}\n"
        "capsules:\n  - {name: both, frames: [0, 2], radius: 0.1}\n"
    )
    with pytest.raises(InvalidRobotModel, match="spans a moving joint"):
        load_robot(p)


def test_broken_yaml_syntax_and_missing_files_are_model_errors(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("name: [unclosed\n")
    with pytest.raises(InvalidRobotModel, match=r"broken\.yaml.*not valid YAML"):
        load_robot(p)
    with pytest.raises(InvalidRobotModel, match="cannot read"):
        load_robot(tmp_path / "absent.yaml")
    with pytest.raises(InvalidRobotModel, match="not a shipped model"):
        load_robot("elfin6")


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ('xyz="0 0 0.22"', 'xyz="0 0"', r"joint\[elfin_joint1\].origin.xyz"),
        ('lower="-2.35"', 'lower="abc"', r"joint\[elfin_joint2\].limit"),
        ('type="revolute"', 'type="prismatic"', r"joint\[elfin_joint1\].type.*prismatic"),
        (
            '<axis\n      xyz="0 0 1" />',
            '<axis\n      xyz="0 0 0" />',
            r"joint\[elfin_joint1\].axis.xyz",
        ),
        ("</robot>", "", r"cannot read URDF"),
    ],
)
def test_bad_urdf_names_the_file_and_the_field(tmp_path, elfin5_urdf_path, old, new, match):
    text = elfin5_urdf_path.read_text()
    assert old in text
    p = tmp_path / "bad.urdf"
    p.write_text(text.replace(old, new, 1))
    with pytest.raises(InvalidRobotModel, match=r"bad.urdf.*" + match):
        load_robot(p)


def test_state_rejects_wrong_sized_or_non_finite_q(robots):
    from hrc_kinematics import KinematicsError

    with pytest.raises(KinematicsError, match="expected 6"):
        robots["elfin5"].state(np.zeros(5))
    with pytest.raises(KinematicsError, match="not finite"):
        robots["elfin5"].fk([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(KinematicsError, match="frame index"):
        robots["elfin5"].state(np.zeros(6)).point_jacobian(9, np.zeros(3))
