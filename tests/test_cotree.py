"""Co-tree filling (DESIGN §4 Fact 2) against Alg 4+3 on the Delaunay 2-skeleton.

Agreement element for element on random clouds (cycles = boundaries of
random triangle sets, and simple loops of the 1-skeleton), with and without
the forced exact fallback; properties (boundary = cycle, permutation
invariance, determinism); bad input.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _lexhelpers import (boundary_edges, delaunay_cloud, random_loop, same_edge_set,
                         triangle_edges)
from lexfilter._errors import InvalidInputError, NotABoundaryError, NotACycleError
from lexfilter.core._chains import lexicographic_minimal_filling
from lexfilter.core._cotree import CotreeInfo, cotree_filling

CLOUDS = [(1200, 11, "cube"), (2500, 12, "cube"), (2000, 13, "sphere")]


def _fill(dual, order, cycle, **kw):
    return cotree_filling(dual.n_dual_vertices, dual.dual_edges, dual.triangles, order,
                          cycle, **kw)


def _random_cycle(dual, rng, kind):
    if kind == "triangles":
        sel = rng.random(dual.triangles.shape[0]) < rng.choice([0.002, 0.05, 0.3])
        return boundary_edges(dual.triangles[sel])
    return random_loop(dual.triangles, rng)


# ------------------------------------------------------------- agreement
@pytest.mark.parametrize("n_points,cloud_seed,kind", CLOUDS)
@pytest.mark.parametrize("cycle_kind", ["triangles", "loop"])
@pytest.mark.parametrize("seed", range(3))
def test_cotree_equals_alg_4_3(n_points, cloud_seed, kind, cycle_kind, seed):
    _, _, dual, order = delaunay_cloud(n_points, cloud_seed, kind)
    rng = np.random.default_rng(seed)
    cycle = _random_cycle(dual, rng, cycle_kind)
    chain, info = _fill(dual, order, cycle, return_info=True)
    want = lexicographic_minimal_filling(dual.triangles, order, cycle)
    np.testing.assert_array_equal(chain, want)
    assert isinstance(info, CotreeInfo) and not info.fallback and info.n_core == 0
    assert info.n_peeled == info.n_cotree == info.n_edges - (dual.triangles.max() + 1) + 1
    assert info.n_tree == dual.n_dual_vertices - 1
    assert same_edge_set(boundary_edges(dual.triangles[chain]), cycle)


@pytest.mark.parametrize("n_points,cloud_seed,kind", CLOUDS[:2])
@pytest.mark.parametrize("max_steps", [0, 1, 500, 5000])
def test_forced_exact_fallback_gives_the_same_chain(n_points, cloud_seed, kind, max_steps):
    _, _, dual, order = delaunay_cloud(n_points, cloud_seed, kind)
    rng = np.random.default_rng(max_steps)
    cycle = _random_cycle(dual, rng, "triangles")
    chain, info = _fill(dual, order, cycle, return_info=True)
    forced, finfo = _fill(dual, order, cycle, return_info=True, _max_peel_steps=max_steps)
    np.testing.assert_array_equal(forced, chain)
    assert finfo.fallback and finfo.n_peeled == max_steps
    assert finfo.n_core == finfo.n_cotree - max_steps
    np.testing.assert_array_equal(forced, lexicographic_minimal_filling(dual.triangles, order,
                                                                        cycle))


def test_empty_cycle_gives_empty_chain():
    _, _, dual, order = delaunay_cloud(1200, 11, "cube")
    chain = _fill(dual, order, np.zeros((0, 2), np.int64))
    assert chain.shape == (dual.triangles.shape[0],) and not chain.any()


def test_single_tetrahedron_docstring_example():
    tri = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    dual = np.array([[0, 1]] * 4)
    cyc = [[0, 1], [1, 2], [0, 2]]
    assert cotree_filling(2, dual, tri, [0, 1, 2, 3], cyc).tolist() == [True, False, False, False]
    # rank triangle 0 largest: the other three win
    assert cotree_filling(2, dual, tri, [1, 2, 3, 0], cyc).tolist() == [False, True, True, True]


# ------------------------------------------------------------ properties
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), density=st.sampled_from([0.001, 0.01, 0.1, 0.5]))
def test_boundary_of_filling_is_the_cycle(seed, density):
    _, _, dual, order = delaunay_cloud(1200, 11, "cube")
    rng = np.random.default_rng(seed)
    cycle = boundary_edges(dual.triangles[rng.random(dual.triangles.shape[0]) < density])
    cycle = cycle[rng.permutation(cycle.shape[0])]
    flip = rng.random(cycle.shape[0]) < 0.5
    cycle[flip] = cycle[flip][:, ::-1]  # any order and orientation of the cycle edges
    chain = _fill(dual, order, cycle)
    assert same_edge_set(boundary_edges(dual.triangles[chain]), cycle)
    again = _fill(dual, order, cycle.copy())  # determinism
    np.testing.assert_array_equal(again, chain)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_invariant_under_permuting_triangles_dual_vertices_and_points(seed):
    _, _, dual, order = delaunay_cloud(1200, 11, "cube")
    rng = np.random.default_rng(seed)
    f = dual.triangles.shape[0]
    cycle = _random_cycle(dual, rng, "loop" if seed % 2 else "triangles")
    base = _fill(dual, order, cycle)
    pt = rng.permutation(f)  # new triangle i = old triangle pt[i]
    inv = np.empty(f, np.int64)
    inv[pt] = np.arange(f)
    pv = rng.permutation(dual.n_dual_vertices)  # relabel dual vertices
    npts = int(dual.triangles.max()) + 1
    pp = rng.permutation(npts)  # relabel points
    tri = pp[dual.triangles[pt]]
    tri = np.take_along_axis(tri, np.argsort(rng.random(tri.shape), axis=1), axis=1)
    de = pv[dual.dual_edges[pt]]
    got = cotree_filling(dual.n_dual_vertices, de, tri, inv[order], pp[cycle])
    np.testing.assert_array_equal(got, base[pt])


def test_outputs_only_cotree_triangles_and_the_chain_is_unique_there():
    """Γ avoids the maximum spanning tree of the dual graph (Fact 2)."""
    from lexfilter import _engine

    _, _, dual, order = delaunay_cloud(1200, 11, "cube")
    cot = ~_engine.maximum_spanning_forest_mask(dual.n_dual_vertices, dual.dual_edges, order)
    assert cot.sum() == dual.triangles.shape[0] - (dual.n_dual_vertices - 1)
    rng = np.random.default_rng(0)
    for _ in range(5):
        chain = _fill(dual, order, random_loop(dual.triangles, rng))
        assert not chain[~cot].any()


# ------------------------------------------------------------- bad input
TRI = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
DUAL = np.array([[0, 1]] * 4)
CYC = np.array([[0, 1], [1, 2], [0, 2]])


@pytest.mark.parametrize("kwargs,match", [
    (dict(triangles=TRI[:, :2]), r"`triangles` must have shape \(f, 3\)"),
    (dict(triangles=TRI[:3]), r"`triangles` \(shape \(3, 3\)\) and `dual_edges` \(shape \(4, 2\)\)"),
    (dict(triangles=np.array([[0, 1, 1], [0, 1, 3], [0, 2, 3], [1, 2, 3]])),
     r"`triangles` is not simplicial: triangle 0 \[0, 1, 1\] repeats a vertex"),
    (dict(triangles=-TRI), r"`triangles` has a negative index"),
    (dict(dual_edges=np.array([[0, 1]] * 3 + [[0, 2]])), r"`dual_edges` has index 2, out of range"),
    (dict(dual_edges=DUAL[:, :1]), r"`dual_edges` must have shape \(f, 2\)"),
    (dict(order=[0, 1, 1, 2]), r"`order` is not a permutation of range\(4\)"),
    (dict(order=[0, 1, 2]), r"`order` must rank all 4 simplices"),
    (dict(n_dual_vertices=None), r"`n_dual_vertices` must be an integer"),
    (dict(cycle_edges=[[0, 1, 2]]), r"`cycle_edges` must have shape \(r, 2\)"),
    (dict(cycle_edges=[[0, 0], [1, 2]]), r"`cycle_edges` row 0 \[0, 0\] is not an edge"),
    (dict(cycle_edges=[[0, 1], [1, 0], [1, 2], [2, 0]]),
     r"`cycle_edges` lists the edge \[0, 1\] twice \(rows 0 and 1\)"),
    (dict(triangles=np.zeros((0, 3), int), dual_edges=np.zeros((0, 2), int), order=[]),
     r"`triangles` is empty"),
])
def test_invalid_input(kwargs, match):
    args = dict(n_dual_vertices=2, dual_edges=DUAL, triangles=TRI, order=[0, 1, 2, 3],
                cycle_edges=CYC)
    args.update(kwargs)
    with pytest.raises(InvalidInputError, match=match):
        cotree_filling(**args)


@pytest.mark.parametrize("cycle,match", [
    ([[0, 1], [1, 2]], r"not a cycle: 2 vertex/vertices have odd degree \(first: vertex 0"),
    ([[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]], r"odd degree \(first: vertex 0, degree 3\)"),
])
def test_open_polyline_is_not_a_cycle(cycle, match):
    with pytest.raises(NotACycleError, match=match):
        cotree_filling(2, DUAL, TRI, [0, 1, 2, 3], cycle)


def test_cycle_edge_not_in_the_complex():
    with pytest.raises(NotABoundaryError,
                       match=r"2 edge\(s\) that are not edges of any triangle \(first: \[3, 9\]"):
        cotree_filling(2, DUAL, TRI, [0, 1, 2, 3], [[0, 1], [1, 3], [3, 9], [9, 0]])


def test_polyline_on_a_delaunay_complex_is_rejected():
    _, _, dual, order = delaunay_cloud(1200, 11, "cube")
    loop = random_loop(dual.triangles, np.random.default_rng(5))
    with pytest.raises(NotACycleError, match=r"odd degree"):
        _fill(dual, order, loop[1:])


def test_octahedron_with_one_solid_cell():
    """An octahedral 2-sphere around one (non-simplicial) cell: dual graph inside 0, outside 1."""
    tri = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 1, 4],
                    [5, 1, 2], [5, 2, 3], [5, 3, 4], [5, 1, 4]])
    dual = np.array([[0, 1]] * 8)
    order = np.arange(8)
    # the triangle-free edge 1-3 closes an even cycle that bounds nothing
    with pytest.raises(NotABoundaryError, match="not edges of any triangle"):
        cotree_filling(2, dual, tri, order, [[1, 2], [2, 3], [1, 3]])
    # a sphere's 1-cycles bound: the equator is filled by one hemisphere (the lower-ranked)
    chain = cotree_filling(2, dual, tri, order, [[1, 2], [2, 3], [3, 4], [1, 4]])
    assert chain.tolist() == [True] * 4 + [False] * 4


def test_cycle_that_bounds_nothing_in_a_non_ball_is_reported():
    """A 3x3 torus around one solid cell: its meridian is an even cycle bounding nothing."""
    v = lambda i, j: 3 * (i % 3) + (j % 3)  # noqa: E731
    tri = np.array([t for i in range(3) for j in range(3)
                    for t in ([v(i, j), v(i + 1, j), v(i + 1, j + 1)],
                              [v(i, j), v(i, j + 1), v(i + 1, j + 1)])])
    dual = np.array([[0, 1]] * tri.shape[0])
    meridian = [[v(0, 0), v(1, 0)], [v(1, 0), v(2, 0)], [v(2, 0), v(0, 0)]]
    for steps in (None, 0):  # after full peeling, and through the exact fallback
        with pytest.raises(NotACycleError, match=r"does not bound: .* (left over|bound no chain)"):
            cotree_filling(2, dual, tri, np.arange(tri.shape[0]), meridian,
                           _max_peel_steps=steps)
