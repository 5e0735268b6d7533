"""The Delaunay complex completed to a 3-sphere, seen through its dual graph.

Dual vertices are the finite tetrahedra ``0 .. t-1`` plus one infinite vertex
``t`` standing for everything outside the convex hull. Dual edges are the
triangles: an interior triangle joins its two tetrahedra, a hull triangle
joins its tetrahedron to ``t``. A tetrahedron with two or three hull faces
therefore has parallel dual edges to ``t`` — the graph is a multigraph and
every consumer must treat edges by index, never by endpoint pair.
"""

import dataclasses

import numpy as np

from .._errors import InvalidInputError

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
    13 triangles per point that every later stage reads). Triangle indices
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


def __getattr__(name):
    # face_triangle is inlined by numba kernels of reconstruction modules not
    # yet on the engine; it lives apart so that this module needs no numba
    if name == "face_triangle":
        from ._dual_numba import face_triangle
        return face_triangle
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _listed(neighbors):
    """(t, 4) bool: the faces each tetrahedron lists, those towards a larger
    neighbour or the hull (a face is listed once, by its smaller tetrahedron)."""
    return (neighbors < 0) | (neighbors > np.arange(neighbors.shape[0])[:, None])


def triangle_offsets(neighbors):
    """(t + 1,) int64: the row of the first dual triangle each tetrahedron lists
    (the layout of :func:`delaunay_dual_graph`; the last entry is the count)."""
    nbrs = np.asarray(neighbors)
    start = np.zeros(nbrs.shape[0] + 1, dtype=np.int64)
    np.cumsum(_listed(nbrs).sum(axis=1), out=start[1:])
    return start


def _check_neighbors(tets, nbrs):
    """InvalidInputError unless every neighbour lists the tetrahedron back across
    a face made of the same three vertices."""
    i, k = np.nonzero(nbrs >= 0)
    j = nbrs[i, k]
    back = nbrs[j] == i[:, None]  # (p, 4): where j lists i
    bad = ~back.any(axis=1)
    if bad.any():
        raise InvalidInputError(
            f"`neighbors` is not symmetric: tetrahedron {int(i[bad].min())} lists a neighbour "
            f"that does not list it back")
    face = tets[i]
    keep = np.ones_like(face, dtype=bool)
    keep[np.arange(i.shape[0]), k] = False
    face = face[keep].reshape(-1, 3)  # the three vertices of i off vertex k
    shared = (tets[j][:, :, None] == face[:, None, :]).any(axis=1).all(axis=1)
    if not shared.all():
        raise InvalidInputError(
            f"`neighbors` does not match `tetrahedra`: tetrahedron {int(i[~shared].min())} "
            f"and its neighbour {int(j[~shared][np.argmin(i[~shared])])} share no face")


def delaunay_dual_graph(tetrahedra, neighbors, *, check=True):
    """Triangles and dual edges of a tetrahedralisation completed by one vertex at infinity.

    Parameters
    ----------
    tetrahedra : (t, 4) int64
    neighbors : (t, 4) int64
        ``neighbors[i, k]`` opposite vertex ``k`` of tetrahedron ``i``, ``-1``
        across the hull (the convention of :class:`Tetrahedralization`).
    check : bool, default True
        Check that every neighbour lists the tetrahedron back across the
        same three vertices. ``False`` for neighbours known to be right
        (from :func:`delaunay_3d`, as the pipelines do): faster, and wrong
        neighbours then give a wrong graph.

    Returns
    -------
    DualGraph
        Triangles listed tetrahedron by tetrahedron, face ``k`` of ``i``
        kept when ``i`` is the smaller tetrahedron or the face is on the hull.
        Computed by the C++ engine (engine/src/dual.cpp).

    Raises
    ------
    InvalidInputError
        Shapes that differ, an index out of range, more than 2**31 - 2
        tetrahedra or vertices, or (with `check`) neighbours that do not
        list each other back across a shared face.
    """
    tets = np.ascontiguousarray(tetrahedra, dtype=np.int64)
    nbrs = np.ascontiguousarray(neighbors, dtype=np.int64)
    if tets.ndim != 2 or tets.shape[1] != 4 or nbrs.shape != tets.shape:
        raise InvalidInputError(
            f"`tetrahedra` and `neighbors` must both have shape (t, 4), got "
            f"{tets.shape} and {nbrs.shape}")
    if nbrs.size and (nbrs.min() < -1 or nbrs.max() >= tets.shape[0]):
        raise InvalidInputError("`neighbors` has an index out of range [-1, t)")
    if max(tets.shape[0], int(tets.max(initial=0)) + 1) >= 2**31 - 1:
        raise InvalidInputError(
            f"{tets.shape[0]} tetrahedra on vertex indices up to {int(tets.max())}: the engine "
            f"indexes at most {2**31 - 2}")
    if check:
        _check_neighbors(tets, nbrs)
    return engine_dual_graph(tets, nbrs)


def engine_dual_graph(tetrahedra, neighbors):
    """:func:`delaunay_dual_graph` without validation, straight to the C++ engine.

    For trusted symmetric neighbours of at most 2**31 - 2 tetrahedra (the
    pipelines' own triangulations); tests check it against a NumPy
    reference array for array.
    """
    from .. import _engine

    tri, edges, opp, n_tets = _engine.dual_graph(tetrahedra, neighbors, threads=0)
    return DualGraph(tri, edges, opp, int(n_tets))
