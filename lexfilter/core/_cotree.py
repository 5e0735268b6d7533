"""Lexicographic minimal filling of a 1-cycle in a triangulated 3-ball by the co-tree.

The open-patch problem of the paper (§6.3, Alg 4 + Alg 3 on the Delaunay
2-skeleton) in O(F α(F)) after the order, by shared/DESIGN.md §4 Fact 2:

Let the 3-ball D be given through its dual graph — one dual vertex per
tetrahedron plus a single outside vertex, one dual edge per triangle — and
let T* be the maximum spanning tree of that graph for the decreasing order
of the triangles, N the triangles not in T*. Then ∂ restricted to chains on
N is a bijection onto the 1-cycles of D, and the lex-minimal 2-chain Γ with
∂Γ = A is the unique chain on N with boundary A. It is found by *peeling*:
an edge lying in exactly one remaining N-triangle fixes that triangle's
coefficient (the current value of A on the edge); add its boundary to A if
the coefficient is 1, remove it, repeat.

References
----------
D. Cohen-Steiner, A. Lieutier, J. Vuillamy, *Lexicographic optimal homologous
chains and applications to point cloud triangulations*, SoCG 2020.
"""

import dataclasses

import numba
import numpy as np

from .._errors import InvalidInputError, NotABoundaryError, NotACycleError
from ._unionfind import load_block, packed_find, packed_link
from ._kernels import sort3
from ._validation import as_array, as_index_array, as_order, as_vertex_count

__all__ = ["CotreeInfo", "cotree_filling"]


@dataclasses.dataclass(frozen=True)
class CotreeInfo:
    """What :func:`cotree_filling` did (returned with ``return_info=True``).

    Attributes
    ----------
    n_edges : int
        Distinct edges of the co-tree triangles N (in a 3-ball: all edges).
    n_tree : int
        Triangles in the maximum spanning tree T* of the dual graph.
    n_cotree : int
        Triangles not in T* (the set N); ``n_edges - n_vertices + 1`` for a
        3-ball.
    n_peeled : int
        N-triangles decided by peeling.
    n_core : int
        N-triangles left when peeling stalled (a non-collapsible core, or
        the ``_max_peel_steps`` limit), decided by the exact reduction.
    fallback : bool
        Whether the exact Z/2 reduction (Alg 4) ran on the core.
    """

    n_edges: int
    n_tree: int
    n_cotree: int
    n_peeled: int
    n_core: int
    fallback: bool


# --------------------------------------------------------------------------
# kernels




def _edge_ids(tri, rows, n_points, cyc):
    """Edge ids of ``tri[rows]``: ``(eid (k, 3) int32, n_edges, cycle_ids (r,) int64)``.

    The big work arrays are allocated here by NumPy, which asks Linux for
    transparent huge pages (numba's allocator does not): fewer TLB misses in
    the random accesses of :func:`_edge_ids_kernel`.
    """
    k, r = rows.shape[0], cyc.shape[0]
    rank = np.full(n_points, -1, dtype=np.int32)
    start = np.zeros(n_points + 1, dtype=np.int64)
    entry = np.empty(3 * k + r, dtype=np.int64)
    eid = np.empty((k, 3), dtype=np.int32)
    mark = np.full(n_points, -1, dtype=np.int32)
    idof = np.empty(n_points, dtype=np.int32)
    cycle_ids = np.full(r, -1, dtype=np.int64)
    n_edges = _edge_ids_kernel(tri, rows, cyc, rank, start, entry, eid.reshape(-1), mark,
                               idof, cycle_ids)
    return eid, int(n_edges), cycle_ids


@numba.njit(cache=True, nogil=True)
def _edge_ids_kernel(tri, rows, cyc, rank, start, entry, eid, mark, idof, cycle_ids):
    """Edge ids of the triangles ``tri[rows]`` (slot k: (a,b), (a,c), (b,c) of the rank-sorted row).

    Vertices are renumbered by their first appearance in `tri`, in the same
    pass that counts the slots per lower vertex: triangles listed
    tetrahedron by tetrahedron come in small spatially coherent runs, and
    the renumbering carries that locality over to the edge ids, which makes
    the peeling about 1.7x faster on a randomly ordered cloud. Then one
    counting sort of the 3f slots (plus the r cycle edges) by their lower
    vertex, and one pass per bucket that numbers the distinct upper vertices.

    Fills ``eid`` (3k,) int32 (slot 3t+j of row t) and ``cycle_ids`` (r,)
    (left -1 for a pair that is no edge of these triangles); returns the
    number of edges. ``rank``, ``mark`` come in as -1, ``start`` as 0 (all
    of length >= n_points). Rows must not repeat a vertex (see
    :func:`_first_bad_triangle`).
    """
    f = rows.shape[0]
    r = cyc.shape[0]
    n_points = rank.shape[0]
    nr = 0
    for t in range(f):
        a = tri[rows[t], 0]
        b = tri[rows[t], 1]
        c = tri[rows[t], 2]
        if rank[a] < 0:
            rank[a] = nr
            nr += 1
        if rank[b] < 0:
            rank[b] = nr
            nr += 1
        if rank[c] < 0:
            rank[c] = nr
            nr += 1
        a, b, c = sort3(rank[a], rank[b], rank[c])
        start[a + 1] += 2
        start[b + 1] += 1
    # cycle edges between two triangle vertices join the buckets; others are
    # no triangle edge (cycle_ids stays -1)
    cyc_ok = np.zeros(r, dtype=np.bool_)
    for j in range(r):
        u = cyc[j, 0]
        v = cyc[j, 1]
        if u < n_points and v < n_points and rank[u] >= 0 and rank[v] >= 0:
            cyc_ok[j] = True
            start[min(rank[u], rank[v]) + 1] += 1
    for v in range(nr):
        start[v + 1] += start[v]
    pos = start[:nr].copy()
    # entry = (upper vertex << 32) | slot; triangles' slots first, then cycle edges
    for t in range(f):
        i = rows[t]
        a, b, c = sort3(rank[tri[i, 0]], rank[tri[i, 1]], rank[tri[i, 2]])
        s = 3 * t
        p = pos[a]
        entry[p] = (np.int64(b) << 32) | s
        entry[p + 1] = (np.int64(c) << 32) | (s + 1)
        pos[a] = p + 2
        p = pos[b]
        entry[p] = (np.int64(c) << 32) | (s + 2)
        pos[b] = p + 1
    for j in range(r):
        if cyc_ok[j]:
            a = rank[cyc[j, 0]]
            b = rank[cyc[j, 1]]
            if a > b:
                a, b = b, a
            p = pos[a]
            entry[p] = (np.int64(b) << 32) | (3 * f + j)
            pos[a] = p + 1
    low32 = np.int64(0xFFFFFFFF)
    n_edges = 0
    for a in range(nr):
        for p in range(start[a], start[a + 1]):
            x = entry[p]
            hi = x >> 32
            s = x & low32
            if s < 3 * f:
                if mark[hi] != a:
                    mark[hi] = a
                    idof[hi] = n_edges
                    n_edges += 1
                eid[s] = idof[hi]
            elif mark[hi] == a:
                cycle_ids[s - 3 * f] = idof[hi]
    return n_edges


@numba.njit(cache=True)
def _first_bad_triangle(tri):
    """Index of the first triangle with a repeated vertex, or -1."""
    for t in range(tri.shape[0]):
        a = tri[t, 0]
        b = tri[t, 1]
        c = tri[t, 2]
        if a == b or b == c or a == c:
            return t
    return -1


_BLOCK = 512


@numba.njit(cache=True, nogil=True)
def _cotree_kernel(parent, edges, order, cotree):
    """Maximum spanning tree for the decreasing order; ``cotree[e]`` = e not in it.

    ``parent`` (n,) int32 comes in all -1 (packed singletons), ``cotree``
    all True. Returns the number of tree edges. Same blocked, packed
    union-find as the lexicographic min cut.
    """
    m = order.shape[0]
    bu = np.empty(_BLOCK, dtype=np.int32)
    bv = np.empty(_BLOCK, dtype=np.int32)
    pu = np.empty(_BLOCK, dtype=np.int32)
    pv = np.empty(_BLOCK, dtype=np.int32)
    be = np.empty(_BLOCK, dtype=np.int64)
    n_tree = 0
    hi = m
    while hi > 0:
        lo = max(hi - _BLOCK, 0)
        cnt = hi - lo
        load_block(order, hi, cnt, edges, parent, be, bu, bv, pu, pv)
        for j in range(cnt):
            ru = packed_find(parent, bu[j])
            rv = packed_find(parent, bv[j])
            if ru != rv:
                packed_link(parent, ru, rv, -1)
                cotree[be[j]] = False
                n_tree += 1
        hi = lo
    return n_tree


def _peel(eid, alive, n_edges, cyc, max_steps):
    """Allocate the peeling state with NumPy (huge pages) and run :func:`_peel_kernel`."""
    state = np.zeros((n_edges, 2), dtype=np.int32)
    stack = np.empty(n_edges, dtype=np.int32)
    chain = np.zeros(eid.shape[0], dtype=bool)
    steps = _peel_kernel(eid, alive, cyc, max_steps, state, stack, chain)
    return chain, int(steps)


@numba.njit(cache=True, nogil=True)
def _peel_kernel(eid, alive, cyc, max_steps, state, stack, chain):
    """Peel the triangles flagged in ``alive``; returns (chain, n_peeled).

    Per edge, in one (E, 2) int32 row (one cache line per visit): the number
    of alive triangles on it and the current cycle bit, packed as
    ``2 * count + bit``, and the XOR of the alive triangles' ids — so a free
    edge (count 1) names its triangle without adjacency lists. ``cyc`` (per
    edge, uint8) comes in as the cycle and leaves as the part of it not
    explained by the peeled triangles; ``alive`` is cleared for every peeled
    triangle. ``state`` (E, 2) int32 comes in zero; ``stack`` (E,) int32 is
    scratch; ``chain`` (k,) bool comes in False. Returns the number peeled.
    """
    f = eid.shape[0]
    n_edges = state.shape[0]
    for e in range(n_edges):
        state[e, 0] = cyc[e]
    for t in range(f):
        if alive[t]:
            for k in range(3):
                e = eid[t, k]
                state[e, 0] += 2
                state[e, 1] ^= t
    sp = 0  # an edge is pushed at most once: stack of size E suffices
    for e in range(n_edges):
        if (state[e, 0] >> 1) == 1:
            stack[sp] = e
            sp += 1
    steps = 0
    while sp > 0 and steps < max_steps:
        sp -= 1
        e = stack[sp]
        if (state[e, 0] >> 1) != 1:
            continue
        t = state[e, 1]
        steps += 1
        c = state[e, 0] & 1
        if c:
            chain[t] = True
        alive[t] = False
        for k in range(3):
            e2 = eid[t, k]
            w = state[e2, 0] - 2
            w ^= c
            state[e2, 0] = w
            state[e2, 1] ^= t
            if (w >> 1) == 1:
                stack[sp] = e2
                sp += 1
    for e in range(n_edges):
        cyc[e] = state[e, 0] & 1
    return steps


@numba.njit(cache=True, nogil=True)
def _scatter_cycle(cycle_ids, n_edges):
    cyc = np.zeros(n_edges, dtype=np.uint8)
    dup = -1
    for j in range(cycle_ids.shape[0]):
        e = cycle_ids[j]
        if cyc[e]:
            dup = j
        cyc[e] = 1
    return cyc, dup


# --------------------------------------------------------------------------
# validation


def _validate(n_dual_vertices, dual_edges, triangles, order, cycle_edges):
    n = as_vertex_count(n_dual_vertices, "n_dual_vertices")
    de = as_array(dual_edges, "dual_edges")
    if de.ndim != 2 or de.shape[1] != 2:
        raise InvalidInputError(f"`dual_edges` must have shape (f, 2), got shape {de.shape}")
    tri = as_array(triangles, "triangles")
    if tri.ndim != 2 or tri.shape[1] != 3:
        raise InvalidInputError(f"`triangles` must have shape (f, 3), got shape {tri.shape}")
    if tri.shape[0] != de.shape[0]:
        raise InvalidInputError(
            f"`triangles` (shape {tri.shape}) and `dual_edges` (shape {de.shape}) must "
            f"have one row per triangle")
    if tri.shape[0] == 0:
        raise InvalidInputError("`triangles` is empty")
    if tri.shape[0] >= 2**31 // 3:
        raise InvalidInputError(f"{tri.shape[0]} triangles exceed the int32 index range")
    de = as_index_array(de, "dual_edges", ndim=2, width=2, upper=n, keep_int32=True)
    tri = as_index_array(tri, "triangles", ndim=2, width=3, upper=2**31 - 1, keep_int32=True)
    o = as_order(order, tri.shape[0], "order")
    cy = as_array(cycle_edges, "cycle_edges")
    if cy.size == 0:
        cy = np.zeros((0, 2), dtype=np.int64)
    if cy.ndim != 2 or cy.shape[1] != 2:
        raise InvalidInputError(
            f"`cycle_edges` must have shape (r, 2) (vertex pairs), got shape {cy.shape}")
    # vertex ids beyond the int32 range cannot be on a triangle; bounding them
    # also keeps the pair codes below from overflowing int64
    cy = as_index_array(cy, "cycle_edges", ndim=2, width=2, upper=2**31 - 1)
    cy = np.sort(cy, axis=1)
    loops = np.flatnonzero(cy[:, 0] == cy[:, 1])
    if loops.size:
        raise InvalidInputError(
            f"`cycle_edges` row {int(loops[0])} {cy[loops[0]].tolist()} is not an edge "
            f"(repeated vertex)")
    if cy.shape[0]:
        code = cy[:, 0] * (int(cy[:, 1].max()) + 1) + cy[:, 1]
        srt = np.argsort(code, kind="stable")
        dup = np.flatnonzero(code[srt][1:] == code[srt][:-1])
        if dup.size:
            i, j = sorted((int(srt[dup[0]]), int(srt[dup[0] + 1])))
            raise InvalidInputError(
                f"`cycle_edges` lists the edge {cy[i].tolist()} twice (rows {i} and {j}); "
                f"over Z/2 it would cancel")
        vert, deg = np.unique(cy.ravel(), return_counts=True)  # not bincount: ids may be huge
        odd = vert[deg & 1 == 1]
        deg = dict(zip(vert.tolist(), deg.tolist()))
        if odd.size:
            raise NotACycleError(
                f"`cycle_edges` is not a cycle: {odd.size} vertex/vertices have odd degree "
                f"(first: vertex {int(odd[0])}, degree {int(deg[odd[0]])}); every vertex "
                f"of a 1-cycle must have even degree")
    return n, de, tri, o, cy


# --------------------------------------------------------------------------
# public entry point


def cotree_filling(n_dual_vertices, dual_edges, triangles, order, cycle_edges, *,
                   return_info=False, _max_peel_steps=None):
    """Lex-minimal 2-chain with boundary `cycle_edges` in a triangulated 3-ball.

    Parameters
    ----------
    n_dual_vertices : int
        Tetrahedra plus one outside vertex (``DualGraph.n_dual_vertices``).
    dual_edges : (f, 2) int64 or int32
        The two dual vertices (tetrahedra, or the outside vertex) on either
        side of each triangle (``DualGraph.dual_edges``; parallel edges
        allowed).
    triangles : (f, 3) int64 or int32
        Vertex indices of the triangles, row ``e`` dual to ``dual_edges[e]``;
        these are *all* the triangles of the ball.
    order : (f,) int64
        Indices of the triangles from smallest to largest (e.g.
        :func:`lexfilter.geometry.triangle_order`).
    cycle_edges : (r, 2) int64
        The 1-cycle as vertex pairs, each edge once, in any order and
        orientation. May be empty (the filling is then empty).
    return_info : bool, default False
        Also return a :class:`CotreeInfo`.

    Returns
    -------
    chain : (f,) bool
        Mask over `triangles` of the lexicographically minimal 2-chain Γ
        with ∂Γ = the cycle.
    info : CotreeInfo
        Only when ``return_info=True``: ``(chain, info)``.

    Raises
    ------
    InvalidInputError
        Bad shapes or dtypes, out-of-range indices, a triangle with a
        repeated vertex, ``order`` not a permutation, a cycle edge that is a
        loop or is listed twice.
    NotACycleError
        Some vertex of the cycle has odd degree, or (for a complex that is
        not a 3-ball) the cycle does not bound.
    NotABoundaryError
        A cycle edge is not an edge of any triangle.

    Notes
    -----
    Fact 2 of shared/DESIGN.md §4: T* is the maximum spanning tree of the
    dual graph for the decreasing order (union-find: an edge joining two
    components is a tree edge); on N = triangles ∖ T* the boundary map is a
    bijection onto the 1-cycles of the ball (χ = 1 gives |N| = E − V + 1;
    a 2-cycle is ∂ of a set of tetrahedra and its dual cut meets T*), and a
    greedy argument in decreasing order shows the lex-minimal filling avoids
    T*. So Γ is the unique chain on N with boundary A, found by peeling free
    edges (an edge in exactly one remaining N-triangle). If peeling stalls
    with triangles left, the exact Z/2 reduction (Alg 4 on the boundary
    matrix restricted to those triangles, where the chain is still unique)
    finishes the job; ``info.fallback`` says so.

    Edge ids are only needed on N (about half the triangles) and come from
    one counting sort of their edges by the smaller vertex. The consistency of `dual_edges` with `triangles` (and
    that they form a 3-ball) is trusted, not checked.

    Complexity: O(f + n_points) for the edges, one union-find pass, one
    peeling pass; no sort beyond the given order.

    References
    ----------
    Cohen-Steiner, Lieutier, Vuillamy, SoCG 2020, Algorithms 3 and 4 (the
    exact route this replaces).

    Examples
    --------
    A single tetrahedron (dual vertex 0) and the outside (dual vertex 1),
    triangles ranked by index. The cycle 0-1-2 bounds triangle 0 alone or
    the three others; those contain the largest triangle, so triangle 0
    wins.

    >>> import numpy as np
    >>> tri = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    >>> dual = np.array([[0, 1]] * 4)
    >>> cotree_filling(2, dual, tri, [0, 1, 2, 3], [[0, 1], [1, 2], [0, 2]]).tolist()
    [True, False, False, False]
    """
    n, de, tri, o, cy = _validate(n_dual_vertices, dual_edges, triangles, order, cycle_edges)
    f = tri.shape[0]
    n_points = int(tri.max()) + 1
    bad = _first_bad_triangle(tri)
    if bad >= 0:
        raise InvalidInputError(
            f"`triangles` is not simplicial: triangle {bad} {tri[bad].tolist()} repeats a vertex")
    cotree = np.ones(f, dtype=bool)
    n_tree = int(_cotree_kernel(np.full(n, -1, dtype=np.int32), de, o, cotree))
    # only the co-tree triangles N carry the chain: number the edges of those
    # (in a 3-ball every edge lies on some N-triangle, or cycles through it
    # could not bound on N)
    rows = np.flatnonzero(cotree)
    n_cotree = rows.size
    eid, n_edges, cycle_ids = _edge_ids(tri, rows, n_points, cy)
    missing = np.flatnonzero(cycle_ids < 0)
    if missing.size:
        _, _, all_ids = _edge_ids(tri, np.arange(f), n_points, cy[missing])
        absent = missing[all_ids < 0]
        if absent.size:
            raise NotABoundaryError(
                f"`cycle_edges` has {absent.size} edge(s) that are not edges of any triangle "
                f"(first: {cy[absent[0]].tolist()}, row {int(absent[0])}); the cycle cannot "
                f"bound in this complex")
        raise NotACycleError(
            f"`cycle_edges` does not bound: {missing.size} of its edges lie only on "
            f"triangles of the spanning tree (first: {cy[missing[0]].tolist()}); the "
            f"complex is not a 3-ball")
    cyc, _ = _scatter_cycle(cycle_ids, n_edges)
    alive = np.ones(n_cotree, dtype=bool)
    max_steps = n_cotree if _max_peel_steps is None else int(_max_peel_steps)
    chain_n, n_peeled = _peel(eid, alive, n_edges, cyc, max_steps)
    n_peeled = int(n_peeled)
    n_core = n_cotree - n_peeled
    if n_core:
        _fill_core(eid, alive, cyc, chain_n)
    else:
        left = int(np.count_nonzero(cyc))
        if left:
            raise NotACycleError(
                f"`cycle_edges` does not bound: after filling, {left} edge(s) of the cycle "
                f"are left over (is the complex a 3-ball, and the input a cycle?)")
    chain = np.zeros(f, dtype=bool)
    chain[rows[chain_n]] = True
    if return_info:
        return chain, CotreeInfo(int(n_edges), n_tree, n_cotree, n_peeled, n_core, n_core > 0)
    return chain


def _fill_core(eid, alive, cyc, chain):
    """Exact finish on the triangles left by peeling (Alg 4; the chain is unique there)."""
    from ._reduction import find_chain_with_boundary, reduce_boundary_matrix
    from ._z2 import boundary_from_facets

    core = np.flatnonzero(alive)
    core_eid = eid[core].astype(np.int64)
    rows, local = np.unique(core_eid, return_inverse=True)
    outside = np.count_nonzero(cyc) - np.count_nonzero(cyc[rows])
    if outside:
        raise NotACycleError(
            f"`cycle_edges` does not bound: {outside} edge(s) of the cycle are left over "
            f"outside the unpeeled core (is the complex a 3-ball, and the input a cycle?)")
    red = reduce_boundary_matrix(boundary_from_facets(local.reshape(-1, 3), rows.size),
                                 track_v=True)
    try:
        gamma = find_chain_with_boundary(cyc[rows].astype(bool), red)
    except NotABoundaryError:
        raise NotACycleError(
            f"`cycle_edges` does not bound: the {int(np.count_nonzero(cyc[rows]))} cycle "
            f"edge(s) left on the unpeeled core of {core.size} triangles bound no chain "
            f"there (is the complex a 3-ball, and the input a cycle?)") from None
    chain[core[gamma]] = True
