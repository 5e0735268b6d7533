"""Delaunay wrapper, dual graph, simplex order, point location, orientation."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay

from lexfilter import DegenerateInputError, InvalidInputError, LexfilterWarning
from lexfilter.geometry import edge_radii, simplex_order, tetrahedron_radii, triangle_radii
from lexfilter.geometry._delaunay import delaunay_3d
from lexfilter.geometry._dual import delaunay_dual_graph
from lexfilter.geometry._locate import locate_points
from lexfilter.geometry._orientation import (OUTWARD, _det, outward_faces, smallest_first,
                                            tetrahedron_signs)

import _references


def _brute_ball(p):
    """Smallest enclosing ball radius of a few points by checking all subsets."""
    best = np.inf
    for k in range(2, len(p) + 1):
        for sub in itertools.combinations(range(len(p)), k):
            q = p[list(sub)]
            a = q[1:] - q[0]
            g = a @ a.T
            try:
                y = np.linalg.solve(g, 0.5 * np.diag(g))
            except np.linalg.LinAlgError:
                continue
            c = q[0] + y @ a
            r = np.linalg.norm(q[0] - c)
            if np.all(np.linalg.norm(p - c, axis=1) <= r * (1 + 1e-9)):
                best = min(best, r)
    return best


@pytest.mark.parametrize("seed", range(20))
def test_radii_match_brute_force(seed):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(4, 3))
    rb, rc = tetrahedron_radii(p, [[0, 1, 2, 3]])
    assert rb[0] == pytest.approx(_brute_ball(p), rel=1e-9)
    tb, tc = triangle_radii(p, [[0, 1, 2]])
    assert tb[0] == pytest.approx(_brute_ball(p[:3]), rel=1e-9)
    a, b, c = np.linalg.norm(p[1] - p[2]), np.linalg.norm(p[0] - p[2]), np.linalg.norm(p[0] - p[1])
    area = 0.5 * np.linalg.norm(np.cross(p[1] - p[0], p[2] - p[0]))
    assert tc[0] == pytest.approx(a * b * c / (4 * area), rel=1e-9)
    assert edge_radii(p, [[0, 3]])[0] == pytest.approx(np.linalg.norm(p[0] - p[3]) / 2)


def test_order_is_the_documented_key_and_ignores_input_order():
    rng = np.random.default_rng(1)
    p = rng.integers(0, 3, (15, 3)).astype(float)  # a grid: many exact ties
    tri = np.array(list(itertools.combinations(range(15), 3)))
    rb, rc = triangle_radii(p, tri)
    want = sorted(range(len(tri)), key=lambda i: (rb[i], -rc[i], tuple(tri[i])))
    assert simplex_order(p, tri).tolist() == want
    perm = rng.permutation(len(tri))
    shuffled = np.array([np.roll(t, k) for t, k in zip(tri[perm], rng.integers(0, 3, len(tri)))])
    assert (perm[simplex_order(p, shuffled)]).tolist() == want


def test_flat_triangle_has_infinite_circumradius():
    rb, rc = triangle_radii([[0, 0, 0], [1, 0, 0], [3, 0, 0]], [[0, 1, 2]])
    assert rc[0] == np.inf and rb[0] == 1.5


def test_delaunay_reports_duplicates():
    p = np.random.default_rng(0).random((200, 3))
    p = np.vstack([p, p[:5]])
    with pytest.warns(LexfilterWarning, match="5 of 205 points are not vertices"):
        t = delaunay_3d(p, backend="qhull")
    assert t.dropped.size == 5
    assert np.all(np.linalg.norm(p[t.dropped] - p[t.represented_by], axis=1) == 0)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(*[st.sampled_from([-1.0, -0.0, 0.0, 0.5, 2.0])] * 3),
                min_size=1, max_size=40))
def test_duplicate_check_is_a_full_row_comparison(rows):
    from lexfilter.geometry._delaunay import _has_duplicates

    p = np.array(rows, dtype=np.float64)
    # reference: every pair of rows, +0.0 equal to -0.0 as in ==
    want = any(np.array_equal(p[i], p[j]) for i in range(len(p)) for j in range(i))
    assert _has_duplicates(p) == want


@pytest.mark.parametrize("bad, err, match", [
    (np.zeros((3, 3)), DegenerateInputError, "at least 4 points"),
    (np.c_[np.random.default_rng(0).random((20, 2)), np.zeros(20)], DegenerateInputError, "coplanar"),
    (np.full((5, 3), np.nan), InvalidInputError, "NaN"),
    (np.zeros((5, 2)), InvalidInputError, r"shape \(n, 3\)"),
])
def test_delaunay_bad_input(bad, err, match):
    with pytest.raises(err, match=match):
        delaunay_3d(bad, backend="qhull")


def test_unknown_backend():
    with pytest.raises(InvalidInputError, match="backend"):
        delaunay_3d(np.random.default_rng(0).random((10, 3)), backend="fast")


def test_dual_graph_counts_and_euler():
    p = np.random.default_rng(3).random((1500, 3))
    t = delaunay_3d(p, backend="qhull")
    g = delaunay_dual_graph(t.tetrahedra, t.neighbors)
    hull = Delaunay(p).convex_hull
    assert np.sum(g.dual_edges[:, 1] == g.n_tets) == len(hull)
    assert 2 * (len(g.triangles) - len(hull)) + len(hull) == 4 * g.n_tets
    tri_sorted = np.sort(g.triangles, axis=1)
    assert np.array_equal(tri_sorted, g.triangles)
    edges = np.unique(np.concatenate([tri_sorted[:, [0, 1]], tri_sorted[:, [0, 2]],
                                      tri_sorted[:, [1, 2]]]), axis=0)
    assert 1500 - len(edges) + len(g.triangles) - g.n_tets == 1  # a 3-ball
    # opposite vertices complete each triangle to its tetrahedra
    fin = g.dual_edges[:, 1] < g.n_tets
    for side in (0, 1):
        tets = g.dual_edges[fin, side]
        full = np.sort(np.c_[g.triangles[fin], g.opposite[fin, side]], axis=1)
        assert np.array_equal(full, np.sort(t.tetrahedra[tets], axis=1))



def test_int32_dual_graph_gives_the_int64_results_without_copies():
    # the dual graph is int32 (memory); the core takes it as is and answers as for int64
    from lexfilter.core import (cotree_filling, lexicographic_partition,
                                maximum_spanning_forest, partition_on_forest)
    from lexfilter.core._lexmincut import _validate_graph
    from lexfilter.geometry import triangle_order

    p = np.random.default_rng(4).random((800, 3))
    t = delaunay_3d(p, backend="qhull")
    g = delaunay_dual_graph(t.tetrahedra, t.neighbors)
    assert g.triangles.dtype == g.dual_edges.dtype == g.opposite.dtype == np.int32
    order = triangle_order(p, g.triangles)
    assert _validate_graph(g.n_dual_vertices, g.dual_edges, order)[1] is g.dual_edges
    wide = g.dual_edges.astype(np.int64)
    seeds, labels = [0, 5, g.n_tets], [1, 1, 0]
    a = lexicographic_partition(g.n_dual_vertices, g.dual_edges, order, seeds, labels)
    b = lexicographic_partition(g.n_dual_vertices, wide, order, seeds, labels)
    assert np.array_equal(a.cut, b.cut) and np.array_equal(a.labels, b.labels) and a.n_cut
    c = partition_on_forest(maximum_spanning_forest(g.n_dual_vertices, g.dual_edges, order),
                            seeds, labels)
    assert np.array_equal(a.cut, c.cut)
    tri = g.triangles[order[:1]].astype(np.int64)[0]  # a triangle's boundary is a cycle
    cycle = np.array([[tri[0], tri[1]], [tri[1], tri[2]], [tri[0], tri[2]]])
    f32 = cotree_filling(g.n_dual_vertices, g.dual_edges, g.triangles, order, cycle)
    f64 = cotree_filling(g.n_dual_vertices, wide, g.triangles.astype(np.int64), order, cycle)
    assert np.array_equal(f32, f64) and f32.sum() >= 1

def test_dual_graph_rejects_asymmetric_neighbors():
    tets = np.array([[0, 1, 2, 3], [1, 2, 3, 4]])
    nbrs = np.array([[1, -1, -1, -1], [-1, -1, -1, -1]])
    with pytest.raises(InvalidInputError, match="not symmetric"):
        delaunay_dual_graph(tets, nbrs)


def test_dual_graph_refuses_neighbours_sharing_no_face():
    # symmetric, but the two tetrahedra share only vertices 1 and 2: the
    # opposite vertex would be made up
    tets = np.array([[0, 1, 2, 3], [1, 2, 4, 5]])
    nbrs = np.array([[1, -1, -1, -1], [-1, -1, -1, 0]])
    with pytest.raises(InvalidInputError, match="share no face"):
        delaunay_dual_graph(tets, nbrs)


@pytest.mark.parametrize("cloud", ["random", "grid"])
def test_trusted_dual_graph_equals_the_checked_one(cloud, backend):
    # the pipelines skip the symmetry check on their own triangulations and
    # take the opposite vertex from a sum: the same arrays as the checked path
    rng = np.random.default_rng(8)
    p = rng.random((3000, 3)) if cloud == "random" else \
        np.stack(np.meshgrid(*[np.arange(7.0)] * 3), -1).reshape(-1, 3)
    t = delaunay_3d(p, backend=backend)
    a = delaunay_dual_graph(t.tetrahedra, t.neighbors)
    b = delaunay_dual_graph(t.tetrahedra, t.neighbors, check=False)
    ref = dict(zip(("triangles", "dual_edges", "opposite", "n_tets"),
                   _references.dual_graph(t.tetrahedra, t.neighbors)))
    for name in ("triangles", "dual_edges", "opposite"):
        assert np.array_equal(getattr(a, name), ref[name]), name
        assert np.array_equal(getattr(b, name), ref[name]), name
    assert a.n_tets == b.n_tets == ref["n_tets"]


def test_locate_matches_find_simplex():
    rng = np.random.default_rng(4)
    p = rng.random((3000, 3))
    d = Delaunay(p)
    q = rng.uniform(-0.2, 1.2, (500, 3))
    got = locate_points(p, d.simplices, d.neighbors, q)
    ref = d.find_simplex(q)
    assert np.array_equal(got < 0, ref < 0)
    inside = got >= 0
    # same tetrahedron, or a tetrahedron that also contains the query (on a face)
    same = got[inside] == ref[inside]
    assert same.mean() > 0.99


def test_orientation_agrees_with_determinant_and_faces_point_out():
    rng = np.random.default_rng(5)
    p = rng.random((2000, 3))
    t = delaunay_3d(p, backend="qhull")
    s = tetrahedron_signs(p, t.tetrahedra, t.neighbors)
    assert np.array_equal(s, np.sign(_det(p, t.tetrahedra)).astype(np.int8))
    idx = np.arange(t.tetrahedra.shape[0])
    for k in range(4):
        f = outward_faces(t.tetrahedra, s, idx, t.tetrahedra[:, k])
        n = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])
        assert np.all(np.einsum("ij,ij->i", n, p[t.tetrahedra[:, k]] - p[f[:, 0]]) < 0)
        # the compiled kernel equals the plain NumPy formula, row for row
        T = t.tetrahedra
        kk = np.argmax(T == T[:, k][:, None], axis=1)
        ref = np.take_along_axis(T, OUTWARD[kk], axis=1)
        ref[s < 0] = ref[s < 0][:, ::-1]
        np.testing.assert_array_equal(f, smallest_first(ref))
        assert (f[:, 0] < f[:, 1]).all() and (f[:, 0] < f[:, 2]).all()
