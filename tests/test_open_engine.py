"""The engine's open patch against the reference route of tests/_open_reference.py
(SciPy routing, matrix filling Alg 4 + 3, SciPy orientation): the same faces, oriented and
in the same order, on routed boundaries and on the Čech variant; and its plain-C++ API
helpers (order_boundary_vertices, orient_open_patch) as bound."""

import numpy as np
import pytest

from lexfilter import BoundaryError, InvalidInputError, Reconstructor, reconstruct_open
from lexfilter import _engine

from _clouds import fibonacci_sphere, hemisphere_with_clutter
from _open_reference import reference_open


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("every", [1, 3, 6])
def test_routed_boundary_equals_the_reference(seed, every):
    p, rim_n, _ = hemisphere_with_clutter(600, rim_n=48, seed=seed, sigma=0.01)
    loop = np.r_[np.arange(0, rim_n, every), 0]
    r = reconstruct_open(p, loop)
    faces, directed, routed = reference_open(p, loop)
    assert (len(routed) > 0) == (every > 1)
    assert r.routed_segments == routed
    np.testing.assert_array_equal(r.boundary_edges, directed)
    np.testing.assert_array_equal(r.faces, faces)


def test_route_through_a_vertex_of_many_tetrahedra_equals_the_reference():
    """A sphere and its centre: the centre lies on every tetrahedron (about 2n of them,
    past the local star search's 512), and the shortest path between antipodes runs
    through it, so the routing takes the star fallback (the whole incidence)."""
    p = np.vstack([fibonacci_sphere(700), [[0.0, 0.0, 0.0]]])
    loop = np.array([0, 699, 350, 0])  # north pole, south pole, the equator
    r = reconstruct_open(p, loop)
    faces, directed, routed = reference_open(p, loop)
    assert routed[0][2] == (0, 700, 699)  # through the centre
    assert r.routed_segments == routed
    np.testing.assert_array_equal(r.boundary_edges, directed)
    np.testing.assert_array_equal(r.faces, faces)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("every", [1, 4])
def test_cech_variant_equals_the_reference(seed, every):
    p, rim_n, _ = hemisphere_with_clutter(250, rim_n=24, seed=seed, sigma=0.01)
    loop = np.r_[np.arange(0, rim_n, every), 0]
    radius = 0.3
    r = reconstruct_open(p, loop, complex="cech", radius=radius)
    faces, directed, routed = reference_open(p, loop, complex="cech", radius=radius)
    assert r.faces.shape[0] > 0
    assert r.routed_segments == routed
    np.testing.assert_array_equal(r.boundary_edges, directed)
    np.testing.assert_array_equal(r.faces, faces)


@pytest.mark.parametrize("backend", ["cgal", "qhull"])
def test_reconstructor_route_equals_the_direct_engine_call(backend):
    """Reconstructor.open (its triangulation handed to the engine) = the engine alone."""
    p, rim_n, _ = hemisphere_with_clutter(2000, rim_n=64, seed=3)
    loop = np.r_[np.arange(0, rim_n, 4), 0]
    a = Reconstructor(p, backend=backend).open(loop)
    b = reconstruct_open(p, loop)
    np.testing.assert_array_equal(a.faces, b.faces)
    assert a.routed_segments == b.routed_segments
    assert a.info.backend == backend and b.info.backend == "cgal"


@pytest.mark.parametrize("backend", ["cgal", "qhull"])
def test_reconstructor_keeps_the_triangle_order_for_its_next_patches(backend):
    """The second patch on one Reconstructor reuses the first one's order (no "order"
    stage) and equals the patch of a fresh Reconstructor, face for face."""
    p, rim_n, _ = hemisphere_with_clutter(1500, rim_n=48, seed=5)
    loops = [np.r_[np.arange(0, rim_n, 2), 0], np.r_[np.arange(1, rim_n, 3), 1]]
    rec = Reconstructor(p, backend=backend)
    first = rec.open(loops[0])
    second = rec.open(loops[1])
    assert "order" in first.info.timings and "order" not in second.info.timings
    for loop, kept in zip(loops, (first, second)):
        fresh = Reconstructor(p, backend=backend).open(loop)
        np.testing.assert_array_equal(kept.faces, fresh.faces)
        assert kept.routed_segments == fresh.routed_segments


def test_engine_refuses_an_order_that_is_not_the_triangulations():
    p, rim_n, _ = hemisphere_with_clutter(500, rim_n=24, seed=2)
    loop = np.r_[np.arange(rim_n), 0].astype(np.int64)
    tets, nbrs = _engine.delaunay_3d(p - p.mean(axis=0))[:2]
    r = _engine.reconstruct_open(p, [loop], tetrahedra=tets, neighbors=nbrs, keep_order=True)
    again = _engine.reconstruct_open(p, [loop], tetrahedra=tets, neighbors=nbrs,
                                     order=r["order"])
    np.testing.assert_array_equal(again["faces"], r["faces"])
    bad = r["order"].copy()
    bad[0] = bad[1]  # one code twice
    with pytest.raises(InvalidInputError, match="not the triangle order of these tetrahedra"):
        _engine.reconstruct_open(p, [loop], tetrahedra=tets, neighbors=nbrs, order=bad)
    with pytest.raises(InvalidInputError, match="not the triangle order"):
        _engine.reconstruct_open(p, [loop], tetrahedra=tets, neighbors=nbrs,
                                 order=r["order"][:-1])


@pytest.mark.parametrize("threads", [1, 2])
def test_engine_checks_given_neighbours_and_order(threads):
    """Given tetrahedra are checked, not trusted: neighbours listed back (the first
    tetrahedron that is not, whichever thread finds it; chunks of 2**16), and an order
    made of the listed codes only (here one face's code from its other tetrahedron)."""
    p, rim_n, _ = hemisphere_with_clutter(30000, rim_n=48, seed=4)
    loop = np.r_[np.arange(rim_n), 0].astype(np.int64)
    tets, nbrs = _engine.delaunay_3d(p - p.mean(axis=0))[:2]
    assert tets.shape[0] > 3 * 2 ** 16
    r = _engine.reconstruct_open(p, [loop], tetrahedra=tets, neighbors=nbrs, keep_order=True,
                                 threads=threads)
    broken = nbrs.copy()
    firsts = []
    for i in (2 ** 16 + 5, 2 * 2 ** 16 + 7):  # a tetrahedron in the second and third chunk
        k = int(np.flatnonzero(broken[i] > i)[0])
        j = broken[i, k]
        broken[j, broken[j] == i] = -1  # j no longer lists i back
        firsts.append(i)
    with pytest.raises(InvalidInputError, match=f"not symmetric: tetrahedron {firsts[0]} "):
        _engine.reconstruct_open(p, [loop], tetrahedra=tets, neighbors=broken, threads=threads)
    order = r["order"].copy()
    c = int(order[len(order) // 2])
    i, k = divmod(c, 4)
    j = int(nbrs[i, k])
    assert j > i  # an interior face, listed by i
    order[len(order) // 2] = 4 * j + int(np.flatnonzero(nbrs[j] == i)[0])  # its code from j
    with pytest.raises(InvalidInputError, match="not the triangle order of these tetrahedra"):
        _engine.reconstruct_open(p, [loop], tetrahedra=tets, neighbors=nbrs, order=order,
                                 threads=threads)


def test_engine_result_carries_the_log_line_and_timings():
    p, rim_n, _ = hemisphere_with_clutter(800, rim_n=32, seed=1)
    loop = np.r_[np.arange(0, rim_n, 2), 0].astype(np.int64)
    r = _engine.reconstruct_open(p, [loop])
    assert r["message"].startswith(f"open patch (delaunay): {r['faces'].shape[0]} faces")
    assert f"({len(r['routed_segments'])} segment(s) routed)" in r["message"]
    assert list(r["timings"]) == ["delaunay", "boundary", "order", "filling", "output",
                                  "topology"]


@pytest.mark.parametrize("offset", [0.0, 1e6, -3.5e-7])
@pytest.mark.parametrize("complex_", ["delaunay", "cech"])
def test_open_result_centroid_is_numpys_mean(offset, complex_):
    # info.translation is the engine's centroid, no longer pts.mean(axis=0): the same bits
    p, rim_n, _ = hemisphere_with_clutter(300, rim_n=32, seed=2)
    p = p * 1.7 + offset
    loop = np.r_[np.arange(rim_n), 0].astype(np.int64)
    radius = 0.4 if complex_ == "cech" else None
    r = reconstruct_open(p, loop, complex=complex_, radius=radius)
    t = r.info.translation
    assert t.dtype == np.float64 and t.shape == (3,)
    assert t.tobytes() == p.mean(axis=0).tobytes()


def test_order_boundary_vertices_in_the_engine():
    t = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    ring = np.c_[np.cos(t), np.sin(t), np.zeros(12)]
    p = np.r_[ring, ring * 0.3 + [0, 0, 5]]  # two rings, far apart
    perm = np.random.default_rng(0).permutation(24)
    loops = _engine.order_boundary_vertices(p, perm.astype(np.int64))
    assert [lp.tolist() for lp in loops] == [[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 0],
                                             [12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23,
                                              12]]


@pytest.mark.parametrize("vertices, err, match", [
    ([0, 1], BoundaryError, "at least 3 vertices, got 2"),
    ([0, 1, 99], InvalidInputError, "out of range for size 24"),
    ([0, 1, 2, 3], BoundaryError, "cannot be ordered into a cycle unambiguously"),
])
def test_order_boundary_vertices_errors(vertices, err, match):
    t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    p = np.c_[np.cos(t), np.sin(t), np.zeros(24)]
    with pytest.raises(err, match=match):
        _engine.order_boundary_vertices(p, np.asarray(vertices, dtype=np.int64))


def test_odd_degree_message_names_the_input_vertex():
    """Before the engine this message named the vertex in the internal numbering."""
    from lexfilter import NotACycleError

    p, _, _ = hemisphere_with_clutter(1000, rim_n=48, seed=0)
    with pytest.raises(NotACycleError, match=r"2 vertex/vertices have odd degree \(first: "
                                             r"vertex 0, degree 1\)"):
        reconstruct_open(p, boundary_edges=[[0, 1], [1, 2]])


@pytest.mark.parametrize("lines, err, match", [
    ([[0, 1, 2, 3]], BoundaryError, "boundary polyline 0 is not closed"),
    ([[0, 1, 2, 0], [3, 4, 3]], BoundaryError, "boundary polyline 1 needs at least 3 distinct"),
    ([[0, 1, 2, 1, 3, 0]], BoundaryError, "visits vertex 1 twice"),
    ([[0, 1, 10 ** 6, 0]], InvalidInputError, r"`boundary\[0\]` has index 1000000, out of range"),
])
def test_engine_checks_polylines_itself(lines, err, match):
    """What the MeshLab plugin relies on: the engine's own checks, today's messages."""
    p, _, _ = hemisphere_with_clutter(300, rim_n=16, seed=0)
    with pytest.raises(err, match=match):
        _engine.reconstruct_open(p, [np.asarray(x, dtype=np.int64) for x in lines])


def test_thread_counts_give_the_same_patch():
    """1, 2 and 3 threads: the same faces (order and orientation), boundary and chain. The
    sizes take the threaded paths: more faces in the order than the filling's two-thread
    ring holds (4 x 8192, so it wraps) and more patch faces than a task's grain (4096)."""
    p, rim_n, _ = hemisphere_with_clutter(20000, rim_n=128, seed=7, sigma=0.005)
    loop = np.r_[np.arange(0, rim_n, 2), 0]
    runs = [_engine.reconstruct_open(p, [loop], threads=k, keep_chain=True, keep_order=True)
            for k in (1, 2, 3)]
    assert runs[0]["order"].shape[0] > 4 * 4 * 8192
    assert runs[0]["faces"].shape[0] > 2 * 4096
    assert runs[0]["chain"].sum() == runs[0]["faces"].shape[0]
    for r in runs[1:]:
        for key in ("faces", "boundary_edges", "chain", "order"):
            np.testing.assert_array_equal(r[key], runs[0][key], err_msg=key)


@pytest.mark.parametrize("seed", range(2))
def test_orientation_does_not_depend_on_the_vertex_numbering_or_threads(seed):
    """orient_open_patch numbers the vertices only to place its edge buckets (the
    pipeline passes its Morton numbering as vertex_rank): any permutation, and 2
    threads, give the rows of the default call. The rows come in with their vertices
    shuffled, so the traversal has flips to make."""
    p, rim_n, _ = hemisphere_with_clutter(20000, rim_n=128, seed=seed, sigma=0.005)
    r = _engine.reconstruct_open(p, [np.r_[np.arange(0, rim_n, 2), 0]])
    rng = np.random.default_rng(seed)
    faces = np.take_along_axis(r["faces"], rng.permuted(np.tile([0, 1, 2], (len(r["faces"]), 1)),
                                                        axis=1), axis=1)
    n = p.shape[0]
    base = _engine.orient_open_patch(faces, r["boundary_edges"], n)
    assert not np.array_equal(faces, base)  # some rows were flipped or rotated
    np.testing.assert_array_equal(base, r["faces"])  # the pipeline's own orientation
    for rank in (np.arange(n, dtype=np.int32), rng.permutation(n).astype(np.int32)):
        for threads in (1, 2):
            np.testing.assert_array_equal(
                _engine.orient_open_patch(faces, r["boundary_edges"], n, vertex_rank=rank,
                                          threads=threads), base)
    with pytest.raises(ValueError, match="permutation"):
        _engine.orient_open_patch(faces, r["boundary_edges"], n,
                                  vertex_rank=np.zeros(n, dtype=np.int32))


def _lattice_dome_with_copies():
    """An integer lattice (distances and circumspheres tie exactly) in a dome, its rows
    shuffled, a few points given twice: the routing, the order's tie rule and the dropped
    copies all see vertex numbers."""
    g = np.arange(-6, 7, dtype=float)
    x, y, z = np.meshgrid(g, g, np.arange(0, 4, dtype=float), indexing="ij")
    p = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    p = p[(np.abs(p[:, 0]) + np.abs(p[:, 1]) + p[:, 2] * 2 <= 9)]
    rng = np.random.default_rng(5)
    p = p[rng.permutation(len(p))]
    p = np.vstack([p, p[rng.choice(len(p), 6, replace=False)]])
    # a loop of four vertices on the bottom layer, (5, 3) apart: each segment is routed,
    # and lattice paths of equal length tie (the routing's ties go to the smaller row)
    def row(x, y):
        return int(np.flatnonzero((p == [x, y, 0]).all(axis=1))[0])
    corners = [row(-5, 0), row(0, -3), row(5, 0), row(0, 3)]
    return p, np.array(corners + corners[:1], dtype=np.int64)


@pytest.mark.parametrize("threads", [1, 2])
def test_morton_numbering_gives_the_input_numberings_patch(threads):
    """The engine numbers the vertices along the Morton curve when it triangulates;
    asking for the order (face codes over tetrahedra in the input numbering) keeps the
    input's numbering. Both give the same patch, boundary, routing and dropped copies."""
    p, loop = _lattice_dome_with_copies()
    renumbered = _engine.reconstruct_open(p, [loop], threads=threads)
    as_given = _engine.reconstruct_open(p, [loop], threads=threads, keep_order=True)
    assert len(renumbered["routed_segments"]) > 0
    assert renumbered["points_dropped"] == 6
    assert renumbered["faces"].shape[0] > 100
    for key in ("faces", "boundary_edges", "dropped_points"):
        np.testing.assert_array_equal(renumbered[key], as_given[key], err_msg=key)
    assert renumbered["routed_segments"] == as_given["routed_segments"]
    assert renumbered["topology"] == as_given["topology"]


def _grid_cap(k):
    """A flat grid of k x k points with a lifted ring: exact ties in R_B and R_C."""
    g = np.stack(np.meshgrid(np.arange(k), np.arange(k), indexing="ij"), -1).reshape(-1, 2)
    z = ((g[:, 0] - k // 2) ** 2 + (g[:, 1] - k // 2) ** 2 < (k // 3) ** 2).astype(float)
    return np.c_[g.astype(float), z]


@pytest.mark.parametrize("case", ["hemisphere", "hemisphere-routed", "two-loops", "grid"])
def test_contracted_filling_equals_the_filling_on_the_whole_order(case):
    """Without an order kept or given, the filling unites each tetrahedron with its
    largest neighbour first and orders only the faces between the parts and those of
    the patch inside them (cotree_filling_of_faces_contracted); with keep_order the
    whole order is built and walked. Same patch, counts and fallback."""
    if case == "grid":
        p = _grid_cap(30)
        k = 30
        ring = [0, k - 1, k * k - 1, k * (k - 1)]  # the corners: routed along the border
        boundary = [np.array(ring + [0], np.int64)]
    else:
        p, rim_n, _ = hemisphere_with_clutter(20000, rim_n=96, seed=5, sigma=0.01)
        every = 6 if case == "hemisphere-routed" else 1
        boundary = [np.r_[np.arange(0, rim_n, every), 0].astype(np.int64)]
        if case == "two-loops":
            boundary = [np.r_[np.arange(0, 48), 0].astype(np.int64),
                        np.r_[np.arange(48, 96), 48].astype(np.int64)]
    got = _engine.reconstruct_open(p, boundary=boundary)
    want = _engine.reconstruct_open(p, boundary=boundary, keep_order=True)
    assert got["faces"].shape[0] > 0
    np.testing.assert_array_equal(got["faces"], want["faces"])
    for key in ("n_triangles", "filling_fallback", "topology", "points_used"):
        assert got[key] == want[key], key
