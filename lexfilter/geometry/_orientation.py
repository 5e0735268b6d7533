"""Consistent orientation of tetrahedra and of the triangles they bound.

qhull does not orient its tetrahedra, and scans have exactly flat ones whose
determinant sign means nothing. So one trusted tetrahedron (the largest
|det|) fixes the sign and the rest follows combinatorially across shared
faces: two adjacent positively oriented tetrahedra induce opposite
orientations on their common face. This is exact whatever the geometry.
The passes over the tetrahedra run in the C++ engine
(engine/src/orientation.cpp).
"""

import numpy as np

__all__ = ["tetrahedron_signs", "outward_faces", "smallest_first", "sorted_faces_outward"]

# outward face opposite vertex k of a positively oriented (v0, v1, v2, v3):
# the boundary [v1v2v3] - [v0v2v3] + [v0v1v3] - [v0v1v2], signs folded into order
OUTWARD = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]], dtype=np.int64)


def _det(points, tets):
    a = points[tets[:, 0]]
    u = points[tets[:, 1]] - a
    v = points[tets[:, 2]] - a
    w = points[tets[:, 3]] - a
    return (u[:, 0] * (v[:, 1] * w[:, 2] - v[:, 2] * w[:, 1])
            - u[:, 1] * (v[:, 0] * w[:, 2] - v[:, 2] * w[:, 0])
            + u[:, 2] * (v[:, 0] * w[:, 1] - v[:, 1] * w[:, 0]))


def tetrahedron_signs(points, tetrahedra, neighbors):
    """``+1`` where a row of `tetrahedra` is positively oriented, ``-1`` otherwise.

    Parameters
    ----------
    points : (n, 3) float64
    tetrahedra, neighbors : (t, 4) int64
        A face-connected tetrahedralisation (as from :func:`delaunay_3d`).

    Returns
    -------
    (t,) int8
    """
    from .. import _engine

    tets = np.ascontiguousarray(tetrahedra, dtype=np.int64)
    nbrs = np.ascontiguousarray(neighbors, dtype=np.int64)
    # probe a bounded sample for the most trustworthy determinant
    probe = np.arange(0, tets.shape[0], max(1, tets.shape[0] // 4096))
    det = _det(points, tets[probe])
    k = int(np.argmax(np.abs(det)))
    sign = _engine.propagate_orientation(tets, nbrs, int(probe[k]), 1 if det[k] > 0 else -1)
    if not sign.all():
        raise ValueError("tetrahedralisation is not face-connected; cannot orient it")
    return sign


def sorted_faces_outward(tetrahedra, signs, dual):
    """Whether each sorted triangle ``(a, b, c)`` of `dual` faces out of its first tetrahedron.

    Parameters
    ----------
    tetrahedra : (t, 4) int64
    signs : (t,) int8
        From :func:`tetrahedron_signs`.
    dual : DualGraph

    Returns
    -------
    (f,) bool
        True where ``(a, b, c)`` is oriented out of ``dual.dual_edges[e, 0]``;
        ``(a, c, b)`` is then the orientation out of the other side. Seed
        independent: computed once, it turns any cut into oriented faces
        without touching the tetrahedra again.
    """
    from .. import _engine

    return _engine.sorted_faces_outward(tetrahedra, signs, dual.dual_edges, dual.opposite,
                                        dual.triangles, threads=0)


def outward_faces(tetrahedra, signs, tet_index, opposite_vertex):
    """Triangles oriented with their normal pointing out of the given tetrahedra.

    Parameters
    ----------
    tetrahedra : (t, 4) int64
    signs : (t,) int8
        From :func:`tetrahedron_signs`.
    tet_index : (m,) int64
        For each wanted triangle, the tetrahedron it should face away from.
    opposite_vertex : (m,) int64
        The vertex of that tetrahedron not on the triangle.

    Returns
    -------
    (m, 3) int64
        Each row rotated so its smallest vertex comes first (see
        :func:`smallest_first`).
    """
    from .. import _engine

    return _engine.outward_faces(tetrahedra, signs, tet_index, opposite_vertex).astype(np.int64)


def smallest_first(faces):
    """Rotate each oriented triangle so its smallest vertex comes first.

    Orientation is kept; the result no longer depends on how the backend
    listed the vertices of its tetrahedra.
    """
    k = np.argmin(faces, axis=1)
    idx = (k[:, None] + np.arange(3)[None, :]) % 3
    return np.take_along_axis(faces, idx, axis=1)
