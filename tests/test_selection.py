"""Selection semantics shared by every front end (engine/include/lexfilter/selection.hpp):
a selected part seeds the closed reconstruction, a selected region's outer ring bounds
the open patch."""

import numpy as np
import pytest

import lexfilter
from lexfilter import BoundaryError, InvalidInputError, SeedError
from lexfilter.reconstruction import selected_part_seed, selected_region_ring

from _clouds import sphere, torus

CLOSED = "generate_surface_reconstruction_lexicographic_closed"
OPEN = "generate_surface_reconstruction_lexicographic_open"


def _tube_distance(p, R=1.0):
    return np.hypot(np.hypot(p[0], p[1]) - R, p[2])


def _cap(n=3000, z=0.2, seed=1):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 3))
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    return x, x[:, 2] > z


@pytest.mark.parametrize("lo", [0.8, -1.4])  # a slab across the tube at x > lo ... two places
def test_part_across_a_tube_seeds_the_torus(lo):
    pts = torus(2000)
    sel = (pts[:, 0] > lo) & (pts[:, 0] < lo + 0.6)
    seed = selected_part_seed(pts, sel)
    assert _tube_distance(seed) < 0.3  # inside the tube (r = 0.3)
    rec = lexfilter.reconstruct_closed(pts, inside=seed[None])
    assert rec.topology.watertight and rec.topology.genus == 1
    assert rec.info.points_used == pts.shape[0]


def test_part_seed_is_independent_of_how_the_selection_is_given():
    pts = torus(1500)
    mask = pts[:, 1] > 0.7
    idx = np.flatnonzero(mask)
    rng = np.random.default_rng(3)
    assert np.array_equal(selected_part_seed(pts, mask), selected_part_seed(pts, rng.permutation(idx)))


def test_outside_part_is_the_rim_of_the_hole():
    # the vertices nearest the axis of a torus are the hole's rim: their deepest
    # tetrahedron is in the hole, outside the object
    pts = torus(2000)
    rim = np.hypot(pts[:, 0], pts[:, 1]) < 0.78
    seed = selected_part_seed(pts, rim)
    assert np.hypot(seed[0], seed[1]) < 0.7 and _tube_distance(seed) > 0.3


@pytest.mark.parametrize("selected, error, match", [
    (np.arange(3), SeedError, "has 3 vertices"),
    (np.array([0, 1, 1, 2]), InvalidInputError, "given twice"),
    (np.array([0, 1, 2, 10 ** 6]), InvalidInputError, "out of range"),
])
def test_part_seed_refuses(selected, error, match):
    with pytest.raises(error, match=match):
        selected_part_seed(torus(500), selected)


def test_flat_part_is_refused():
    rng = np.random.default_rng(0)
    pts = np.c_[rng.uniform(size=(50, 2)), np.zeros(50)]
    pts = np.vstack([pts, [[0.5, 0.5, 1.0]]])
    with pytest.raises(SeedError, match="lie in one plane"):
        selected_part_seed(pts, np.arange(50))


def test_region_ring_is_a_simple_cycle_of_region_vertices_near_its_rim():
    pts, region = _cap()
    ring = selected_region_ring(pts, region)
    assert ring[0] == ring[-1] and len(set(ring[:-1].tolist())) == ring.size - 1
    assert region[ring].all()
    # the outline of the cap z > 0.2 of a unit sphere: near z = 0.2, against 1144 cap points
    assert np.percentile(pts[ring, 2], 90) < 0.3
    assert ring[0] == ring[:-1].min() and ring[1] < ring[-2]  # canonical start and direction


def test_region_ring_is_independent_of_the_selection_order():
    pts, region = _cap()
    rng = np.random.default_rng(5)
    shuffled = rng.permutation(np.flatnonzero(region))
    assert np.array_equal(selected_region_ring(pts, region), selected_region_ring(pts, shuffled))


def test_region_ring_digs_into_a_notch():
    # an L-shaped grid region (a 10 x 10 square cut from a 20 x 20 one): its convex
    # hull passes 7 spacings from the notch's corner, the outline goes into the notch
    g = np.stack(np.meshgrid(np.arange(20.0), np.arange(20.0)), -1).reshape(-1, 2)
    rng = np.random.default_rng(2)
    pts = np.c_[g + 0.05 * rng.normal(size=g.shape), 0.05 * rng.normal(size=len(g))]
    region = ~((g[:, 0] > 9) & (g[:, 1] > 9))
    ring = selected_region_ring(pts, region)
    assert region[ring].all()
    assert np.min(np.linalg.norm(g[ring] - [9, 9], axis=1)) <= 2.5
    hull = selected_region_ring(pts, region, max_edge=1e9)
    assert np.min(np.linalg.norm(g[hull] - [9, 9], axis=1)) > 6


@pytest.mark.parametrize("selected, match", [
    (np.arange(2), "has 2 vertices"),
])
def test_region_ring_refuses(selected, match):
    with pytest.raises(BoundaryError, match=match):
        selected_region_ring(torus(500), selected)


def test_collinear_region_is_refused():
    pts = np.c_[np.linspace(0, 1, 20), np.zeros(20), np.zeros(20)]
    pts = np.vstack([pts, [[0, 1, 0], [0, 0, 1]]])
    with pytest.raises(BoundaryError, match="on one line"):
        selected_region_ring(pts, np.arange(20))


def test_open_region_is_a_disk_through_the_region_bounded_by_its_ring():
    pts, region = _cap()
    rec = lexfilter.reconstruct_open(pts, region=region)
    t = rec.topology
    assert t.manifold and t.boundary_loops == 1 and t.euler_characteristic == 1
    used = np.unique(rec.faces)
    assert region[used].all() and used.size == region.sum()
    ring = selected_region_ring(pts, region)
    edges = {tuple(sorted(e)) for e in np.c_[ring[:-1], ring[1:]].tolist()}
    assert {tuple(sorted(e)) for e in rec.boundary_edges.tolist()} >= edges - {
        tuple(sorted((a, b))) for a, b, _ in rec.routed_segments}


def test_open_region_with_a_boundary_is_refused():
    pts, region = _cap(500)
    with pytest.raises(BoundaryError, match="either `region` or a boundary"):
        lexfilter.reconstruct_open(pts, [0, 1, 2, 0], region=region)


@pytest.fixture
def python_meshset():
    """A MeshSet whose methods are the Python implementation (never the native plugin)."""
    pymeshlab = pytest.importorskip("pymeshlab")
    from lexfilter.meshlab import make_method

    class MeshSet(pymeshlab.MeshSet):
        pass

    for name in (CLOSED, OPEN):
        setattr(MeshSet, name, make_method(name))
    return pymeshlab, MeshSet()


def test_filter_selectedpart_equals_the_api(python_meshset):
    pymeshlab, ms = python_meshset
    pts = torus(1500)
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=pts))
    ms.compute_selection_by_condition_per_vertex(condselect="(x > 0.8) && (x < 1.4)")
    sel = ms.current_mesh().vertex_selection_array()
    assert sel.sum() > 100
    out = getattr(ms, CLOSED)(seedsource="selectedpart")
    api = lexfilter.reconstruct_closed(pts, inside=selected_part_seed(pts, sel)[None])
    assert np.array_equal(ms.current_mesh().face_matrix(), api.faces)
    assert out["genus"] == 1 and out["is_watertight"]


def test_filter_selectedregion_equals_the_api(python_meshset):
    pymeshlab, ms = python_meshset
    pts, _ = _cap(2000)
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=pts))
    ms.compute_selection_by_condition_per_vertex(condselect="z > 0.2")
    region = ms.current_mesh().vertex_selection_array()
    out = getattr(ms, OPEN)(boundarysource="selectedregion")
    api = lexfilter.reconstruct_open(pts, region=region)
    assert np.array_equal(ms.current_mesh().face_matrix(), api.faces)
    assert out["boundary_loops"] == 1


@pytest.mark.parametrize("name, params, error, match", [
    (CLOSED, {"seedsource": "selectedpart"}, SeedError, "select a part of the object"),
    (OPEN, {"boundarysource": "selectedregion"}, BoundaryError, "select the patch region"),
])
def test_filter_without_a_selection_says_so(python_meshset, name, params, error, match):
    pymeshlab, ms = python_meshset
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=torus(300)))
    with pytest.raises(error, match=match):
        getattr(ms, name)(**params)
