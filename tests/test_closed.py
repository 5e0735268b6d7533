"""Closed (watertight) reconstruction: topology, seeds, orientation, invariants, bad input."""

import json
import os

import numpy as np
import pytest

from lexfilter import (DegenerateInputError, InvalidInputError, LexfilterWarning, Reconstructor,
                       SeedError, reconstruct_closed)
from lexfilter.reconstruction import surface_topology

from _clouds import core_circle, sample_vertices, sphere, torus

GOLDEN = json.load(open(os.path.join(os.path.dirname(__file__), "golden.json")))


def _signed_volume(points, faces):
    a, b, c = points[faces[:, 0]], points[faces[:, 1]], points[faces[:, 2]]
    return np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0


def _outward_share(points, faces, center):
    n = np.cross(points[faces[:, 1]] - points[faces[:, 0]], points[faces[:, 2]] - points[faces[:, 0]])
    c = points[faces].mean(axis=1) - center
    return np.mean(np.einsum("ij,ij->i", n, c) > 0)


def test_noisy_sphere_200k_is_watertight_genus0(fast_backend):
    p = sphere(200_000, sigma=0.002, seed=7)
    r = reconstruct_closed(p, inside=[0, 0, 0], backend=fast_backend)
    t = r.topology
    assert t.watertight and t.boundary_edges == 0 and t.oriented
    assert t.euler_characteristic == 2 and t.components == 1
    # measured 0.9815 (seed 7): at this density the noise is a quarter of the spacing and
    # the lexicographic optimum bypasses ~2% of the points (the extreme noise values)
    assert 0.98 <= r.info.point_share < 0.99
    # oriented outwards: positive enclosed volume, close to the ball's
    assert _signed_volume(p, r.faces) == pytest.approx(4 / 3 * np.pi, rel=0.01)
    # the optimum need not be 2-manifold; the repair option makes it so
    fixed = reconstruct_closed(p, inside=[0, 0, 0], backend=fast_backend, make_manifold=True)
    assert fixed.topology.manifold and fixed.topology.genus == 0 and fixed.topology.watertight
    assert fixed.info.repair["nonmanifold_edges_before"] == t.nonmanifold_edges
    assert fixed.info.repair["nonmanifold_edges_after"] == 0
    # issue 3's target (>= 99 % of the points, genus 0): both clean-ups
    full = reconstruct_closed(p, inside=[0, 0, 0], backend=fast_backend, make_manifold=True,
                              insert_skipped_points=True)
    ft = full.topology
    assert ft.watertight and ft.boundary_edges == 0 and ft.manifold and ft.genus == 0
    assert full.info.point_share >= 0.99
    assert full.info.points_used == fixed.info.points_used + full.info.insertion["points_inserted"]


def test_noise_free_sphere_normals_all_point_out(backend):
    p = sphere(2000, sigma=0.0, seed=13)  # qhull, cospherical: 0.9 s here, 6.8-13 s at 5000
    r = reconstruct_closed(p, inside=[0, 0, 0], backend=backend)
    assert r.topology.manifold and r.info.point_share == 1.0
    assert _outward_share(p, r.faces, 0) == 1.0


def test_noisy_torus_100k_with_core_seeds_is_genus1(fast_backend):
    p = torus(100_000, seed=3)
    r = reconstruct_closed(p, inside=core_circle(8), backend=fast_backend, make_manifold=True)
    assert r.topology.watertight and r.topology.manifold and r.topology.genus == 1
    assert r.info.point_share >= 0.99


@pytest.mark.parametrize("cloud, genus", [(lambda: sphere(20_000, seed=1), 0),
                                          (lambda: torus(40_000, seed=2), 1)])
def test_automatic_seeds_need_no_input(cloud, genus, backend):
    p = cloud()
    # seeds="auto" is the labelling since issue 19 (tests/test_autolabel.py)
    r = reconstruct_closed(p, backend=backend, make_manifold=True, seeds="persistence")
    assert r.seeds.source == "persistence"
    assert r.seeds.voids[0].persistence >= 2.0 > r.seeds.voids[1].persistence
    assert r.topology.watertight and r.topology.genus == genus
    assert r.info.point_share >= 0.99


def test_bunny_vertices_auto_matches_golden(backend):
    g = GOLDEN["bunny_vertices_auto"]
    p, _ = sample_vertices("bunny.obj")
    assert p.shape[0] == g["n_points"]
    r = reconstruct_closed(p, backend=backend, seeds="persistence")  # "auto" before issue 19
    assert r.topology.watertight and r.topology.manifold and r.topology.genus == g["genus"]
    assert r.faces.shape[0] == g["n_faces"]
    assert r.info.point_share == 1.0
    assert r.seeds.voids[0].persistence == pytest.approx(g["top_persistence"], abs=0.05)
    assert r.seeds.voids[1].persistence == pytest.approx(g["runner_up_persistence"], abs=0.01)


def test_open_scan_has_no_enclosed_volume(fast_backend):
    p, _ = sample_vertices(os.path.join("rangemaps", "face000.ply"))
    with pytest.raises(SeedError, match="no enclosed volume.*open patch"):
        reconstruct_closed(p, backend=fast_backend)
    rec = Reconstructor(p, backend=fast_backend)
    assert rec.voids()[0].persistence < GOLDEN["face000_auto"]["max_persistence_below"]


def test_open_scan_with_a_centroid_seed_warns_about_few_points(fast_backend):
    p, _ = sample_vertices(os.path.join("rangemaps", "face000.ply"))
    with pytest.warns(LexfilterWarning, match="lie on the reconstructed surface"):
        r = reconstruct_closed(p, inside=p.mean(axis=0), backend=fast_backend)
    assert r.info.point_share < 0.5 and r.info.warnings


def test_two_spheres_one_seed_each(backend):
    a = sphere(4000, seed=1)
    b = sphere(4000, seed=2, center=(3, 0, 0))
    r = reconstruct_closed(np.vstack([a, b]), inside=[[0, 0, 0], [3, 0, 0]], backend=backend)
    assert r.topology.components == 2 and r.topology.watertight
    assert r.topology.euler_characteristic == 4
    # one seed only: the other sphere is not reconstructed
    one = reconstruct_closed(np.vstack([a, b]), inside=[[0, 0, 0]], backend=backend,
                             min_point_share=0)
    assert one.topology.components == 1 and np.unique(one.faces).max() < 4000


def test_k_label_regions_give_a_surface_between_each_pair(backend):
    # (qhull on these cospherical points: 0.8 s at 1000 + 2000, 19 s at 3000 + 6000)
    inner = sphere(1000, sigma=0.0, radius=0.5, seed=4)
    outer = sphere(2000, sigma=0.0, radius=1.0, seed=5)
    p = np.vstack([inner, outer])
    r = reconstruct_closed(p, regions=[[[0, 0, 0]], [[0.75, 0, 0], [-0.75, 0, 0]]],
                           backend=backend)
    assert r.seeds.source == "regions"
    # noise-free outer sphere: every outer point is on the hull, so no finite
    # tetrahedron is outside (label 0 is the infinite vertex alone)
    assert set(np.unique(r.tet_labels)) == {1, 2}
    assert r.topology.components == 2 and r.topology.watertight
    on_inner = np.all(r.faces < 1000, axis=1)
    on_outer = np.all(r.faces >= 1000, axis=1)
    assert on_inner.sum() + on_outer.sum() == r.faces.shape[0]
    # normals point from the higher label to the lower: region 2 (the shell) faces the
    # inner ball (label 1) inwards and the outside (label 0) outwards
    assert _outward_share(p, r.faces[on_inner], 0) == 0.0
    assert _outward_share(p, r.faces[on_outer], 0) == 1.0


def test_normals_as_seeds(backend):
    p = sphere(10_000, seed=6)
    normals = p / np.linalg.norm(p, axis=1, keepdims=True)
    r = reconstruct_closed(p, normals=normals, backend=backend, seeds="normals")
    assert r.seeds.source == "normals"
    assert r.topology.watertight and r.info.point_share >= 0.99


def test_outside_seeds_carve_the_hole_of_a_torus(backend):
    p = torus(20_000, seed=8)
    r = reconstruct_closed(p, inside=core_circle(4), outside=[[0, 0, 0]], backend=backend,
                           make_manifold=True)
    assert r.topology.genus == 1


def test_deterministic_and_permutation_invariant(backend):
    p = sphere(5000, seed=9)
    a = reconstruct_closed(p, inside=[0, 0, 0], backend=backend)
    b = reconstruct_closed(p, inside=[0, 0, 0], backend=backend)
    assert np.array_equal(a.faces, b.faces)
    perm = np.random.default_rng(0).permutation(p.shape[0])
    c = reconstruct_closed(p[perm], inside=[0, 0, 0], backend=backend)
    relabelled = np.sort(perm[c.faces], axis=1)
    assert {tuple(f) for f in relabelled} == {tuple(f) for f in np.sort(a.faces, axis=1)}


def test_reconstructor_reuses_the_triangulation(backend):
    p = sphere(5000, seed=10)
    rec = Reconstructor(p, backend=backend)
    first = rec.closed(inside=[[0, 0, 0]])
    assert "delaunay" in first.info.timings
    again = rec.closed(inside=[[0.1, 0, 0]])
    assert "delaunay" not in again.info.timings  # cached, not recomputed
    assert np.array_equal(first.faces, again.faces)


@pytest.mark.filterwarnings("ignore::lexfilter.LexfilterWarning")  # inner shell alone: few points
def test_reseeding_through_the_kept_forest_equals_a_fresh_reconstruction(backend):
    # torus-like double shell: several seed groups, outside seeds, k labels
    p = np.vstack([sphere(2500, seed=12), sphere(1200, radius=0.4, seed=13)])
    kept = Reconstructor(p, backend=backend)  # reuse=True: forest kept after the first call
    seedings = [dict(inside=[[0, 0, 0]]),
                dict(inside=[[0.7, 0, 0], [-0.7, 0, 0]], outside=[[0, 0, 0]]),
                dict(regions=[[[0, 0, 0]], [[0.7, 0, 0]]]),
                dict(seeds="persistence")]
    for kw in seedings:
        a = kept.closed(**kw)
        b = Reconstructor(p, backend=backend, reuse=False).closed(**kw)
        np.testing.assert_array_equal(a.faces, b.faces)
        np.testing.assert_array_equal(a.tet_labels, b.tet_labels)
        assert a.topology == b.topology
    assert "forest" in kept.timings and "forest" not in a.info.timings  # built once


def test_topology_of_output_is_recomputable(backend):
    p = sphere(3000, seed=11)
    r = reconstruct_closed(p, inside=[0, 0, 0], backend=backend)
    assert surface_topology(r.faces) == r.topology


# ----------------------------------------------------------------- bad input
def test_nan_coordinates():
    p = sphere(100)
    p[5, 1] = np.nan
    with pytest.raises(InvalidInputError, match="NaN or infinite.*row 5"):
        reconstruct_closed(p)


def test_too_few_points():
    with pytest.raises(DegenerateInputError, match="at least 4 points"):
        reconstruct_closed(np.eye(3))


def test_coplanar_points(backend):
    p = np.c_[np.random.default_rng(0).random((50, 2)), np.zeros(50)]
    with pytest.raises(DegenerateInputError, match="coplanar"):
        reconstruct_closed(p, backend=backend)


def test_duplicate_points_are_reported_not_lost(backend):
    p = sphere(2000, seed=12)
    p = np.vstack([p, p[:10]])
    with pytest.warns(LexfilterWarning, match="10 of 2010 points are not vertices"):
        r = reconstruct_closed(p, inside=[0, 0, 0], backend=backend)
    assert r.info.dropped_points.size == 10
    assert r.topology.watertight


def test_inside_seed_outside_the_hull(backend):
    with pytest.raises(SeedError, match="outside the convex hull"):
        reconstruct_closed(sphere(1000), inside=[[5, 0, 0]], backend=backend)


def test_inside_seed_coincides_with_outside_seed(backend):
    with pytest.raises(SeedError, match="same place"):
        reconstruct_closed(sphere(1000), inside=[[0, 0, 0]], outside=[[0, 0, 0]], backend=backend)


def test_bad_seed_arguments(backend):
    p = sphere(1000)
    with pytest.raises(InvalidInputError, match="`inside` must have shape"):
        reconstruct_closed(p, inside=[[0, 0]], backend=backend)
    with pytest.raises(InvalidInputError, match="`seeds` must be one of"):
        reconstruct_closed(p, seeds="magic", backend=backend)
    with pytest.raises(SeedError, match="needs `normals`"):
        reconstruct_closed(p, seeds="normals", backend=backend)
    with pytest.raises(InvalidInputError, match="one row per point"):
        reconstruct_closed(p, normals=np.ones((10, 3)), backend=backend)
    with pytest.raises(SeedError, match="`regions` is empty"):
        reconstruct_closed(p, regions=[], backend=backend)


def test_automatic_seeds_on_exactly_cospherical_points(fast_backend):
    # regression: every circumradius ties up to rounding; a single "oldest" tetrahedron
    # was a surface sliver and the result was that sliver's 4 faces (report of issue 7)
    p = sphere(3000, sigma=0.0, seed=0)
    r = reconstruct_closed(p, backend=fast_backend)
    assert r.topology.watertight and r.topology.genus == 0
    assert r.info.point_share == 1.0


def test_reuse_flag_is_validated():
    with pytest.raises(InvalidInputError, match="`reuse` must be True or False"):
        Reconstructor(sphere(50), reuse="yes")
