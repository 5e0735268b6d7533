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

import numpy as np

from .. import _engine
from .._errors import InvalidInputError, NotACycleError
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
    # index ranges, the permutation and repeated vertices: checked by the
    # engine as it reads them (same messages)
    de = as_index_array(de, "dual_edges", ndim=2, width=2, upper=n, keep_int32=True,
                        check_range=False)
    tri = as_index_array(tri, "triangles", ndim=2, width=3, upper=2**31 - 1, keep_int32=True,
                         check_range=False)
    o = as_order(order, tri.shape[0], "order", check_permutation=False)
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

    Also exact for a complex with cavities (closed surfaces of its triangles that
    bound no set of its tetrahedra): the chains on the co-tree with that boundary
    then differ by those surfaces, and the least of them is returned.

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

    Runs in the C++ engine (``engine/include/lexfilter/cotree.hpp``, the GIL
    released); int32 or int64 arrays are read in place. Edge ids are only
    needed on N (about half the triangles) and come from one counting sort
    of their edges by the smaller vertex. The exact fallback takes the same
    steps as :func:`~lexfilter.core.reduce_boundary_matrix` and
    :func:`~lexfilter.core.find_chain_with_boundary` on the core (rows: its
    edges, columns: its triangles by index). The consistency of
    `dual_edges` with `triangles` (and that they form a 3-ball) is trusted,
    not checked.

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
    max_steps = -1 if _max_peel_steps is None else max(0, int(_max_peel_steps))
    chain, info = _engine.cotree_filling(n, de, tri, o, cy, max_steps)
    if return_info:
        return chain, CotreeInfo(*(int(x) for x in info[:5]), bool(info[5]))
    return chain
