"""3D Delaunay tetrahedralisation behind one array interface.

Whichever backend runs (qhull through SciPy, or the optional CGAL extension),
the rest of the pipeline sees the same arrays: ``tetrahedra (t, 4)`` indexing
the input points and ``neighbors (t, 4)`` where ``neighbors[i, k]`` is the
tetrahedron opposite vertex ``k`` of tetrahedron ``i`` and ``-1`` across the
convex hull (SciPy's convention).
"""

import dataclasses
import time
import warnings

import numpy as np

from .._errors import BackendUnavailableError, DegenerateInputError, InvalidInputError, LexfilterWarning
from ..core._validation import as_points

__all__ = ["Tetrahedralization", "delaunay_3d", "BACKENDS"]

BACKENDS = ("auto", "cgal", "qhull")


@dataclasses.dataclass(frozen=True)
class Tetrahedralization:
    """A 3D Delaunay triangulation of a point cloud.

    Attributes
    ----------
    tetrahedra : (t, 4) int64
        Vertex indices into the input points.
    neighbors : (t, 4) int64
        ``neighbors[i, k]`` is the tetrahedron across the face opposite
        vertex ``k`` of tetrahedron ``i``; ``-1`` across the convex hull.
    n_points : int
        Number of input points.
    dropped : (k,) int64
        Input points that are not vertices of the triangulation (exact
        duplicates, or points qhull left out as "coplanar").
    represented_by : (k,) int64
        For each dropped point the vertex closest to it (its twin when it is
        a duplicate).
    backend : str
        ``"qhull"`` or ``"cgal"``.
    seconds : float
        Wall time of the triangulation.
    """

    tetrahedra: np.ndarray
    neighbors: np.ndarray
    n_points: int
    dropped: np.ndarray
    represented_by: np.ndarray
    backend: str
    seconds: float


def _cgal_built():
    try:
        from ._cgal import cgal_available
    except ImportError:
        return False
    return cgal_available()


def _has_duplicates(points):
    """Whether two rows are equal (``-0.0 == 0.0``).

    One sort of the first coordinate, then a full lexsort of only the rows
    sharing it (none, usually): 0.1 s at 1M points instead of 0.7 s for a
    lexsort of everything (np.unique with axis=0 costs seconds).
    """
    o = np.argsort(points[:, 0])
    x = points[o, 0]
    same = x[1:] == x[:-1]
    if not same.any():
        return False
    c = points[o[np.flatnonzero(np.r_[same, False] | np.r_[False, same])]]
    s = c[np.lexsort((c[:, 2], c[:, 1], c[:, 0]))]
    return bool(np.any(np.all(s[1:] == s[:-1], axis=1)))


def _qhull(points):
    # qhull on exact duplicates may keep two copies of one point as vertices
    # (zero-length edges, flat tetrahedra) while dropping another point
    # entirely; triangulate the first copy of each distinct point instead
    # and report the other copies, as the CGAL backend does
    if not _has_duplicates(points):
        return _qhull_distinct(points)
    _, first, inverse = np.unique(points, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    keep = np.sort(first)
    tets, nbrs, cop, cop_rep = _qhull_distinct(points[keep])
    first_of = first[inverse]  # the first copy of every point's coordinates
    dups = np.flatnonzero(first_of != np.arange(points.shape[0]))
    return (keep[tets], nbrs, np.r_[keep[cop], dups], np.r_[keep[cop_rep], first_of[dups]])


def _qhull_distinct(points):
    from scipy.spatial import Delaunay, QhullError

    try:
        # Qbb scales the paraboloid (numerics); Qz adds a point at infinity for
        # cospherical input; no QJ: joggling would move the user's points
        tri = Delaunay(points, qhull_options="Qbb Qc Qz Q12")
    except QhullError as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else "qhull failed"
        raise DegenerateInputError(
            f"`points` admit no 3D Delaunay triangulation (all coplanar or collinear?): "
            f"qhull said: {first}") from None
    tets = np.ascontiguousarray(tri.simplices, dtype=np.int64)
    nbrs = np.ascontiguousarray(tri.neighbors, dtype=np.int64)
    cop = np.asarray(tri.coplanar, dtype=np.int64).reshape(-1, 3)
    del tri  # free qhull's structure before the next stage allocates
    return tets, nbrs, cop[:, 0].copy(), cop[:, 2].copy()


def _cgal(points, parallel=None):
    from ._cgal import cgal_delaunay

    tets, nbrs, vertex_of_point = cgal_delaunay(points, parallel=parallel)
    dropped = np.flatnonzero(vertex_of_point != np.arange(points.shape[0]))
    return tets, nbrs, dropped, vertex_of_point[dropped]


def delaunay_3d(points, *, backend="auto", parallel=None):
    """Delaunay tetrahedralisation of a 3D point cloud.

    Parameters
    ----------
    points : (n, 3) float64
        Finite coordinates, at least 4 points not all coplanar.
    backend : {"auto", "cgal", "qhull"}
        ``"auto"`` uses the CGAL extension when it was built, else qhull.
    parallel : bool, optional
        CGAL only: True inserts in parallel with TBB (``LEXFILTER_THREADS``
        threads, else the usable cores), False on one thread. Default: the
        engine's rule, ``LEXFILTER_THREADS`` when set, else parallel only
        from 500k points and when a core is idle (on busy cores the
        parallel insertion loses: 9-13 s against 4.3 s at 200k points on 2
        loaded cores). The output is identical either way.

    Returns
    -------
    Tetrahedralization

    Raises
    ------
    DegenerateInputError
        Fewer than 4 distinct points, or all points coplanar.
    BackendUnavailableError
        ``backend="cgal"`` but the extension was not built.

    Warns
    -----
    LexfilterWarning
        When some input points are not vertices (duplicates, qhull's
        "coplanar" points); they are listed in ``dropped``.
    """
    pts = as_points(points, "points")
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise InvalidInputError(f"`backend` must be one of {BACKENDS}, got {backend!r}")
    if pts.shape[0] < 4:
        raise DegenerateInputError(
            f"`points` needs at least 4 points for a 3D triangulation, got {pts.shape[0]}")
    if backend == "auto":
        backend = "cgal" if _cgal_built() else "qhull"
    elif backend == "cgal" and not _cgal_built():
        raise BackendUnavailableError(
            "backend='cgal' requested but the CGAL extension is not built; install "
            "libcgal-dev libgmp-dev libtbb-dev and reinstall lexfilter, or use backend='qhull'")
    t0 = time.perf_counter()
    tets, nbrs, dropped, rep = _cgal(pts, parallel) if backend == "cgal" else _qhull(pts)
    seconds = time.perf_counter() - t0
    if tets.shape[0] == 0:
        raise DegenerateInputError("`points` are coplanar: the triangulation has no tetrahedra")
    if dropped.size:
        warnings.warn(
            f"{dropped.size} of {pts.shape[0]} points are not vertices of the Delaunay "
            f"triangulation (duplicates or numerically coplanar); they are reported in "
            f"info and absent from the mesh", LexfilterWarning, stacklevel=2)
    order = np.argsort(dropped, kind="stable")
    return Tetrahedralization(tets, nbrs, pts.shape[0], dropped[order], rep[order],
                              backend, seconds)
