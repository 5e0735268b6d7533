"""Consistent orientation of tetrahedra and of the triangles they bound.

qhull does not orient its tetrahedra, and scans have exactly flat ones whose
determinant sign means nothing. So one trusted tetrahedron (the largest
|det|) fixes the sign and the rest follows combinatorially across shared
faces: two adjacent positively oriented tetrahedra induce opposite
orientations on their common face. This is exact whatever the geometry.
"""

import numba
import numpy as np

__all__ = ["tetrahedron_signs", "outward_faces", "smallest_first", "sorted_faces_outward"]

# outward face opposite vertex k of a positively oriented (v0, v1, v2, v3):
# the boundary [v1v2v3] - [v0v2v3] + [v0v1v3] - [v0v1v2], signs folded into order
OUTWARD = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]], dtype=np.int64)


@numba.njit(cache=True)
def _same_cyclic(a0, a1, a2, b0, b1, b2):
    return (a0 == b0 and a1 == b1) or (a0 == b1 and a1 == b2) or (a0 == b2 and a1 == b0)


@numba.njit(cache=True, nogil=True)
def _propagate(tets, nbrs, start, start_sign, outward):
    t = tets.shape[0]
    sign = np.zeros(t, dtype=np.int8)
    queue = np.empty(t, dtype=np.int64)
    sign[start] = start_sign
    queue[0] = start
    head, tail = 0, 1
    while head < tail:
        i = queue[head]
        head += 1
        for k in range(4):
            j = nbrs[i, k]
            if j < 0 or sign[j] != 0:
                continue
            m = 0
            for mm in range(4):
                if nbrs[j, mm] == i:
                    m = mm
            a0 = tets[i, outward[k, 0]]
            a1 = tets[i, outward[k, 1]]
            a2 = tets[i, outward[k, 2]]
            b0 = tets[j, outward[m, 0]]
            b1 = tets[j, outward[m, 1]]
            b2 = tets[j, outward[m, 2]]
            if _same_cyclic(a0, a1, a2, b0, b1, b2):
                sign[j] = -sign[i]
            else:
                sign[j] = sign[i]
            queue[tail] = j
            tail += 1
    return sign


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
    tets = np.ascontiguousarray(tetrahedra, dtype=np.int64)
    nbrs = np.ascontiguousarray(neighbors, dtype=np.int64)
    # probe a bounded sample for the most trustworthy determinant
    probe = np.arange(0, tets.shape[0], max(1, tets.shape[0] // 4096))
    det = _det(points, tets[probe])
    k = int(np.argmax(np.abs(det)))
    sign = _propagate(tets, nbrs, int(probe[k]), np.int8(1 if det[k] > 0 else -1), OUTWARD)
    if not sign.all():
        raise ValueError("tetrahedralisation is not face-connected; cannot orient it")
    return sign


@numba.njit(cache=True, inline="always")
def outward_face_into(tets, signs, tet, opp, out, row):
    """Write into ``out[row]`` the face of ``tet`` opposite vertex ``opp``, normal
    pointing out of ``tet``, rotated so its smallest vertex comes first."""
    k = 0
    for c in range(4):
        if tets[tet, c] == opp:
            k = c
            break
    a = tets[tet, OUTWARD[k, 0]]
    b = tets[tet, OUTWARD[k, 1]]
    c = tets[tet, OUTWARD[k, 2]]
    if signs[tet] < 0:
        b, c = c, b
    # rotate (orientation kept) so the smallest is first
    if b < a and b < c:
        a, b, c = b, c, a
    elif c < a and c < b:
        a, b, c = c, a, b
    out[row, 0], out[row, 1], out[row, 2] = a, b, c


@numba.njit(cache=True, nogil=True)
def _outward_faces_kernel(tets, signs, tet_index, opposite_vertex, out):
    for i in range(tet_index.shape[0]):
        outward_face_into(tets, signs, tet_index[i], opposite_vertex[i], out, i)


@numba.njit(cache=True, nogil=True)
def _sorted_faces_outward_kernel(tets, signs, edges, opposite, triangles, out):
    face = np.empty((1, 3), dtype=np.int64)
    for e in range(edges.shape[0]):
        outward_face_into(tets, signs, edges[e, 0], opposite[e, 0], face, 0)
        out[e] = face[0, 1] == triangles[e, 1]  # same rotation class as (a, b, c)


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
    out = np.empty(dual.triangles.shape[0], dtype=np.bool_)
    _sorted_faces_outward_kernel(np.ascontiguousarray(tetrahedra, dtype=np.int64), signs,
                                 dual.dual_edges, dual.opposite, dual.triangles, out)
    return out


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
    ti = np.ascontiguousarray(tet_index, dtype=np.int64)
    out = np.empty((ti.shape[0], 3), dtype=np.int64)
    _outward_faces_kernel(np.ascontiguousarray(tetrahedra, dtype=np.int64), signs, ti,
                          np.ascontiguousarray(opposite_vertex, dtype=np.int64), out)
    return out


def smallest_first(faces):
    """Rotate each oriented triangle so its smallest vertex comes first.

    Orientation is kept; the result no longer depends on how the backend
    listed the vertices of its tetrahedra.
    """
    k = np.argmin(faces, axis=1)
    idx = (k[:, None] + np.arange(3)[None, :]) % 3
    return np.take_along_axis(faces, idx, axis=1)
