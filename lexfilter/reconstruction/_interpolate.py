"""Optional: put the points the lexicographic optimum passes by on the surface.

On noisy clouds the optimum bridges over the points whose noise stands out
most (about 2 % of a 200k-point sphere at sigma = 0.2 % of the radius): a
surface triangle ``abc`` spans a point ``p`` whose whole star carries one
label. If a tetrahedron ``pabc`` of that star lies on the surface by its
face ``abc``, giving it the label across ``abc`` replaces ``abc`` by
``pab, pbc, pca`` — a stellar 1-3 move. Every edge keeps its number of
surface triangles and the link of ``a``, ``b`` and ``c`` only gains ``p``, so
watertightness, non-manifold edges and vertices, Euler characteristic, genus
and orientation are unchanged, and no vertex leaves the surface.

Among the tetrahedra of the star that allow the move, the one whose three
new triangles are smallest in the triangle order is taken (their ranks,
largest first, compared lexicographically: unique, independent of how the
backend numbered the tetrahedra). Points are visited in input order, and
passes repeat while a move was made (a move can open a move for a
neighbour). Seed tetrahedra keep their labels.
"""

import numba
import numpy as np

from ..geometry._dual import face_triangle, triangle_offsets

__all__ = ["insert_skipped_points"]


@numba.njit(cache=True, nogil=True)
def _insert_pass(visit, indptr, incident, tets, nbrs, start, rank, labels, fixed, inf):
    """One pass of 1-3 moves over the skipped vertices `visit`; returns how many were made.

    A move relabels a tetrahedron of the moving point's star only, so the
    other points of `visit` stay skipped (their stars keep one label) while
    the faces opposite them may come onto the surface.
    """
    moves = 0
    for p in visit:
        lo, hi = indptr[p], indptr[p + 1]
        lab = labels[incident[lo]]
        best, across = -1, -1
        b0 = b1 = b2 = np.int64(-1)
        for q in range(lo, hi):
            t = incident[q]
            if fixed[t]:
                continue
            kp = 0
            for k in range(4):
                if tets[t, k] == p:
                    kp = k
            other = nbrs[t, kp]
            if other < 0:
                other = inf
            if labels[other] == lab:  # the face opposite p is not on the surface
                continue
            r0 = r1 = r2 = np.int64(-1)
            for k in range(4):
                if k == kp:
                    continue
                r = np.int64(rank[face_triangle(nbrs, start, t, k)])
                if r > r0:
                    r0, r1, r2 = r, r0, r1
                elif r > r1:
                    r1, r2 = r, r1
                else:
                    r2 = r
            if best < 0 or (r0, r1, r2) < (b0, b1, b2):
                best, across = t, other
                b0, b1, b2 = r0, r1, r2
        if best >= 0:
            labels[best] = labels[across]
            moves += 1
    return moves


def insert_skipped_points(rec, labels, seed_tetrahedra, *, max_passes=100):
    """Relabel one tetrahedron per skipped point so that the point joins the surface.

    Parameters
    ----------
    rec : Reconstructor
    labels : (t + 1,) int64
        Labels of the dual vertices (the last one is the infinite vertex);
        any number of labels.
    seed_tetrahedra : (s,) int64
        Dual vertices whose labels must not change.

    Returns
    -------
    labels : (t + 1,) int64
        A new array (the input is not changed).
    report : dict
        ``points_skipped_before`` (Delaunay vertices on no surface triangle),
        ``points_inserted`` (one relabelled tetrahedron each: a move puts
        exactly one new point on the surface, for good), ``points_left``
        (skipped points no move could reach) and ``passes``.
    """
    tt = rec.tetrahedralization
    tets = np.ascontiguousarray(tt.tetrahedra)
    nbrs = np.ascontiguousarray(tt.neighbors)
    inf = rec.dual.infinite
    indptr, incident = rec.vertex_tetrahedra
    start = triangle_offsets(nbrs)
    fixed = np.zeros(inf + 1, dtype=np.bool_)
    fixed[np.asarray(seed_tetrahedra, dtype=np.int64)] = True
    out = np.array(labels, dtype=np.int64, copy=True)
    before = _skipped(rec, out)
    visit = rec.to_internal(before)  # input order: results do not depend on the numbering
    done = passes = 0
    while passes < max_passes and visit.size:
        passes += 1
        moves = _insert_pass(visit, indptr, incident, tets, nbrs, start, rec.order_rank, out,
                             fixed, inf)
        done += moves
        if moves == 0:
            break
        visit = rec.to_internal(_skipped(rec, out))
    report = dict(points_skipped_before=int(before.size), points_inserted=done,
                  points_left=int(before.size - done), passes=passes)
    return out, report


def _skipped(rec, labels):
    """Input rows that are Delaunay vertices but on no surface triangle (ascending)."""
    dual = rec.dual
    on = np.zeros(rec.n_points, dtype=np.bool_)
    cut = labels[dual.dual_edges[:, 0]] != labels[dual.dual_edges[:, 1]]
    on[dual.triangles[cut].ravel()] = True
    indptr, _ = rec.vertex_tetrahedra
    vertex = np.diff(indptr) > 0
    return np.sort(rec.to_input(np.flatnonzero(vertex & ~on)))
