"""Unit behaviour of the stages: skin rule, voxels, components, MLESAC, spheres, tracking."""

import numpy as np
import pytest
from hrc_perception.plane import fit_plane_mlesac, orient_toward
from hrc_perception.segmentation import pca_normals, region_grow
from hrc_perception.skin import rgb_to_ycbcr, skin_mask
from hrc_perception.spheres import fit_spheres
from hrc_perception.split import split_by_columns
from hrc_perception.tracking import SphereTracker
from hrc_perception.voxels import components, voxelize


def test_skin_rule_is_the_thesis_chroma_box():
    rgb = np.array([[224, 172, 140], [40, 90, 200], [255, 255, 255], [120, 60, 40]], np.uint8)
    ycc = rgb_to_ycbcr(rgb)
    assert ycc[2] == pytest.approx([255, 128, 128], abs=0.6)  # white: neutral chroma (3.3)
    assert skin_mask(rgb).tolist() == [True, False, False, True]
    assert not skin_mask(rgb, cr_range=(150, 151)).any()


def test_voxel_centroids_and_counts():
    lo, hi = np.zeros(3), np.ones(3)
    pts = np.array([[0.001, 0.001, 0.001], [0.019, 0.019, 0.019], [0.5, 0.5, 0.5]])
    g = voxelize(pts, lo, hi, 0.02)
    assert g.n == 2 and sorted(g.counts.tolist()) == [1, 2]
    assert np.allclose(g.centroids[g.point_voxel[0]], [0.01, 0.01, 0.01])


def test_components_split_at_gaps_and_join_diagonal_neighbours():
    lo, hi = np.zeros(3), np.ones(3)
    a = np.array([[0.01, 0.01, 0.01], [0.03, 0.03, 0.03]])  # diagonal neighbours: one blob
    b = np.array([[0.09, 0.01, 0.01]])  # three cells away
    g = voxelize(np.vstack([a, b]), lo, hi, 0.02)
    n1, lab = components(g.ids, g.dims, gap=1)
    assert n1 == 2 and lab[g.point_voxel[0]] == lab[g.point_voxel[1]] != lab[g.point_voxel[2]]
    n2, _ = components(g.ids, g.dims, gap=2)
    assert n2 == 2  # two empty cells between: still apart at gap 2 (Chebyshev 3)
    with pytest.raises(ValueError, match="gap"):
        components(g.ids, g.dims, gap=3)


def test_mlesac_finds_a_vertical_plane_among_outliers_and_refuses_horizontal_ones():
    rng = np.random.default_rng(1)
    wall = np.column_stack(
        [np.full(300, 0.8), rng.uniform(-0.2, 0.2, 300), rng.uniform(0, 0.5, 300)]
    )
    wall += rng.normal(0, 0.003, wall.shape)
    junk = rng.uniform([0.3, -0.3, 0], [0.75, 0.3, 0.5], (150, 3))
    fit = fit_plane_mlesac(
        np.vstack([wall, junk]), 0.015, 200, rng, up=np.array([0, 0, 1.0]), max_tilt_deg=45
    )
    assert fit is not None and abs(fit.normal[0]) > 0.999
    assert fit.inliers[:300].mean() > 0.95 and fit.inliers[300:].mean() < 0.1
    n, d = orient_toward(fit.normal, fit.offset, np.zeros(3))
    assert n[0] < 0 and d > 0  # toward the robot at the origin
    table = np.column_stack([rng.uniform(0, 1, 200), rng.uniform(0, 1, 200), np.zeros(200)])
    assert (
        fit_plane_mlesac(table, 0.015, 100, rng, up=np.array([0, 0, 1.0]), max_tilt_deg=45) is None
    )


def test_mlesac_keeps_a_given_plane_unless_a_drawn_one_fits_clearly_better():
    rng = np.random.default_rng(2)
    up = np.array([0, 0, 1.0])

    def slab(x, n):
        p = np.column_stack([np.full(n, x), rng.uniform(-0.2, 0.2, n), rng.uniform(0, 0.5, n)])
        return p + rng.normal(0, 0.003, p.shape)

    # Two equally good planes 60 mm apart: drawn afresh, either may win.
    pts = np.vstack([slab(0.80, 250), slab(0.86, 250)])
    for x in (0.80, 0.86):
        given = np.array([[1.0, 0.0, 0.0, -x]])
        for _ in range(10):
            fit = fit_plane_mlesac(pts, 0.015, 64, rng, up=up, max_tilt_deg=45,
                                   hypotheses=given, hypothesis_margin=0.3)  # fmt: skip
            assert fit is not None and abs(fit.offset / fit.normal[0] + x) < 0.005
    # The slab nearer the robot (at the origin) holds a few more points: the margin keeps the
    # farther given plane, but with ``toward`` a better plane nearer the robot always wins.
    pts = np.vstack([slab(0.80, 260), slab(0.86, 240)])
    for toward, want in ((None, 0.86), (np.zeros(3), 0.80)):
        for _ in range(5):
            fit = fit_plane_mlesac(pts, 0.015, 64, rng, up=up, max_tilt_deg=45,
                                   hypotheses=np.array([[1.0, 0.0, 0.0, -0.86]]),
                                   hypothesis_margin=0.3, toward=toward)  # fmt: skip
            assert fit is not None and abs(fit.offset / fit.normal[0] + want) < 0.005
    # One plane 40 mm in front of a wall explains nothing: a drawn plane replaces it.
    wall = slab(0.80, 400)
    fit = fit_plane_mlesac(wall, 0.015, 64, rng, up=up, max_tilt_deg=45,
                           hypotheses=np.array([[1.0, 0.0, 0.0, -0.84]]), hypothesis_margin=0.3)  # fmt: skip
    assert fit is not None and fit.inliers.mean() > 0.95
    with pytest.raises(ValueError, match="hypothesis_margin"):
        fit_plane_mlesac(wall, 0.015, 64, rng, hypotheses=np.zeros((1, 4)), hypothesis_margin=-1)
    with pytest.raises(ValueError, match="hypotheses"):
        fit_plane_mlesac(wall, 0.015, 64, rng, hypotheses=np.zeros((1, 3)))


def _front_of_cylinder(radius, length, spacing, cam_dir):
    """Visible half of a cylinder along y (axis at x = 0.5, z = 0.3) seen from -x."""
    ys = np.arange(0, length, spacing)
    th = np.linspace(-np.pi / 2, np.pi / 2, 9)
    Y, T = np.meshgrid(ys, th)
    return np.column_stack(
        [0.5 - radius * np.cos(T).ravel(), Y.ravel(), 0.3 + radius * np.sin(T).ravel()]
    )


def test_repaired_algorithm_3_2_ends_and_covers_every_point():
    pts = _front_of_cylinder(0.04, 0.4, 0.02, None)
    prio = -pts[:, 0]
    sf = fit_spheres(pts, prio, np.array([-1.0, 0.2, 0.3]), radius=0.06, min_points=1,
                     limb_radius=0.0, margin=0.0, max_spheres=100)  # fmt: skip
    assert 3 <= sf.centers.shape[0] < 20
    d = np.linalg.norm(pts[:, None] - sf.centers[None], axis=2) <= sf.radii + 1e-9
    assert d.any(axis=1).all()


def test_spheres_pushed_back_along_the_view_enclose_the_hidden_back_of_the_limb():
    r = 0.04
    pts = _front_of_cylinder(r, 0.4, 0.02, None)
    sf = fit_spheres(pts, -pts[:, 0], np.array([-1.0, 0.2, 0.3]), radius=0.06, min_points=1,
                     limb_radius=0.045, margin=0.0, max_spheres=100)  # fmt: skip
    rng = np.random.default_rng(0)
    y = rng.uniform(0.02, 0.36, 2000)
    th = rng.uniform(0, 2 * np.pi, 2000)
    full = np.column_stack([0.5 + r * np.cos(th), y, 0.3 + r * np.sin(th)])  # whole surface
    inside = (np.linalg.norm(full[:, None] - sf.centers[None], axis=2) <= sf.radii).any(axis=1)
    assert inside.mean() >= 0.99
    bare = fit_spheres(pts, -pts[:, 0], np.array([-1.0, 0.2, 0.3]), radius=0.06, min_points=1,
                       limb_radius=0.0, margin=0.0, max_spheres=100)  # fmt: skip
    bare_in = (np.linalg.norm(full[:, None] - bare.centers[None], axis=2) <= bare.radii).any(
        axis=1
    )
    assert bare_in.mean() < 0.9  # without the push-back the back half is left out


def test_small_groups_are_dropped_not_a_reason_to_stop():
    rng = np.random.default_rng(0)
    stray = np.array([[0.0, 0.0, 1.0]])  # the most protruding point is a lonely speck
    arm = rng.uniform([0.4, 0, 0], [0.6, 0.3, 0.05], (200, 3))
    pts = np.vstack([stray, arm])
    prio = np.r_[10.0, np.zeros(200)]
    sf = fit_spheres(pts, prio, np.array([-1.0, 0, 0]), radius=0.06, min_points=3,
                     limb_radius=0.0, margin=0.0, max_spheres=50)  # fmt: skip
    # The thesis' `break` at the first small group would give no sphere at all.
    assert sf.dropped >= 1 and sf.centers.shape[0] >= 3
    assert not (np.linalg.norm(sf.centers - stray, axis=1) <= sf.radii).any()


def test_tracker_keeps_ids_and_converges_to_the_velocity():
    tr = SphereTracker(gate_m=0.08, max_missed=2, meas_noise_m=0.005, accel_noise=0.5)
    rng = np.random.default_rng(0)
    v = np.array([0.5, -0.2, 0.0])
    base = np.array([[0.0, 0, 0], [0.0, 0.3, 0]])
    errs = []
    for k in range(60):
        t = k / 30
        out = tr.update(base + v * t + rng.normal(0, 0.002, (2, 3)), t)
        if k >= 30:
            errs.append(np.linalg.norm(out.velocities - v, axis=1))
    assert out.ids.tolist() == [0, 1]
    assert np.median(errs) < 0.1 * np.linalg.norm(v)
    out = tr.update(np.array([[5.0, 5, 5]]), 2.0)  # far away: a new track
    assert out.ids.tolist() == [2] and np.allclose(out.velocities, 0)
    for _ in range(3):
        tr.update(np.zeros((0, 3)), 3.0 + _)
    assert tr.n_tracks == 0


def test_region_growing_on_a_plane_stays_on_the_plane():
    g = np.mgrid[0:20, 0:20].reshape(2, -1).T * 0.02
    plane = np.column_stack([g, np.zeros(len(g))])
    box = plane[:50] + np.array([0, 0, 0.3])  # parallel but far: not linked
    pts = np.vstack([plane, box])
    normals, curv = pca_normals(
        pts, np.argsort(np.linalg.norm(pts[:, None] - pts[None], axis=2), axis=1)[:, :10]
    )
    assert np.allclose(np.abs(normals[:400, 2]), 1, atol=1e-6) and curv[:400].max() < 1e-9
    region = region_grow(pts, np.array([0]), k=10, angle_deg=10, curvature=0.05, max_link_m=0.05)
    assert region[:400].all() and not region[400:].any()


def _sheet(y0, y1, z1, x0=0, depth=2):
    """Integer voxel cells of an upright sheet (a body seen from one side): x, y, z."""
    g = np.mgrid[x0 : x0 + depth, y0:y1, 0:z1].reshape(3, -1).T
    return g.astype(np.int64)


def test_two_touching_upright_bodies_split_at_the_dip_between_them():
    a, b = _sheet(0, 20, 85), _sheet(25, 45, 80)  # 0.4 m wide, 1.6–1.7 m tall, 0.1 m apart
    arm = _sheet(20, 25, 3) + np.array([0, 0, 45])  # a forearm joins them at 0.9 m
    keys = np.vstack([a, b, arm])
    parts = split_by_columns(keys, 0.02)
    assert len(parts) == 2
    owner = np.full(keys.shape[0], -1)
    for i, p in enumerate(parts):
        owner[p] = i
    assert len(set(owner[: len(a)])) == 1 and len(set(owner[len(a) : len(a) + len(b)])) == 1
    assert owner[0] != owner[len(a)]


def test_one_body_a_bumpy_torso_or_a_long_wall_is_not_split():
    legs = np.vstack([_sheet(0, 8, 40), _sheet(12, 20, 40)])  # two legs, 8 cm apart
    body = np.vstack([legs, _sheet(0, 20, 45) + np.array([0, 0, 40])])  # torso on top
    assert len(split_by_columns(body, 0.02)) == 1
    rng = np.random.default_rng(0)
    wall = _sheet(0, 120, 40)
    wall = wall[rng.uniform(size=len(wall)) > 0.3]  # 2.4 m long, holes
    assert len(split_by_columns(wall, 0.02)) == 1
    assert len(split_by_columns(np.zeros((0, 3), np.int64), 0.02)) == 1
