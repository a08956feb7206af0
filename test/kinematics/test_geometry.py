"""Distance functions against dense brute-force sampling (hypothesis), incl. degenerate cases."""

import numpy as np
import pytest
from hrc_kinematics.geometry import (
    capsule_capsule,
    capsule_plane,
    capsule_sphere,
    closest_point_on_segment,
    point_plane,
)
from hrc_kinematics.obstacles import Plane
from hypothesis import given, settings
from hypothesis import strategies as st

N = 20001  # samples along a segment
coord = st.floats(-1.0, 1.0, allow_nan=False)
point = st.tuples(coord, coord, coord).map(np.array)
radius = st.floats(0.0, 0.3, allow_nan=False)
SETTINGS = settings(max_examples=150, deadline=None)


def _segment(a, b, degenerate):
    return (a, a.copy()) if degenerate else (a, b)


def _dist_to_segment(a, b, p):
    """Exact distance of points p (k,3) to segment a-b by brute force over N samples."""
    s = np.linspace(0.0, 1.0, N)[:, None]
    pts = a + s * (b - a)
    return np.min(np.linalg.norm(pts[:, None, :] - p[None, :, :], axis=-1), axis=0)


@SETTINGS
@given(point, point, radius, point, radius, st.booleans())
def test_capsule_sphere_matches_brute_force(a, b, r, c, rs, degenerate):
    a, b = _segment(a, b, degenerate)
    res = capsule_sphere(a[None], b[None], [r], c[None], [rs])
    brute = _dist_to_segment(a, b, c[None])[0] - r - rs
    tol = np.linalg.norm(b - a) / (N - 1) + 1e-12
    assert res.distance[0, 0] <= brute + 1e-12
    assert res.distance[0, 0] >= brute - tol
    # the reported points are consistent with the distance and lie on the surfaces
    assert 0.0 <= res.t[0, 0] <= 1.0
    np.testing.assert_allclose(res.point_on_axis[0, 0], a + res.t[0, 0] * (b - a), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(res.normal[0, 0]), 1.0, atol=1e-12)
    gap = (res.point_on_capsule[0, 0] - res.point_on_sphere[0, 0]) @ res.normal[0, 0]
    np.testing.assert_allclose(gap, res.distance[0, 0], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(res.point_on_sphere[0, 0] - c), rs, atol=1e-12)
    np.testing.assert_allclose(
        np.linalg.norm(res.point_on_capsule[0, 0] - res.point_on_axis[0, 0]), r, atol=1e-12
    )


@SETTINGS
@given(point, point, radius, radius, st.floats(0.0, 1.0), point, st.floats(-1.0, 2.0))
def test_capsule_sphere_touching_and_penetrating(a, b, r, rs, t, direction, depth_scale):
    """A sphere placed at a known gap from an axis point (perpendicular) has exactly that distance."""
    u = b - a
    if np.linalg.norm(u) < 1e-3:
        return
    perp = np.cross(u, direction)
    if np.linalg.norm(perp) < 1e-3:
        return
    perp /= np.linalg.norm(perp)
    gap = depth_scale * (r + rs) - (r + rs)  # from −(r+rs) (centre on the axis) to +(r+rs)
    centre = a + t * u + perp * (r + rs + gap)
    res = capsule_sphere(a[None], b[None], [r], centre[None], [rs])
    if r + rs + gap >= 0:
        np.testing.assert_allclose(res.distance[0, 0], gap, atol=1e-9)


def test_capsule_sphere_centre_on_the_axis_is_full_penetration():
    res = capsule_sphere([[0, 0, 0]], [[0, 0, 1]], [0.05], [[0, 0, 0.5]], [0.1])
    np.testing.assert_allclose(res.distance, [[-0.15]])
    assert abs(res.normal[0, 0] @ [0, 0, 1]) < 1e-12  # some direction normal to the axis


def test_capsule_sphere_is_vectorized_over_capsules_and_spheres(rng):
    a, b = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    c = rng.normal(size=(8, 3))
    r = np.array([0.05, 0.04, 0.03])
    res = capsule_sphere(a, b, r, c, np.full(8, 0.1))
    assert res.distance.shape == (3, 8) and res.point_on_capsule.shape == (3, 8, 3)
    for i in range(3):
        for j in range(8):
            single = capsule_sphere(a[i], b[i], r[i], c[j], 0.1)
            assert single.distance[0, 0] == res.distance[i, j]


@SETTINGS
@given(point, point, radius, point, point, radius, st.booleans(), st.booleans())
def test_capsule_capsule_matches_brute_force(a1, b1, r1, a2, b2, r2, deg1, deg2):
    a1, b1 = _segment(a1, b1, deg1)
    a2, b2 = _segment(a2, b2, deg2)
    res = capsule_capsule(a1[None], b1[None], [r1], a2[None], b2[None], [r2])
    # brute force: sample segment 1 densely, exact distance of each sample to segment 2
    s = np.linspace(0.0, 1.0, N)[:, None]
    pts = a1 + s * (b1 - a1)
    _, cp = closest_point_on_segment(a2, b2, pts)
    brute = np.min(np.linalg.norm(pts - cp, axis=1)) - r1 - r2
    tol = np.linalg.norm(b1 - a1) / (N - 1) + 1e-9
    assert brute - tol <= res.distance[0, 0] <= brute + 1e-9
    gap = np.linalg.norm(res.point_1[0, 0] - res.point_2[0, 0])
    np.testing.assert_allclose(abs(res.distance[0, 0]), gap, atol=1e-9)


def test_capsule_capsule_parallel_overlapping_and_crossing_cases():
    # parallel, overlapping in extent, 0.3 apart
    res = capsule_capsule([[0, 0, 0]], [[1, 0, 0]], [0.1], [[0.5, 0.3, 0]], [[1.5, 0.3, 0]], [0.1])
    np.testing.assert_allclose(res.distance, [[0.1]], atol=1e-12)
    # crossing axes: penetration by the sum of radii
    res = capsule_capsule([[-1, 0, 0]], [[1, 0, 0]], [0.1], [[0, -1, 0]], [[0, 1, 0]], [0.2])
    np.testing.assert_allclose(res.distance, [[-0.3]], atol=1e-12)
    # touching end caps
    res = capsule_capsule([[0, 0, 0]], [[1, 0, 0]], [0.1], [[1.2, 0, 0]], [[2, 0, 0]], [0.1])
    np.testing.assert_allclose(res.distance, [[0.0]], atol=1e-12)


plane_normal = st.tuples(coord, coord, coord).filter(lambda v: np.linalg.norm(v) > 0.1)


@SETTINGS
@given(point, point, radius, plane_normal, st.floats(-1.0, 1.0), st.booleans())
def test_capsule_plane_matches_brute_force(a, b, r, n, d, degenerate):
    a, b = _segment(a, b, degenerate)
    plane = Plane(np.array(n), d)
    res = capsule_plane(a[None], b[None], [r], plane)
    s = np.linspace(0.0, 1.0, N)[:, None]
    brute = np.min(plane.signed_distance(a + s * (b - a))) - r
    np.testing.assert_allclose(res.distance[0], brute, atol=1e-12)
    np.testing.assert_allclose(point_plane(res.point_on_plane[0], plane), 0.0, atol=1e-12)
    np.testing.assert_allclose(
        point_plane(res.point_on_capsule[0], plane), res.distance[0], atol=1e-12
    )


@SETTINGS
@given(point, plane_normal, st.floats(-1.0, 1.0))
def test_point_plane_is_the_signed_thesis_distance(p, n, d):
    A, B, C = n
    thesis = (A * p[0] + B * p[1] + C * p[2] + d) / np.sqrt(A * A + B * B + C * C)  # 4.35, signed
    np.testing.assert_allclose(point_plane(p, Plane(np.array(n), d)), thesis, atol=1e-12)


def test_capsule_behind_a_plane_is_negative():
    plane = Plane(np.array([1.0, 0, 0]), -0.2)  # x = 0.2, robot side x > 0.2
    res = capsule_plane([[0.1, 0, 0]], [[0.5, 0, 0]], [0.04], plane)
    np.testing.assert_allclose(res.distance, [-0.14])
    np.testing.assert_allclose(res.point_on_plane, [[0.2, 0, 0]])


def test_shape_mismatch_is_rejected():
    with pytest.raises(ValueError, match="expected"):
        capsule_sphere(np.zeros((2, 3)), np.zeros((3, 3)), [0.1, 0.1], np.zeros((1, 3)), [0.1])


def test_empty_inputs_give_empty_results():
    assert capsule_sphere(
        np.zeros((3, 3)), np.ones((3, 3)), 0.05, np.zeros((0, 3)), np.zeros(0)
    ).distance.shape == (3, 0)
    assert capsule_sphere(
        np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros((2, 3)), 0.1
    ).distance.shape == (0, 2)
