"""Lexicographic min cut (Alg 5), k-label partition, spanning-forest route, union-find.

Ladder: brute force on tiny graphs (every edge subset enumerated), then
agreement of the three implementations with the matrix route (Alg 1+2) on
Delaunay dual graphs of random clouds, then properties and bad input.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _lexhelpers import (brute_force_partition, delaunay_cloud, labels_after_cut,
                         random_small_graph)
from lexfilter._errors import InvalidInputError, SeedError
from lexfilter.core._chains import lexicographic_optimal_homologous_chain
from lexfilter.core._lexmincut import (MinCut, Partition, lexicographic_min_cut,
                                       lexicographic_partition, maximum_spanning_forest,
                                       partition_on_forest, spanning_forest_labelling)


# ----------------------------------------------------------- brute force
@pytest.mark.parametrize("seed", range(200))
def test_lmc_equals_enumerated_lex_min_cut(seed):
    n, edges, order, rng = random_small_graph(seed)
    verts = rng.permutation(n)
    n_src = int(rng.integers(1, n))  # leave at least one vertex for the sinks
    n_snk = int(rng.integers(1, n - n_src + 1))
    sources, sinks = verts[:n_src], verts[n_src:n_src + n_snk]
    want_cut, want_side = brute_force_partition(
        n, edges, order, np.r_[sources, sinks], np.r_[np.zeros(n_src), np.ones(n_snk)])
    got = lexicographic_min_cut(n, edges, order, sources, sinks)
    assert isinstance(got, MinCut)
    np.testing.assert_array_equal(got.cut, want_cut)
    np.testing.assert_array_equal(got.side, want_side.astype(np.int8))
    assert got.side.dtype == np.int8 and got.cut.dtype == bool
    assert got.n_cut == int(want_cut.sum())
    assert not got.cut[edges[:, 0] == edges[:, 1]].any()  # self-loops never cut


@pytest.mark.parametrize("seed", range(200))
def test_partition_equals_enumerated_lex_min_multiway_cut(seed):
    n, edges, order, rng = random_small_graph(1000 + seed)
    k = int(rng.integers(1, min(n, 4) + 1))
    verts = rng.permutation(n)
    sizes = rng.integers(1, 3, size=k)
    seeds, labels, used = [], [], 0
    values = rng.choice(50, size=k, replace=False)  # arbitrary label values
    for g in range(k):
        take = verts[used:used + sizes[g]]
        used += take.size
        if take.size == 0:
            break
        seeds += take.tolist()
        labels += [int(values[g])] * take.size
    want_cut, want_labels = brute_force_partition(n, edges, order, seeds, labels)
    for impl in (lexicographic_partition, spanning_forest_labelling):
        got = impl(n, edges, order, seeds, labels)
        assert isinstance(got, Partition)
        np.testing.assert_array_equal(got.cut, want_cut, err_msg=impl.__name__)
        np.testing.assert_array_equal(got.labels, want_labels, err_msg=impl.__name__)
        assert got.n_cut == int(want_cut.sum())


def test_docstring_example_path():
    edges = np.array([[0, 1], [1, 2], [2, 3], [3, 4]])
    p = lexicographic_partition(5, edges, [0, 1, 2, 3], seeds=[0, 2, 4], labels=[7, 8, 9])
    assert p.labels.tolist() == [7, 8, 8, 9, 9]
    assert p.cut.tolist() == [True, False, True, False]


def test_unreachable_vertices_get_minus_one():
    edges = np.array([[0, 1], [2, 3]])
    r = lexicographic_min_cut(5, edges, [0, 1], [0], [1])
    assert r.cut.tolist() == [True, False] and r.side.tolist() == [0, 1, -1, -1, -1]


def test_parallel_edges_are_cut_separately():
    edges = np.array([[0, 1], [1, 0], [0, 1]])
    r = lexicographic_min_cut(2, edges, [2, 0, 1], 0, 1)
    assert r.cut.all() and r.n_cut == 3


# ------------------------------------------------------------ union-find
@pytest.mark.parametrize("seed", range(5))
def test_union_find_matches_scipy_components(seed):
    """The engine's packed disjoint sets (union_find.hpp) against SciPy's components."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from lexfilter import _engine

    rng = np.random.default_rng(seed)
    n = 300
    pairs = rng.integers(0, n, size=(250, 2))
    tags = rng.integers(-1, 7, size=250).astype(np.int32)
    roots, set_tags = _engine._disjoint_sets_for_test(n, pairs, tags)
    _, comp = connected_components(
        coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)),
        directed=False)
    # the same partition as SciPy's, each set named by one of its members
    assert np.unique(np.c_[roots, comp], axis=0).shape[0] == comp.max() + 1
    assert (roots[roots] == roots).all()
    # a set's tag is the one given with the last union that joined two of its parts
    want = np.full(n, -1)
    last = {}  # root of a naive forest -> tag of its set
    parent = list(range(n))

    def root(x):
        while parent[x] != x:
            x = parent[x]
        return x

    for (a, b), t in zip(pairs.tolist(), tags.tolist()):
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[rb] = ra
            last[ra] = t
            last.pop(rb, None)
    for x in range(n):
        want[x] = last.get(root(x), -1)
    np.testing.assert_array_equal(set_tags, want)


# ------------------------------------------------------- agreement on 3D
def _matrix_route(tets, dual, order, sources, sinks):
    """Alg 1+2: lex-min 2-chain homologous to ∂(sources) in M minus every seed cell."""
    inside = np.zeros(dual.n_dual_vertices, dtype=bool)
    inside[sources] = True
    de = dual.dual_edges
    chain = inside[de[:, 0]] ^ inside[de[:, 1]]
    keep = np.ones(dual.n_tets, dtype=bool)
    seeds = np.r_[sources, sinks]
    keep[seeds[seeds < dual.n_tets]] = False  # the infinite seed is the outside cell
    return lexicographic_optimal_homologous_chain(dual.triangles, tets[keep], order, chain)


CLOUDS = [(1500, 1, "cube"), (2500, 2, "cube"), (2000, 3, "sphere")]


@pytest.mark.parametrize("n_points,cloud_seed,kind", CLOUDS)
@pytest.mark.parametrize("n_src,n_snk", [(1, 0), (1, 1), (4, 3), (12, 8)])
def test_lmc_agrees_with_spanning_forest_and_matrix_route(n_points, cloud_seed, kind,
                                                        n_src, n_snk):
    pts, tets, dual, order = delaunay_cloud(n_points, cloud_seed, kind)
    rng = np.random.default_rng(100 * n_src + n_snk)
    cells = rng.choice(dual.n_tets, size=n_src + n_snk, replace=False)
    sources = cells[:n_src]
    sinks = np.r_[cells[n_src:], dual.infinite]
    nv, de = dual.n_dual_vertices, dual.dual_edges
    lmc = lexicographic_min_cut(nv, de, order, sources, sinks)
    forest = spanning_forest_labelling(nv, de, order, np.r_[sources, sinks],
                                       np.r_[np.zeros(n_src), np.ones(sinks.size)].astype(int))
    np.testing.assert_array_equal(lmc.cut, forest.cut)
    np.testing.assert_array_equal(lmc.side, forest.labels)
    matrix = _matrix_route(tets, dual, order, sources, sinks)
    np.testing.assert_array_equal(lmc.cut, matrix)
    # the cut is exactly the dual edges between the two sides
    s = lmc.side
    np.testing.assert_array_equal(lmc.cut, s[de[:, 0]] != s[de[:, 1]])
    assert lmc.n_cut > 0 and (s >= 0).all()


def test_lmc_with_infinite_source_is_the_mirror_image():
    _, tets, dual, order = delaunay_cloud(1500, 1, "cube")
    nv, de = dual.n_dual_vertices, dual.dual_edges
    a = lexicographic_min_cut(nv, de, order, [5, 9], [dual.infinite, 77])
    b = lexicographic_min_cut(nv, de, order, [dual.infinite, 77], [5, 9])
    np.testing.assert_array_equal(a.cut, b.cut)
    np.testing.assert_array_equal(a.side, 1 - b.side)
    np.testing.assert_array_equal(b.cut, _matrix_route(tets, dual, order, [77, dual.infinite],
                                                       [5, 9]))


@pytest.mark.parametrize("n_points,cloud_seed,kind", CLOUDS)
@pytest.mark.parametrize("k", [2, 3, 6])
def test_k_label_partition_agrees_with_spanning_forest(n_points, cloud_seed, kind, k):
    _, tets, dual, order = delaunay_cloud(n_points, cloud_seed, kind)
    rng = np.random.default_rng(k)
    seeds = np.r_[rng.choice(dual.n_tets, size=3 * k, replace=False), dual.infinite]
    labels = np.r_[np.repeat(np.arange(k) * 10, 3), 0]  # the outside joins label 0
    nv, de = dual.n_dual_vertices, dual.dual_edges
    p = lexicographic_partition(nv, de, order, seeds, labels)
    q = spanning_forest_labelling(nv, de, order, seeds, labels)
    np.testing.assert_array_equal(p.cut, q.cut)
    np.testing.assert_array_equal(p.labels, q.labels)
    assert set(np.unique(p.labels)) == set(labels.tolist())
    # every seed group keeps its label (no blob around one seed only)
    np.testing.assert_array_equal(p.labels[seeds], labels)
    if k == 2:  # two labels = the min cut between label 0 and label 10
        r = lexicographic_min_cut(nv, de, order, seeds[labels == 0], seeds[labels == 10])
        np.testing.assert_array_equal(r.cut, p.cut)
        # and the matrix route: sources = label-10 cells, sinks = label 0 (+ outside)
        np.testing.assert_array_equal(
            p.cut, _matrix_route(tets, dual, order, seeds[labels == 10], seeds[labels == 0]))


# ------------------------------------------------------------ properties
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_lmc_invariant_under_edge_and_vertex_relabelling(seed):
    _, _, dual, order = delaunay_cloud(1500, 1, "cube")
    rng = np.random.default_rng(seed)
    nv, de = dual.n_dual_vertices, dual.dual_edges
    m = de.shape[0]
    sources = rng.choice(nv, size=int(rng.integers(1, 4)), replace=False)
    rest = np.setdiff1d(np.arange(nv), sources)
    sinks = rng.choice(rest, size=int(rng.integers(1, 4)), replace=False)
    base = lexicographic_min_cut(nv, de, order, sources, sinks)
    pe = rng.permutation(m)          # new edge i = old edge pe[i]
    pv = rng.permutation(nv)         # old vertex x -> new vertex pv[x]
    inv_e = np.empty(m, np.int64)
    inv_e[pe] = np.arange(m)
    new_edges = pv[de[pe]]
    flip = rng.random(m) < 0.5
    new_edges[flip] = new_edges[flip][:, ::-1]
    got = lexicographic_min_cut(nv, new_edges, inv_e[order], pv[sources], pv[sinks])
    np.testing.assert_array_equal(got.cut, base.cut[pe])
    np.testing.assert_array_equal(got.side[pv], base.side)
    again = lexicographic_min_cut(nv, de, order, sources, sinks)  # determinism
    np.testing.assert_array_equal(again.cut, base.cut)
    np.testing.assert_array_equal(again.side, base.side)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 5))
def test_partition_labels_are_the_components_of_the_graph_minus_the_cut(seed, k):
    n, edges, order, rng = random_small_graph(seed, max_edges=30)
    k = min(k, n)
    seeds = rng.choice(n, size=k, replace=False)
    labels = rng.permutation(k)
    p = lexicographic_partition(n, edges, order, seeds, labels)
    np.testing.assert_array_equal(p.labels, labels_after_cut(n, edges, p.cut, seeds, labels))
    lu, lv = p.labels[edges[:, 0]], p.labels[edges[:, 1]]
    np.testing.assert_array_equal(p.cut, (lu != lv) & (lu >= 0) & (lv >= 0))
    # the cut is minimal: putting back any cut edge joins two labels
    assert ((lu[p.cut] >= 0) & (lv[p.cut] >= 0)).all()


# ------------------------------------------------- the forest route (reuse)
@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 5))
def test_partition_on_forest_equals_the_greedy_pass(seed, k):
    # small multigraphs with loops and parallel edges, often disconnected
    n, edges, order, rng = random_small_graph(seed, max_edges=20)
    k = min(k, n)
    seeds = rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False)
    labels = rng.integers(0, k, seeds.size)
    forest = maximum_spanning_forest(n, edges, order)
    p = lexicographic_partition(n, edges, order, seeds, labels)
    q = partition_on_forest(forest, seeds, labels)
    np.testing.assert_array_equal(q.labels, p.labels)
    np.testing.assert_array_equal(q.cut, p.cut)
    assert q.n_cut == p.n_cut
    assert forest.tree.shape[0] == n - _n_components(n, edges)


def _n_components(n, edges):
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    g = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    return connected_components(g, directed=False)[0]


@pytest.mark.parametrize("n_points,cloud_seed,kind", CLOUDS)
def test_one_forest_serves_many_seedings_of_a_delaunay_dual(n_points, cloud_seed, kind):
    _, tets, dual, order = delaunay_cloud(n_points, cloud_seed, kind)
    nv, de = dual.n_dual_vertices, dual.dual_edges
    forest = maximum_spanning_forest(nv, de, order)
    assert forest.tree.shape[0] == nv - 1  # the completed dual graph is connected
    rng = np.random.default_rng(cloud_seed)
    for k in (2, 3, 5):
        seeds = np.r_[rng.choice(dual.n_tets, size=2 * k, replace=False), dual.infinite]
        labels = np.r_[np.repeat(np.arange(k), 2), 0]
        p = lexicographic_partition(nv, de, order, seeds, labels)
        q = partition_on_forest(forest, seeds, labels)
        np.testing.assert_array_equal(q.labels, p.labels)
        np.testing.assert_array_equal(q.cut, p.cut)


def test_partition_on_forest_bad_input():
    forest = maximum_spanning_forest(4, EDGES, [0, 1, 2])
    with pytest.raises(InvalidInputError, match="`forest` must come from maximum_spanning_forest"):
        partition_on_forest((4, EDGES), [0], [1])
    with pytest.raises(SeedError, match=r"vertex 0 is seeded with two labels"):
        partition_on_forest(forest, [0, 0], [0, 1])
    with pytest.raises(InvalidInputError, match=r"`order` is not a permutation"):
        maximum_spanning_forest(4, EDGES, [0, 0, 1])


# ------------------------------------------------------------- bad input
EDGES = np.array([[0, 1], [1, 2], [2, 3]])


@pytest.mark.parametrize("kwargs,match", [
    (dict(edges=[[0, 1, 2]]), r"`edges` must have shape \(m, 2\)"),
    (dict(edges=[[0, 1], [1, 9]], order=[0, 1]), r"`edges` has index 9, out of range"),
    (dict(edges=[[0, -1], [1, 2]], order=[0, 1]), r"`edges` has a negative index"),
    (dict(edges=[[0.5, 1], [1, 2]], order=[0, 1]), r"`edges` must hold integer indices"),
    (dict(order=[0, 0, 1]), r"`order` is not a permutation of range\(3\)"),
    (dict(order=[0, 1]), r"`order` must rank all 3 simplices"),
    (dict(n_vertices=2.5), r"`n_vertices` must be an integer"),
    (dict(n_vertices=0), r"`n_vertices` must be at least 1"),
    (dict(sources=[[0]]), r"`sources` must be 1-dimensional"),
    (dict(sinks=[7]), r"`sinks` has index 7, out of range"),
])
def test_lmc_invalid_input(kwargs, match):
    args = dict(n_vertices=4, edges=EDGES, order=[0, 1, 2], sources=[0], sinks=[3])
    args.update(kwargs)
    with pytest.raises(InvalidInputError, match=match):
        lexicographic_min_cut(**args)


@pytest.mark.parametrize("kwargs,match", [
    (dict(sources=[0, 2], sinks=[3, 2]), r"vertex 2 is both a source and a sink"),
    (dict(sources=[]), r"`sources` is empty"),
    (dict(sinks=np.zeros(0, int)), r"`sinks` is empty"),
])
def test_lmc_seed_errors(kwargs, match):
    args = dict(n_vertices=4, edges=EDGES, order=[0, 1, 2], sources=[0], sinks=[3])
    args.update(kwargs)
    with pytest.raises(SeedError, match=match):
        lexicographic_min_cut(**args)


@pytest.mark.parametrize("impl", [lexicographic_partition, spanning_forest_labelling])
@pytest.mark.parametrize("seeds,labels,err,match", [
    ([0, 1, 0], [0, 1, 1], SeedError, r"vertex 0 is seeded with two labels \(0 and 1\)"),
    ([], [], SeedError, r"`seeds` is empty"),
    ([0, 1], [0, 1, 2], InvalidInputError, r"`labels` \(shape \(3,\)\) must have one label"),
    ([0, 1], [0, -1], InvalidInputError, r"`labels` has a negative index"),
    ([0, 4], [0, 1], InvalidInputError, r"`seeds` has index 4, out of range"),
])
def test_partition_bad_seeds(impl, seeds, labels, err, match):
    with pytest.raises(err, match=match):
        impl(4, EDGES, [0, 1, 2], seeds, labels)


def test_errors_are_value_errors():
    with pytest.raises(ValueError):
        lexicographic_min_cut(4, EDGES, [0, 1, 2], [0], [0])


def test_same_seed_twice_with_one_label_is_fine():
    p = lexicographic_partition(4, EDGES, [0, 1, 2], [0, 0, 3], [5, 5, 6])
    assert p.labels.tolist() == [5, 6, 6, 6] and p.cut.tolist() == [True, False, False]
