"""Lexicographic min cut (the paper's Algorithm 5) and its k-label generalisation.

A graph here is ``n_vertices`` and an ``(m, 2)`` int64 array of edges; it may
be a multigraph (parallel edges are distinct edges, told apart by index) and
may have self-loops (never cut). Edges carry a total order given as
``order``, the indices of the edges from smallest to largest (what
``np.argsort`` of a key returns). An edge set C1 is lexicographically smaller
than C2 when the largest edge of the symmetric difference C1 Δ C2 lies in C2
(equivalently: minimal for the weights ``2**rank``).

In the point-cloud pipeline the graph is the dual graph of a Delaunay
tetrahedralisation completed by an infinite vertex (one dual vertex per
tetrahedron, one dual edge per triangle), and the lex-minimal separating edge
set is the lex-minimal 2-chain homologous to ∂τ1 in M ∖ {τ1, τ2}
(shared/DESIGN.md §2 Alg 5, §4 Fact 1).

Four entry points, three implementations:

- :func:`lexicographic_min_cut` — Alg 5 exactly: union-find over the edges in
  decreasing order, the sources pre-merged and the sinks pre-merged; an edge
  is cut iff it joins the source and the sink components, otherwise its ends
  are united.
- :func:`lexicographic_partition` — the same greedy pass with k seed labels:
  an edge is cut iff it joins two components that carry different labels.
- :func:`maximum_spanning_forest` then :func:`partition_on_forest` — the
  same partition for many seedings of one graph: the seed-free Kruskal pass
  is done once, each seeding reruns the greedy pass on the forest only.
- :func:`spanning_forest_labelling` — the Fact-1 route, an independent
  implementation (SciPy's minimum spanning tree + connected components) used
  to test the other two: Kruskal for the decreasing order with a virtual root
  joined to every seed by edges heavier than all others, the root removed,
  every vertex labelled by the seed of its subtree.

References
----------
D. Cohen-Steiner, A. Lieutier, J. Vuillamy, *Lexicographic optimal homologous
chains and applications to point cloud triangulations*, SoCG 2020, Alg. 5.
"""

import dataclasses

import numba
import numpy as np

from .._errors import InvalidInputError, SeedError
from ._unionfind import (MAX_TAG, load_block, packed_find, packed_link, packed_root_code,
                         packed_tag, packed_tags_of_all)
from ._validation import as_array, as_index_array, as_order, as_vertex_count

__all__ = ["MinCut", "Partition", "lexicographic_min_cut", "lexicographic_partition",
           "spanning_forest_labelling", "SpanningForest", "maximum_spanning_forest",
           "partition_on_forest"]


@dataclasses.dataclass(frozen=True)
class MinCut:
    """Result of :func:`lexicographic_min_cut`.

    Attributes
    ----------
    cut : (m,) bool
        The lex-minimal set of edges whose removal separates every source
        from every sink.
    side : (n,) int8
        ``0`` for vertices on the source side, ``1`` on the sink side (the
        components of the graph minus the cut that contain a source, resp. a
        sink), ``-1`` for vertices connected to neither.
    n_cut : int
        ``cut.sum()``.
    """

    cut: np.ndarray
    side: np.ndarray
    n_cut: int


@dataclasses.dataclass(frozen=True)
class Partition:
    """Result of :func:`lexicographic_partition` and :func:`spanning_forest_labelling`.

    Attributes
    ----------
    labels : (n,) int64
        The seed label of the component of every vertex in the graph minus
        the cut; ``-1`` for vertices connected to no seed.
    cut : (m,) bool
        The lex-minimal set of edges whose removal leaves no path between two
        seeds of different labels; exactly the edges whose two ends carry
        different labels.
    n_cut : int
        ``cut.sum()``.
    """

    labels: np.ndarray
    cut: np.ndarray
    n_cut: int


# --------------------------------------------------------------------------
# validation


def _validate_graph(n_vertices, edges, order):
    n = as_vertex_count(n_vertices, "n_vertices")
    e = as_array(edges, "edges")
    if e.ndim != 2 or e.shape[1] != 2:
        raise InvalidInputError(f"`edges` must have shape (m, 2), got shape {e.shape}")
    e = as_index_array(e, "edges", ndim=2, width=2, upper=n, keep_int32=True)
    o = as_order(order, e.shape[0], "order")
    return n, e, o


def _seed_array(value, name, n):
    arr = as_array(value, name)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.size == 0:
        raise SeedError(f"`{name}` is empty: at least one seed vertex is needed")
    return as_index_array(arr, name, ndim=1, upper=n)


def _validate_labelled_seeds(seeds, labels, n):
    """Unique seed vertices with dense labels 0..k-1 and the original label values."""
    s = _seed_array(seeds, "seeds", n)
    lab = as_array(labels, "labels")
    if lab.ndim == 0:
        lab = np.full(s.shape, lab)
    lab = as_index_array(lab, "labels", ndim=1)
    if lab.shape != s.shape:
        raise InvalidInputError(
            f"`labels` (shape {lab.shape}) must have one label per seed, "
            f"like `seeds` (shape {s.shape})")
    key = np.lexsort((lab, s))
    s, lab = s[key], lab[key]
    same_vertex = s[1:] == s[:-1]
    clash = np.flatnonzero(same_vertex & (lab[1:] != lab[:-1]))
    if clash.size:
        i = clash[0]
        raise SeedError(
            f"vertex {int(s[i])} is seeded with two labels ({int(lab[i])} and "
            f"{int(lab[i + 1])})")
    keep = np.r_[True, ~same_vertex]
    s, lab = s[keep], lab[keep]
    values, dense = np.unique(lab, return_inverse=True)
    if values.size > MAX_TAG:
        raise InvalidInputError(f"`labels` has {values.size} distinct values; at most {MAX_TAG}")
    by_label = np.argsort(dense, kind="stable")  # the kernel merges runs of one label
    return s[by_label], dense[by_label].astype(np.int64), values


# --------------------------------------------------------------------------
# the greedy kernel (Alg 5 with k labels)

_BLOCK = 512
_NO_RECORD = np.empty(0, dtype=np.int64)


@numba.njit(cache=True, nogil=True)
def _greedy_cut_kernel(parent, edges, order, seed_v, seed_l, lab, cut, merged):
    """Union-find pass in decreasing order; fills ``cut`` and ``lab`` (per vertex).

    ``parent`` (n,) int32 comes in all -1 (packed singletons; allocated by
    the caller with NumPy, which gets transparent huge pages, numba's
    allocator does not). ``seed_l`` are dense labels 0..k-1 (k <= MAX_TAG), runs
    of one label contiguous. ``lab`` (n,) leaves
    holding the label of every vertex's component (-1 for none). If
    ``merged`` is not empty (size m), the edges that united two components
    are written to it, largest first (the maximum spanning forest when there
    are no seeds). Returns the numbers of cut and of merged edges.

    Packed union-find (one int32 array, the label lives in the root's code).
    The edges are handled in blocks: first the block's edge ids and
    endpoints are gathered and the endpoints' first two ancestors touched —
    independent loads, so many cache misses are in flight at once — then the
    block's finds and unions run on warm lines.
    """
    for i in range(seed_v.shape[0]):  # distinct seeds, still singletons
        parent[seed_v[i]] = packed_root_code(seed_l[i], 0)
    # pre-merge the seeds of each label
    for i in range(1, seed_v.shape[0]):
        if seed_l[i] == seed_l[i - 1]:
            ra = packed_find(parent, seed_v[i - 1])
            rb = packed_find(parent, seed_v[i])
            if ra != rb:
                packed_link(parent, ra, rb, seed_l[i])
    m = order.shape[0]
    bu = np.empty(_BLOCK, dtype=np.int32)
    bv = np.empty(_BLOCK, dtype=np.int32)
    pu = np.empty(_BLOCK, dtype=np.int32)
    pv = np.empty(_BLOCK, dtype=np.int32)
    be = np.empty(_BLOCK, dtype=np.int64)
    n_cut = 0
    n_merged = 0
    record = merged.shape[0] > 0
    hi = m  # ranks hi-1 down to lo
    while hi > 0:
        lo = max(hi - _BLOCK, 0)
        cnt = hi - lo
        load_block(order, hi, cnt, edges, parent, be, bu, bv, pu, pv)
        for j in range(cnt):
            ru = packed_find(parent, bu[j])
            rv = packed_find(parent, bv[j])
            if ru == rv:
                continue
            lu = packed_tag(parent, ru)
            lv = packed_tag(parent, rv)
            if lu >= 0 and lv >= 0:
                # seeds of one label are pre-merged: two labelled roots differ
                cut[be[j]] = True
                n_cut += 1
            else:
                packed_link(parent, ru, rv, lu if lu >= 0 else lv)
                if record:
                    merged[n_merged] = be[j]
                n_merged += 1
        hi = lo
    packed_tags_of_all(parent, lab)
    return n_cut, n_merged


# --------------------------------------------------------------------------
# public entry points


def lexicographic_min_cut(n_vertices, edges, order, sources, sinks):
    """Lexicographic minimal cut separating sources from sinks (Alg 5).

    Parameters
    ----------
    n_vertices : int
        Vertices are ``0 .. n_vertices-1``.
    edges : (m, 2) int64
        Edge endpoints; parallel edges and self-loops are allowed.
    order : (m,) int64
        Permutation of ``range(m)``: the edges from smallest to largest.
    sources, sinks : int or (s,) int64
        Seed vertices of each side (several allowed; each side is merged
        before the pass). They must be disjoint.

    Returns
    -------
    MinCut
        ``cut`` (m,) bool, ``side`` (n,) int8 (0 source, 1 sink, -1 neither)
        and ``n_cut``.

    Raises
    ------
    InvalidInputError
        Bad shapes or dtypes, indices out of range, ``order`` not a
        permutation.
    SeedError
        ``sources`` or ``sinks`` empty, or a vertex in both.

    Notes
    -----
    The edges are visited from the largest to the smallest; an edge is cut iff
    it joins the source component and the sink component, otherwise its two
    components are united. The family of edge sets that connect no source to
    a sink is closed under subsets, so this greedy choice is the lexicographic
    optimum (shared/DESIGN.md §4 Fact 1). On the dual graph of a
    (d+1)-pseudomanifold the cut is the lex-minimal d-chain homologous to
    ∂(sources) in the complex without the seed cells. One gather of the edges
    in decreasing order and one union-find pass: O(m α(n)) after the order.

    References
    ----------
    Cohen-Steiner, Lieutier, Vuillamy, SoCG 2020, Algorithm 5.

    Examples
    --------
    >>> import numpy as np
    >>> edges = np.array([[0, 1], [1, 2], [0, 2], [2, 3]])
    >>> r = lexicographic_min_cut(4, edges, [3, 0, 2, 1], sources=[0], sinks=[3])
    >>> r.cut.tolist(), r.side.tolist()
    ([False, False, False, True], [0, 0, 0, 1])
    """
    n, e, o = _validate_graph(n_vertices, edges, order)
    src = np.unique(_seed_array(sources, "sources", n))
    snk = np.unique(_seed_array(sinks, "sinks", n))
    both = np.intersect1d(src, snk)
    if both.size:
        raise SeedError(
            f"vertex {int(both[0])} is both a source and a sink "
            f"({both.size} vertex/vertices in both)")
    seed_v = np.concatenate([src, snk])
    seed_l = np.concatenate([np.zeros(src.size, np.int64), np.ones(snk.size, np.int64)])
    side = np.full(n, -1, dtype=np.int8)
    cut = np.zeros(e.shape[0], dtype=bool)
    n_cut, _ = _greedy_cut_kernel(np.full(n, -1, np.int32), e, o, seed_v, seed_l, side, cut,
                                  _NO_RECORD)
    return MinCut(cut, side, int(n_cut))


def lexicographic_partition(n_vertices, edges, order, seeds, labels):
    """Lexicographic minimal cut between k groups of labelled seeds.

    Parameters
    ----------
    n_vertices : int
    edges : (m, 2) int64 or int32
        Parallel edges and self-loops allowed.
    order : (m,) int64
        The edges from smallest to largest.
    seeds : (s,) int64
        Seed vertices (a vertex may be listed twice with the same label).
    labels : (s,) int64 or int
        Non-negative label of each seed; seeds with equal labels form one
        group.

    Returns
    -------
    Partition
        ``labels`` (n,) int64 (the given label values, -1 where no seed is
        reached), ``cut`` (m,) bool, ``n_cut``.

    Raises
    ------
    InvalidInputError
        Bad shapes, negative labels, out-of-range indices, bad ``order``.
    SeedError
        No seeds, or a vertex seeded with two different labels.

    Notes
    -----
    Greedy in decreasing order: an edge is cut iff it joins two components
    carrying different labels, otherwise the components are united (the
    label, if any, passes to the union). This is the lex-minimal edge set
    leaving no path between differently labelled seeds (DESIGN §4 Fact 1);
    with two labels it is :func:`lexicographic_min_cut`.

    Examples
    --------
    >>> import numpy as np
    >>> edges = np.array([[0, 1], [1, 2], [2, 3], [3, 4]])
    >>> p = lexicographic_partition(5, edges, [0, 1, 2, 3], seeds=[0, 2, 4], labels=[7, 8, 9])
    >>> p.labels.tolist(), p.cut.tolist()
    ([7, 8, 8, 9, 9], [True, False, True, False])
    """
    n, e, o = _validate_graph(n_vertices, edges, order)
    seed_v, dense, values = _validate_labelled_seeds(seeds, labels, n)
    lab = np.full(n, -1, dtype=np.int32)
    cut = np.zeros(e.shape[0], dtype=bool)
    n_cut, _ = _greedy_cut_kernel(np.full(n, -1, np.int32), e, o, seed_v, dense, lab, cut,
                                  _NO_RECORD)
    return Partition(_label_values(lab, values), cut, int(n_cut))


@numba.njit(cache=True, nogil=True)
def _cut_between_labels(edges, lab, cut):
    """``cut[e]`` iff the ends of e carry two different labels (>= 0); returns the count."""
    n_cut = 0
    for e in range(edges.shape[0]):
        a, b = lab[edges[e, 0]], lab[edges[e, 1]]
        c = a != b and a >= 0 and b >= 0
        cut[e] = c
        n_cut += c
    return n_cut


def _label_values(lab, values):
    if np.array_equal(values, np.arange(values.size)):  # dense already (0, 1 in the pipeline)
        return lab.astype(np.int64)
    out = np.full(lab.shape[0], -1, dtype=np.int64)
    hit = lab >= 0
    out[hit] = values[lab[hit]]
    return out


@dataclasses.dataclass(frozen=True)
class SpanningForest:
    """The maximum spanning forest of an ordered graph, kept to re-cut it fast.

    Built by :func:`maximum_spanning_forest`; its seed-free Kruskal pass is
    shared by every later :func:`partition_on_forest`.

    Attributes
    ----------
    n_vertices : int
    edges : (m, 2) int64 or int32
        The whole graph (referenced, not copied).
    tree : (k, 2) int32
        Endpoints of the forest edges, smallest first.
    """

    n_vertices: int
    edges: np.ndarray
    tree: np.ndarray


def maximum_spanning_forest(n_vertices, edges, order):
    """Kruskal's maximum spanning forest for a total order on the edges.

    Parameters
    ----------
    n_vertices : int
    edges : (m, 2) int64 or int32
        Parallel edges and self-loops allowed.
    order : (m,) int64
        The edges from smallest to largest.

    Returns
    -------
    SpanningForest
        Reused by :func:`partition_on_forest` for any number of seedings.
    """
    n, e, o = _validate_graph(n_vertices, edges, order)
    merged = np.empty(max(e.shape[0], 1), dtype=np.int64)
    _, k = _greedy_cut_kernel(np.full(n, -1, np.int32), e, o, np.empty(0, np.int64),
                              np.empty(0, np.int64), np.empty(n, np.int32),
                              np.empty(0, np.bool_), merged)
    tree = e[merged[:k][::-1]].astype(np.int32)
    return SpanningForest(n, e, tree)


def partition_on_forest(forest, seeds, labels):
    """:func:`lexicographic_partition` of a graph through its maximum spanning forest.

    The same result, element for element, at a fraction of the cost once the
    forest is known: the greedy pass runs on the k <= n - 1 forest edges
    (read in sequence), then an edge is cut iff its two ends carry different
    labels.

    Parameters
    ----------
    forest : SpanningForest
        From :func:`maximum_spanning_forest`.
    seeds, labels
        As in :func:`lexicographic_partition`.

    Returns
    -------
    Partition

    Notes
    -----
    Why the forest suffices: when the greedy pass of the whole graph meets a
    non-forest edge, its ends are already joined by larger forest edges, each
    of them either united (same component) or cut (between two components of
    different labels, the seeds of a label being pre-merged). So the ends are
    in one component, or in two with different labels: a non-forest edge
    never unites anything, and it is cut exactly when its ends' final labels
    differ. Forest edges are cut by the same rule.
    """
    if not isinstance(forest, SpanningForest):
        raise InvalidInputError(
            f"`forest` must come from maximum_spanning_forest, got {type(forest).__name__}")
    n, e = forest.n_vertices, forest.edges
    seed_v, dense, values = _validate_labelled_seeds(seeds, labels, n)
    lab = np.full(n, -1, dtype=np.int32)
    k = forest.tree.shape[0]
    _greedy_cut_kernel(np.full(n, -1, np.int32), forest.tree, np.arange(k), seed_v, dense, lab,
                       np.zeros(k, dtype=np.bool_), _NO_RECORD)
    cut = np.empty(e.shape[0], dtype=np.bool_)
    n_cut = _cut_between_labels(e, lab, cut)
    return Partition(_label_values(lab, values), cut, int(n_cut))


def spanning_forest_labelling(n_vertices, edges, order, seeds, labels):
    """The k-label lexicographic cut through a maximum spanning forest (Fact 1).

    Same parameters, result and errors as :func:`lexicographic_partition`;
    a second, independent implementation (SciPy's ``minimum_spanning_tree``
    and ``connected_components``), meant for tests and cross-checks rather
    than speed.

    Notes
    -----
    Weights are the ranks in ``order``; a virtual root is joined to every
    seed by an edge heavier than all others and a maximum spanning tree is
    taken (it is unique: distinct weights, and the root edges form a star
    that Kruskal takes first). Removing the root leaves one subtree per seed;
    every vertex gets the label of its subtree's seed — every seed's subtree,
    not only the first one's — and the cut is the set of edges whose two
    ends carry different labels. Of parallel edges only the largest can be a
    tree edge; self-loops never are.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

    n, e, o = _validate_graph(n_vertices, edges, order)
    seed_v, dense, values = _validate_labelled_seeds(seeds, labels, n)
    m = e.shape[0]
    rank = np.empty(m, dtype=np.int64)
    rank[o] = np.arange(m)
    u = np.minimum(e[:, 0], e[:, 1])
    v = np.maximum(e[:, 0], e[:, 1])
    proper = u != v
    u, v, r = u[proper], v[proper], rank[proper]
    # among parallel edges keep the largest (the only possible tree edge)
    k = np.lexsort((-r, v, u))
    u, v, r = u[k], v[k], r[k]
    first = np.r_[True, (u[1:] != u[:-1]) | (v[1:] != v[:-1])][:u.size]
    u, v, r = u[first], v[first], r[first]
    # minimum spanning tree of weights decreasing in rank: 2 .. m+1; root edges 1
    w = (m + 1 - r).astype(np.float64)
    root = n
    rows = np.concatenate([u, np.full(seed_v.size, root)])
    cols = np.concatenate([v, seed_v])
    wts = np.concatenate([w, np.ones(seed_v.size)])
    graph = coo_matrix((wts, (rows, cols)), shape=(n + 1, n + 1)).tocsr()
    tree = minimum_spanning_tree(graph).tocoo()
    real = (tree.row != root) & (tree.col != root)
    forest = coo_matrix((np.ones(int(real.sum())), (tree.row[real], tree.col[real])),
                        shape=(n, n))
    _, comp = connected_components(forest, directed=False)
    comp_label = np.full(comp.max() + 1, -1, dtype=np.int64)
    comp_label[comp[seed_v]] = values[dense]
    lab = comp_label[comp]
    lu, lv = lab[e[:, 0]], lab[e[:, 1]]
    cut = (lu != lv) & (lu >= 0) & (lv >= 0)
    return Partition(lab, cut, int(cut.sum()))
