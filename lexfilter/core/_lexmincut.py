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

Four entry points, three implementations (the first three entries run in
the C++ engine, ``engine/include/lexfilter/lexmincut.hpp``, with the GIL
released; int32 or int64 edges and orders are read in place, and the engine
checks every index and the permutation as it reads them):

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

import numpy as np

from .. import _engine
from .._errors import InvalidInputError, SeedError
from ._validation import as_array, as_index_array, as_order, as_vertex_count

__all__ = ["MinCut", "Partition", "lexicographic_min_cut", "lexicographic_partition",
           "spanning_forest_labelling", "SpanningForest", "maximum_spanning_forest",
           "partition_on_forest"]

#: Most distinct seed labels a partition takes (the engine packs a label
#: with the union-find rank in one int32).
MAX_TAG = _engine.MAX_LABEL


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


def _validate_graph(n_vertices, edges, order, *, check_indices=True):
    """``(n, edges, order)`` converted; int32 arrays are kept as they are.

    With ``check_indices=False`` the index ranges and the permutation are
    left to the engine, which checks them during its pass (same messages,
    one read of the arrays instead of three).
    """
    n = as_vertex_count(n_vertices, "n_vertices")
    e = as_array(edges, "edges")
    if e.ndim != 2 or e.shape[1] != 2:
        raise InvalidInputError(f"`edges` must have shape (m, 2), got shape {e.shape}")
    e = as_index_array(e, "edges", ndim=2, width=2, upper=n, keep_int32=True,
                       check_range=check_indices)
    o = as_order(order, e.shape[0], "order", check_permutation=check_indices)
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
    return s.astype(np.int32), dense.astype(np.int32), values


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
    n, e, o = _validate_graph(n_vertices, edges, order, check_indices=False)
    src = np.unique(_seed_array(sources, "sources", n))
    snk = np.unique(_seed_array(sinks, "sinks", n))
    both = np.intersect1d(src, snk)
    if both.size:
        raise SeedError(
            f"vertex {int(both[0])} is both a source and a sink "
            f"({both.size} vertex/vertices in both)")
    seed_v = np.concatenate([src, snk]).astype(np.int32)
    seed_l = np.concatenate([np.zeros(src.size, np.int32), np.ones(snk.size, np.int32)])
    side, cut, n_cut = _engine.lexicographic_partition(n, e, o, seed_v, seed_l, np.dtype(np.int8))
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
    n, e, o = _validate_graph(n_vertices, edges, order, check_indices=False)
    seed_v, dense, values = _validate_labelled_seeds(seeds, labels, n)
    lab, cut, n_cut = _engine.lexicographic_partition(n, e, o, seed_v, dense,
                                                      _labels_dtype(values))
    return Partition(_label_values(lab, values), cut, int(n_cut))


def _labels_dtype(values):
    """int64 when the engine's dense labels 0..k-1 are the values (0, 1 in the pipeline)."""
    return np.dtype(np.int64 if np.array_equal(values, np.arange(values.size)) else np.int32)


def _label_values(lab, values):
    if lab.dtype == np.int64:  # dense already
        return lab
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
    n, e, o = _validate_graph(n_vertices, edges, order, check_indices=False)
    return SpanningForest(n, e, _engine.maximum_spanning_forest(n, e, o))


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
    lab, cut, n_cut = _engine.partition_on_forest(n, forest.tree, e, seed_v, dense,
                                                  _labels_dtype(values))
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
