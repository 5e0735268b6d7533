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

The moves run in the engine (``engine/src/interpolate.cpp``).
"""

import numpy as np

from .. import _engine

__all__ = ["insert_skipped_points"]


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
    dual = rec.dual
    labels = np.asarray(labels, dtype=np.int64)
    names = None
    if labels.size and (labels.min() < np.iinfo(np.int32).min
                        or labels.max() > np.iinfo(np.int32).max):
        # the moves only compare and copy labels: any one-to-one renaming will do
        names, labels = np.unique(labels, return_inverse=True)
    out, report = _engine.insert_skipped_points(
        tt.tetrahedra, tt.neighbors, dual.triangles, dual.dual_edges, rec.n_points,
        rec.order_rank, rec.point_ids,  # visited in input order: independent of the numbering
        np.asarray(seed_tetrahedra, dtype=np.int64).ravel(), labels, max_passes)
    return (out if names is None else names[out]), report
