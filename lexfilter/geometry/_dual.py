"""The Delaunay complex completed to a 3-sphere, seen through its dual graph.

Dual vertices are the finite tetrahedra ``0 .. t-1`` plus one infinite vertex
``t`` standing for everything outside the convex hull. Dual edges are the
triangles: an interior triangle joins its two tetrahedra, a hull triangle
joins its tetrahedron to ``t``. A tetrahedron with two or three hull faces
therefore has parallel dual edges to ``t`` — the graph is a multigraph and
every consumer must treat edges by index, never by endpoint pair.
"""

import dataclasses

import numba
import numpy as np

from .._errors import InvalidInputError
from ..core._kernels import in_threads, sort3

__all__ = ["DualGraph", "delaunay_dual_graph"]


@dataclasses.dataclass(frozen=True)
class DualGraph:
    """Triangles of a tetrahedralised 3-ball and their dual edges.

    Attributes
    ----------
    triangles : (f, 3) int32
        Vertex indices, each row sorted ascending.
    dual_edges : (f, 2) int32
        ``dual_edges[e] = (u, v)`` with ``u < v``: the two tetrahedra on
        either side of triangle ``e``; ``v == n_tets`` (the infinite vertex)
        for a hull triangle.
    opposite : (f, 2) int32
        The vertex of tetrahedron ``u`` (resp. ``v``) not on the triangle;
        ``-1`` for the infinite side.

    The three arrays are int32 (half the memory and memory traffic of the
    13 triangles per point that every later stage reads) unless a
    tetrahedron or vertex index does not fit, then int64. Triangle indices
    (orders, masks) are int64 everywhere.
    n_tets : int
        Number of finite tetrahedra; the infinite dual vertex is ``n_tets``.
    """

    triangles: np.ndarray
    dual_edges: np.ndarray
    opposite: np.ndarray
    n_tets: int

    @property
    def n_dual_vertices(self):
        return self.n_tets + 1

    @property
    def infinite(self):
        return self.n_tets


@numba.njit(cache=True, nogil=True)
def _faces_per_tet(lo, hi, nbrs, count):
    """Faces each tetrahedron lists: those towards a larger neighbour or the hull."""
    for i in range(lo, hi):
        c = 0
        for k in range(4):
            j = nbrs[i, k]
            if j < 0 or j > i:
                c += 1
        count[i] = c


@numba.njit(cache=True, nogil=True)
def _dual_kernel(lo, hi, tets, nbrs, start, check, tri, edges, opp, bad):
    """Fill the triangles of tetrahedra lo..hi-1, those of i from row ``start[i]``
    (rows independent: see in_threads).

    With ``check``, the vertex of neighbour j opposite i is found where j
    lists i back, and ``bad[i]`` is set when it does not. Without (trusted
    neighbours), it is the sum of j's vertices minus the triangle's: one
    row of j read instead of two, about half the time.
    """
    t = tets.shape[0]
    for i in range(lo, hi):
        f = start[i]
        total = tets[i, 0] + tets[i, 1] + tets[i, 2] + tets[i, 3]
        for k in range(4):
            j = nbrs[i, k]
            if not (j < 0 or j > i):
                continue
            a, b, c = sort3(tets[i, (k + 1) & 3], tets[i, (k + 2) & 3], tets[i, (k + 3) & 3])
            tri[f, 0], tri[f, 1], tri[f, 2] = a, b, c
            edges[f, 0] = i
            opp[f, 0] = tets[i, k]
            if j < 0:
                edges[f, 1] = t
                opp[f, 1] = -1
            elif check:
                edges[f, 1] = j
                back = -1
                for m in range(4):
                    if nbrs[j, m] == i:
                        back = m
                if back < 0:
                    bad[i] = True
                    back = 0
                opp[f, 1] = tets[j, back]
            else:
                edges[f, 1] = j
                opp[f, 1] = (tets[j, 0] + tets[j, 1] + tets[j, 2] + tets[j, 3]
                             - (total - tets[i, k]))
            f += 1


@numba.njit(cache=True, inline="always")
def face_triangle(nbrs, start, x, k):
    """Row in ``dual.triangles`` of face ``k`` of tetrahedron ``x``, with ``start``
    from :func:`triangle_offsets` (a face is listed by the smaller of its two
    tetrahedra, or by its only one on the hull)."""
    y = nbrs[x, k]
    owner, kk = x, k
    if 0 <= y < x:  # listed by the smaller neighbour, at its face towards x
        owner = y
        for m in range(4):
            if nbrs[y, m] == x:
                kk = m
    e = start[owner]
    for m in range(kk):
        j = nbrs[owner, m]
        if j < 0 or j > owner:
            e += 1
    return e


def triangle_offsets(neighbors):
    """(t + 1,) int64: the row of the first dual triangle each tetrahedron lists
    (the layout of :func:`delaunay_dual_graph`; the last entry is the count)."""
    nbrs = np.ascontiguousarray(neighbors, dtype=np.int64)
    count = np.empty(nbrs.shape[0], dtype=np.int64)
    in_threads(_faces_per_tet, nbrs.shape[0], nbrs, count)
    start = np.zeros(nbrs.shape[0] + 1, dtype=np.int64)
    np.cumsum(count, out=start[1:])
    return start


def delaunay_dual_graph(tetrahedra, neighbors, *, check=True):
    """Triangles and dual edges of a tetrahedralisation completed by one vertex at infinity.

    Parameters
    ----------
    tetrahedra : (t, 4) int64
    neighbors : (t, 4) int64
        ``neighbors[i, k]`` opposite vertex ``k`` of tetrahedron ``i``, ``-1``
        across the hull (the convention of :class:`Tetrahedralization`).
    check : bool, default True
        Check that every neighbour lists the tetrahedron back. ``False`` for
        neighbours known to be symmetric (from :func:`delaunay_3d`, as the
        pipelines do): faster, and asymmetric input then gives a wrong graph.

    Returns
    -------
    DualGraph
        Triangles listed tetrahedron by tetrahedron, face ``k`` of ``i``
        kept when ``i`` is the smaller tetrahedron or the face is on the hull.
    """
    tets = np.ascontiguousarray(tetrahedra, dtype=np.int64)
    nbrs = np.ascontiguousarray(neighbors, dtype=np.int64)
    if tets.ndim != 2 or tets.shape[1] != 4 or nbrs.shape != tets.shape:
        raise InvalidInputError(
            f"`tetrahedra` and `neighbors` must both have shape (t, 4), got "
            f"{tets.shape} and {nbrs.shape}")
    if nbrs.size and (nbrs.min() < -1 or nbrs.max() >= tets.shape[0]):
        raise InvalidInputError("`neighbors` has an index out of range [-1, t)")
    start = triangle_offsets(nbrs)
    f = int(start[-1])
    small = tets.shape[0] < 2**31 - 1 and (tets.size == 0 or int(tets.max()) < 2**31 - 1)
    index = np.int32 if small else np.int64
    tri = np.empty((f, 3), dtype=index)
    edges = np.empty((f, 2), dtype=index)
    opp = np.empty((f, 2), dtype=index)
    bad = np.zeros(tets.shape[0], dtype=np.bool_)
    in_threads(_dual_kernel, tets.shape[0], tets, nbrs, start, bool(check), tri, edges, opp, bad)
    if bad.any():
        raise InvalidInputError(
            f"`neighbors` is not symmetric: tetrahedron {int(np.argmax(bad))} lists a neighbour "
            f"that does not list it back")
    return DualGraph(tri, edges, opp, tets.shape[0])


def engine_dual_graph(tetrahedra, neighbors):
    """:func:`delaunay_dual_graph` computed by the C++ engine (engine/src/dual.cpp).

    Same layout and arrays (int32), for trusted symmetric neighbours of at
    most 2**31 - 2 tetrahedra (the pipelines' own triangulations); tests
    check it equals :func:`delaunay_dual_graph` array for array.
    """
    from .. import _engine

    tri, edges, opp, n_tets = _engine.dual_graph(tetrahedra, neighbors, threads=0)
    return DualGraph(tri, edges, opp, int(n_tets))
