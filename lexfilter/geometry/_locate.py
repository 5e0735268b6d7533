"""Locate query points in a tetrahedralisation without SciPy's ``find_simplex``.

SciPy's ``Delaunay.find_simplex`` first builds the barycentric transform of
every tetrahedron (13.6 s for 112k tetrahedra here, DESIGN §3), so we walk
instead: start at a tetrahedron of the nearest input vertex (``cKDTree``) and
cross any face that separates the query from the opposite vertex, until none
does (found) or the walk leaves the hull (outside, ``-1``). A walk that runs
too long falls back to an exhaustive barycentric test for that query only.
The walk runs in the C++ engine (engine/src/locate.cpp).
"""

import numpy as np
from scipy.spatial import cKDTree

from ..core._validation import as_points

__all__ = ["locate_points", "PointLocator"]


def _exhaustive(points, tets, q):
    # barycentric test over every tetrahedron, in chunks to bound memory
    best, best_margin = -1, -np.inf
    for s in range(0, tets.shape[0], 200_000):
        T = tets[s:s + 200_000]
        a = points[T[:, 0]]
        m = np.stack([points[T[:, 1]] - a, points[T[:, 2]] - a, points[T[:, 3]] - a], axis=2)
        ok = np.abs(np.linalg.det(m)) > 0
        lam = np.full((T.shape[0], 3), -np.inf)
        lam[ok] = np.linalg.solve(m[ok], (q - a[ok])[:, :, None])[:, :, 0]
        margin = np.minimum(lam.min(axis=1), 1 - lam.sum(axis=1))
        j = int(np.argmax(margin))
        if margin[j] > best_margin:
            best, best_margin = s + j, margin[j]
    return best if best_margin >= -1e-12 else -1


class PointLocator:
    """Reusable search structure for :func:`locate_points` on one triangulation.

    Building it (a KD-tree of the vertices and one incident tetrahedron per
    vertex) is the expensive part; a caller that locates seeds repeatedly
    (interactive seeding) keeps one.
    """

    def __init__(self, points, tetrahedra, neighbors, dropped=None):
        self.points = as_points(points)
        # int32: the engine's indices, converted once for every later call
        self.tets = np.ascontiguousarray(tetrahedra, dtype=np.int32)
        self.nbrs = np.ascontiguousarray(neighbors, dtype=np.int32)
        n = self.points.shape[0]
        incident = np.full(n, -1, dtype=np.int64)
        incident[self.tets.ravel()] = np.repeat(np.arange(self.tets.shape[0], dtype=np.int64), 4)
        self.vertices = np.flatnonzero(incident >= 0)  # points that are vertices
        self.incident = incident
        self.tree = cKDTree(self.points[self.vertices])
        self.max_steps = int(20 * self.tets.shape[0] ** (1 / 3)) + 1000

    def __call__(self, queries):
        qs = as_points(queries, "queries", min_points=0)
        if qs.shape[0] == 0:
            return np.zeros(0, dtype=np.int64)
        _, nearest = self.tree.query(qs)
        starts = self.incident[self.vertices[nearest]]
        from .. import _engine

        out = _engine.walk_locate(self.points, self.tets, self.nbrs, qs, starts, self.max_steps)
        for i in np.flatnonzero(out == -2):
            out[i] = _exhaustive(self.points, self.tets, qs[i])
        return out


def locate_points(points, tetrahedra, neighbors, queries):
    """Index of the tetrahedron containing each query point, ``-1`` outside the hull.

    Parameters
    ----------
    points : (n, 3) float64
        The triangulated points.
    tetrahedra, neighbors : (t, 4) int64
        As in :class:`Tetrahedralization`.
    queries : (q, 3) float64

    Returns
    -------
    (q,) int64
        A query on a shared face or vertex gets one of the tetrahedra
        containing it, deterministically.
    """
    return PointLocator(points, tetrahedra, neighbors)(queries)
