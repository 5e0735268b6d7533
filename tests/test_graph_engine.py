"""The engine's graph passes (lexmincut.hpp, cotree.hpp) against the NumPy/SciPy references.

Arbitrary random multigraphs — parallel edges, self-loops, often
disconnected, a few to a few thousand edges (past the engine's prefetch
pipeline of 64 ranks) — with int32 and int64 edges and orders: the cut and
labels equal those of ``spanning_forest_labelling`` (SciPy's spanning tree),
the forest equals a plain Kruskal. The co-tree filling equals Alg 4 + 3 on
random Delaunay complexes, with peeling stopped at random points so that the
exact fallback finishes the job. Bad input handed straight to the engine
raises the Python API's errors (no crash, no out-of-bounds access).
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _lexhelpers import boundary_edges, delaunay_cloud, random_loop
from lexfilter import _engine
from lexfilter._errors import InvalidInputError, SeedError
from lexfilter.core import (cotree_filling, lexicographic_min_cut, lexicographic_minimal_filling,
                            lexicographic_partition, maximum_spanning_forest,
                            partition_on_forest, spanning_forest_labelling)

DTYPES = [(np.int32, np.int32), (np.int32, np.int64), (np.int64, np.int32),
          (np.int64, np.int64)]


def random_multigraph(seed):
    """(n, edges, order, rng): loops, parallel edges, isolated parts; m up to 3000."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 400))
    m = int(rng.choice([int(rng.integers(0, 20)), int(rng.integers(20, 3000))]))
    # a few clusters joined by few edges: disconnected graphs are common
    k = int(rng.integers(1, 6))
    cluster = rng.integers(0, k, n)
    u = rng.integers(0, n, m)
    same = rng.random(m) < 0.9
    members = [np.flatnonzero(cluster == c) for c in range(k)]
    v = np.array([rng.choice(members[cluster[a]]) if s else rng.integers(0, n)
                  for a, s in zip(u, same)], dtype=np.int64).reshape(m)
    edges = np.c_[u, v].astype(np.int64).reshape(m, 2)
    if m >= 4:
        edges[rng.integers(0, m, 3)] = edges[0][::-1]  # parallel edges
        loops = rng.integers(0, m, 2)
        edges[loops, 1] = edges[loops, 0]  # self-loops
    return n, edges, rng.permutation(m).astype(np.int64), rng


def random_seeds(n, rng, k):
    s = rng.choice(n, size=int(rng.integers(1, min(n, 3 * k) + 1)), replace=False)
    return s, rng.choice(rng.choice(100, size=k, replace=False), size=s.size)


def kruskal_forest(n, edges, order):
    """Plain Kruskal for the decreasing order: forest edge ids, largest first."""
    parent = list(range(n))

    def root(x):
        while parent[x] != x:
            x = parent[x]
        return x

    picked = []
    for e in order[::-1].tolist():
        a, b = root(int(edges[e, 0])), root(int(edges[e, 1]))
        if a != b:
            parent[a] = b
            picked.append(e)
    return np.array(picked, dtype=np.int64)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 6), dtypes=st.sampled_from(DTYPES))
def test_partition_equals_the_spanning_forest_reference(seed, k, dtypes):
    n, edges, order, rng = random_multigraph(seed)
    seeds, labels = random_seeds(n, rng, k)
    e, o = edges.astype(dtypes[0]), order.astype(dtypes[1])
    want = spanning_forest_labelling(n, edges, order, seeds, labels)
    got = lexicographic_partition(n, e, o, seeds, labels)
    np.testing.assert_array_equal(got.labels, want.labels)
    np.testing.assert_array_equal(got.cut, want.cut)
    assert got.n_cut == want.n_cut and got.labels.dtype == np.int64
    forest = maximum_spanning_forest(n, e, o)
    np.testing.assert_array_equal(forest.tree, edges[kruskal_forest(n, edges, order)[::-1]])
    assert forest.tree.dtype == np.int32
    again = partition_on_forest(forest, seeds, labels)
    np.testing.assert_array_equal(again.labels, want.labels)
    np.testing.assert_array_equal(again.cut, want.cut)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), dtypes=st.sampled_from(DTYPES))
def test_min_cut_equals_the_two_label_reference(seed, dtypes):
    n, edges, order, rng = random_multigraph(seed)
    if n < 2:
        n, edges = 2, edges % 2
    verts = rng.permutation(n)
    n_src = int(rng.integers(1, n))
    sources, sinks = verts[:n_src], verts[n_src:n_src + int(rng.integers(1, n - n_src + 1))]
    want = spanning_forest_labelling(n, edges, order, np.r_[sources, sinks],
                                     np.r_[np.zeros(sources.size, int), np.ones(sinks.size, int)])
    got = lexicographic_min_cut(n, edges.astype(dtypes[0]), order.astype(dtypes[1]), sources,
                                sinks)
    np.testing.assert_array_equal(got.cut, want.cut)
    np.testing.assert_array_equal(got.side, want.labels)
    assert got.side.dtype == np.int8
    assert not got.cut[edges[:, 0] == edges[:, 1]].any()  # self-loops never cut


@pytest.mark.parametrize("dtypes", DTYPES)
def test_delaunay_dual_in_both_index_types(dtypes):
    _, _, dual, order = delaunay_cloud(2000, 3, "sphere")
    de = dual.dual_edges.astype(dtypes[0])
    o = order.astype(dtypes[1])
    seeds = np.r_[np.arange(0, dual.n_tets, 97), dual.infinite]
    labels = np.r_[np.arange(seeds.size - 1) % 4, 4]
    want = spanning_forest_labelling(dual.n_dual_vertices, dual.dual_edges, order, seeds, labels)
    got = lexicographic_partition(dual.n_dual_vertices, de, o, seeds, labels)
    np.testing.assert_array_equal(got.cut, want.cut)
    np.testing.assert_array_equal(got.labels, want.labels)


# ----------------------------------------------------------------- co-tree
@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), dtypes=st.sampled_from(DTYPES),
       stop=st.sampled_from([None, 0, 0.1, 0.5, 0.9, 0.999]))
def test_cotree_equals_alg_4_3_with_and_without_the_fallback(seed, dtypes, stop):
    _, _, dual, order = delaunay_cloud(1200, 11, "cube")
    rng = np.random.default_rng(seed)
    if seed % 2:
        cycle = random_loop(dual.triangles, rng)
    else:
        sel = rng.random(dual.triangles.shape[0]) < rng.choice([0.003, 0.03, 0.3])
        cycle = boundary_edges(dual.triangles[sel])
    f = dual.triangles.shape[0]
    n_cotree = f - (dual.n_dual_vertices - 1)
    steps = None if stop is None else int(stop * n_cotree)
    chain, info = cotree_filling(dual.n_dual_vertices, dual.dual_edges.astype(dtypes[0]),
                                 dual.triangles.astype(dtypes[0]), order.astype(dtypes[1]),
                                 cycle, return_info=True, _max_peel_steps=steps)
    np.testing.assert_array_equal(chain, lexicographic_minimal_filling(dual.triangles, order,
                                                                       cycle))
    assert info.n_cotree == n_cotree
    assert info.fallback == (steps is not None and steps < n_cotree)
    assert info.n_peeled == (n_cotree if steps is None else steps)


def test_cotree_mixed_index_types_agree():
    _, _, dual, order = delaunay_cloud(1200, 11, "cube")
    cycle = random_loop(dual.triangles, np.random.default_rng(3))
    a = cotree_filling(dual.n_dual_vertices, dual.dual_edges, dual.triangles.astype(np.int64),
                       order, cycle)
    b = cotree_filling(dual.n_dual_vertices, dual.dual_edges.astype(np.int64), dual.triangles,
                       order.astype(np.int32), cycle)
    np.testing.assert_array_equal(a, b)
    assert a.any()


# ------------------------------------------------- the engine on bad input
E = np.array([[0, 1], [1, 2], [2, 3]], dtype=np.int32)
S, L = np.array([0, 3], np.int32), np.array([0, 1], np.int32)


@pytest.mark.parametrize("itype", [np.int32, np.int64])
@pytest.mark.parametrize("edges,order,match", [
    ([[0, 1], [1, 9], [2, 3]], [0, 1, 2], r"`edges` has index 9, out of range for size 4"),
    ([[0, 1], [-1, 2], [2, 3]], [0, 1, 2], r"`edges` has a negative index \(-1\)"),
    (E, [0, 1, 3], r"`order` has index 3, out of range for size 3"),
    (E, [0, -2, 1], r"`order` has a negative index \(-2\)"),
    (E, [0, 1, 1], r"`order` is not a permutation of range\(3\): index 2 is missing"),
    (E, [2, 2, 2], r"`order` is not a permutation of range\(3\): index 0 is missing"),
    (E, [0, 1], r"`order` must rank all 3 simplices, got length 2"),
])
@pytest.mark.parametrize("threads", ["1", "2"])
def test_engine_rejects_bad_graphs(itype, edges, order, match, threads, monkeypatch):
    monkeypatch.setenv("LEXFILTER_THREADS", threads)  # one pass or gather + union-find
    e, o = np.array(edges, dtype=itype), np.array(order, dtype=itype)
    with pytest.raises(InvalidInputError, match=match):
        _engine.lexicographic_partition(4, e, o, S, L, np.dtype(np.int64))
    with pytest.raises(InvalidInputError, match=match):
        _engine.maximum_spanning_forest(4, e, o)
    with pytest.raises(InvalidInputError, match=match):
        _engine.maximum_spanning_forest_mask(4, e, o)


def big_random_graph(seed, m=45000):
    """A graph of m edges: more than the two-thread pass's ring of 4 x 8192 edges."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 30000))
    edges = rng.integers(0, n, (m, 2)).astype(np.int32)
    edges[rng.integers(0, m, 50)] = edges[0]  # parallel edges
    loops = rng.integers(0, m, 50)
    edges[loops, 1] = edges[loops, 0]  # self-loops
    return n, edges, rng.permutation(m).astype(np.int64), rng


@pytest.mark.parametrize("seed", range(3))
def test_two_thread_pass_is_bit_identical(seed, monkeypatch):
    n, edges, order, rng = big_random_graph(seed)
    seeds = rng.choice(n, size=min(n, 12), replace=False).astype(np.int32)
    labels = rng.integers(0, 4, seeds.size).astype(np.int32)
    out = {}
    for threads in ("1", "2"):
        monkeypatch.setenv("LEXFILTER_THREADS", threads)
        out[threads] = (
            _engine.lexicographic_partition(n, edges, order, seeds, labels, np.dtype(np.int64)),
            _engine.maximum_spanning_forest(n, edges, order),
            _engine.maximum_spanning_forest_mask(n, edges, order))
    (lab1, cut1, k1), tree1, mask1 = out["1"]
    (lab2, cut2, k2), tree2, mask2 = out["2"]
    assert k1 == k2 and cut1.sum() == k1
    np.testing.assert_array_equal(lab1, lab2)
    np.testing.assert_array_equal(cut1, cut2)
    np.testing.assert_array_equal(tree1, tree2)
    np.testing.assert_array_equal(mask1, mask2)
    ref = spanning_forest_labelling(n, edges, order, seeds, labels)
    np.testing.assert_array_equal(cut2, ref.cut)


@pytest.mark.parametrize("threads", ["1", "2"])
@pytest.mark.parametrize("bad,match", [
    ("edge", r"`edges` has index 99999, out of range"),
    ("rank", r"`order` has index 45000, out of range for size 45000"),
    ("repeat", r"`order` is not a permutation of range\(45000\): index 7 is missing"),
])
def test_engine_rejects_bad_big_graphs(bad, match, threads, monkeypatch):
    # the bad entry is met late in the pass, after the ring of blocks wrapped
    monkeypatch.setenv("LEXFILTER_THREADS", threads)
    n, edges, order, _ = big_random_graph(7)
    n = 30000
    if bad == "edge":
        edges[order[5], 1] = 99999
    elif bad == "rank":
        order[5] = 45000
    else:
        order[order == 7] = order[3 if order[3] != 7 else 4]
    with pytest.raises(InvalidInputError, match=match):
        _engine.lexicographic_partition(n, edges, order, S, L, np.dtype(np.int64))
    with pytest.raises(InvalidInputError, match=match):
        _engine.maximum_spanning_forest_mask(n, edges, order)


def test_public_api_reports_the_engine_checks():
    with pytest.raises(InvalidInputError, match=r"`order` is not a permutation of range\(3\)"):
        lexicographic_min_cut(4, E, np.array([1, 1, 0], np.int32), [0], [3])
    with pytest.raises(InvalidInputError, match=r"`edges` has index 7, out of range for size 4"):
        maximum_spanning_forest(4, np.array([[0, 7], [1, 2]]), [1, 0])


@pytest.mark.parametrize("seeds,labels,err,match", [
    ([0, 4], [0, 1], InvalidInputError, r"`seeds` has index 4, out of range for size 4"),
    ([0, -1], [0, 1], InvalidInputError, r"`seeds` has a negative index"),
    ([0, 1], [0, -3], InvalidInputError, r"`labels` has a negative index"),
    ([0, 1], [0], InvalidInputError, r"must have one label per seed"),
    ([0, 0], [0, 1], SeedError, r"vertex 0 is seeded with two labels \(0 and 1\)"),
])
def test_engine_rejects_bad_seeds(seeds, labels, err, match):
    s, lab = np.array(seeds, np.int32), np.array(labels, np.int32)
    with pytest.raises(err, match=match):
        _engine.lexicographic_partition(4, E, np.arange(3), s, lab, np.dtype(np.int64))
    tree = _engine.maximum_spanning_forest(4, E, np.arange(3))
    with pytest.raises(err, match=match):
        _engine.partition_on_forest(4, tree, E, s, lab, np.dtype(np.int64))


def test_engine_rejects_a_forest_out_of_range():
    tree = np.array([[0, 1], [1, 5]], np.int32)
    with pytest.raises(InvalidInputError, match="tree edge out of range"):
        _engine.partition_on_forest(4, tree, E, S, L, np.dtype(np.int64))


def test_engine_rejects_wrong_dtypes_and_layouts():
    with pytest.raises(InvalidInputError, match="C-contiguous int32 or int64"):
        _engine.maximum_spanning_forest(4, E.astype(np.float64), np.arange(3))
    with pytest.raises(InvalidInputError, match="C-contiguous int32 or int64"):
        _engine.maximum_spanning_forest(4, np.asfortranarray(np.c_[E, E][:, ::2]), np.arange(3))
    with pytest.raises(InvalidInputError, match="must be at least 1"):
        _engine.maximum_spanning_forest(0, E, np.arange(3))


TRI = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
DUAL = np.array([[0, 1]] * 4)
CYC = np.array([[0, 1], [1, 2], [0, 2]])


@pytest.mark.parametrize("kwargs,match", [
    (dict(triangles=-TRI), r"`triangles` has a negative index"),
    (dict(triangles=TRI + 2**31), r"`triangles` has index .*, out of range"),
    (dict(dual_edges=DUAL * 3), r"`dual_edges` has index 3, out of range for size 2"),
    (dict(order=np.array([3, 3, 1, 0])), r"`order` is not a permutation of range\(4\)"),
    (dict(order=np.array([0, 1, 2, 4])), r"`order` has index 4, out of range for size 4"),
    (dict(cycle_edges=-CYC), r"`cycle_edges` has a negative index"),
    (dict(triangles=np.array([[0, 1, 1]] + TRI[1:].tolist())), r"repeats a vertex"),
])
def test_engine_cotree_rejects_bad_input(kwargs, match):
    args = dict(n_dual_vertices=2, dual_edges=DUAL, triangles=TRI, order=np.arange(4),
                cycle_edges=CYC, max_peel_steps=-1)
    args.update(kwargs)
    with pytest.raises(InvalidInputError, match=match):
        _engine.cotree_filling(**args)


def test_engine_cotree_huge_cycle_vertex_is_no_edge():
    from lexfilter._errors import NotABoundaryError
    with pytest.raises(NotABoundaryError, match=r"not edges of any triangle \(first: \[0, "):
        _engine.cotree_filling(2, DUAL, TRI, np.arange(4),
                               np.array([[0, 2**40], [1, 2**40], [0, 1]]), -1)
