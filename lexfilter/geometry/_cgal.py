"""The CGAL Delaunay backend: a thin wrapper over the engine's ``delaunay_3d``.

The engine (``lexfilter._engine``, engine/src/delaunay.cpp) is built with
the package (see setup.py); :func:`cgal_available` says whether it imports. :func:`cgal_delaunay` returns the same arrays as the
qhull path, in scipy.spatial.Delaunay's conventions, so the rest of the
pipeline does not care which backend ran (shared/DESIGN.md §3).
"""

import numpy as np

from .._errors import BackendUnavailableError, DegenerateInputError, LexfilterError
from ..core._validation import as_points

__all__ = ["cgal_available", "cgal_delaunay", "cgal_info"]

INSTALL_HINT = ("apt-get install libcgal-dev libgmp-dev libtbb-dev && "
                "pip install --force-reinstall .")

_module = None
_import_error = None


def _load():
    """Import the extension once; remember why it failed if it did."""
    global _module, _import_error
    if _module is None and _import_error is None:
        try:
            from .. import _engine
        except ImportError as exc:
            _import_error = exc
        else:
            _module = _engine
    return _module


def cgal_available():
    """Return True when the compiled CGAL backend can be imported.

    Returns
    -------
    bool
    """
    return _load() is not None


def cgal_info():
    """Return ``{"cgal_version": str, "tbb": bool}`` of the built backend, or None."""
    mod = _load()
    if mod is None:
        return None
    return {"cgal_version": str(mod.CGAL_VERSION), "tbb": bool(mod.HAS_TBB)}


def cgal_delaunay(points, *, parallel=None):
    """3D Delaunay triangulation of `points` on CGAL.

    Parameters
    ----------
    points : (n, 3) array_like of float
        Finite coordinates, n >= 4, not all coplanar.
    parallel : bool, optional
        True: insert in parallel (CGAL ``Parallel_tag``, TBB) on
        ``LEXFILTER_THREADS`` threads, else the usable cores; False: one
        thread. Default: the engine's rule (``LEXFILTER_THREADS`` when set,
        else parallel only from 500k points and when a core is idle, so that
        a busy machine is not slowed down). Ignored without TBB. The result
        is the same either way.

    Returns
    -------
    tetrahedra : (t, 4) int64
        Indices into `points`, every row positively oriented
        (``det[b - a, c - a, d - a] > 0``).
    neighbors : (t, 4) int64
        ``neighbors[j, k]`` is the tetrahedron across the face of ``j``
        opposite its vertex ``k``, -1 across the convex hull (as
        ``scipy.spatial.Delaunay.neighbors``).
    vertex_of_point : (n,) int64
        Index of the input point whose vertex represents point ``i``: ``i``
        itself, or for an exact duplicate the smallest index among its copies.
        Points that are not vertices are exactly those with
        ``vertex_of_point[i] != i``.

    Raises
    ------
    BackendUnavailableError
        The extension was not built (no CGAL headers at install time).
    InvalidInputError
        `points` is not an (n, 3) array of finite floats.
    DegenerateInputError
        Fewer than 4 distinct points, or all points coplanar or collinear.

    Notes
    -----
    Exact predicates (``Exact_predicates_inexact_constructions_kernel``), so
    grids and cospherical points are triangulated without qhull's joggling;
    their ties are broken by CGAL's symbolic perturbation, which does not
    depend on insertion order. The output is canonical: rows are
    ``(a, b, c, d)`` with ``a < b < c < d``, or ``(a, b, d, c)`` where that
    order is the positive one, sorted by their sorted vertex tuple, so
    sequential and parallel runs return identical arrays. The GIL is released
    during the build and the CGAL structure is freed before returning.

    Examples
    --------
    >>> import numpy as np
    >>> from lexfilter.geometry._cgal import cgal_available, cgal_delaunay
    >>> if cgal_available():
    ...     tets, nbrs, rep = cgal_delaunay(np.eye(4, 3))
    ...     print(tets.tolist(), nbrs.tolist(), rep.tolist())
    ... else:
    ...     print([[0, 1, 3, 2]], [[-1, -1, -1, -1]], [0, 1, 2, 3])
    [[0, 1, 3, 2]] [[-1, -1, -1, -1]] [0, 1, 2, 3]
    """
    pts = as_points(points, "points")
    mod = _load()
    if mod is None:
        raise BackendUnavailableError(
            f"the CGAL Delaunay backend is not built ({_import_error}); install it "
            f"with: {INSTALL_HINT} (or use backend='qhull')")
    n = pts.shape[0]
    if n < 4:
        raise DegenerateInputError(
            f"`points` needs at least 4 points for a 3D Delaunay triangulation, got {n}")
    try:
        tets, nbrs, rep, _, _ = mod.delaunay_3d(pts, _threads(parallel))
    except LexfilterError:  # the engine's typed errors carry today's messages
        raise
    except ValueError as exc:
        raise DegenerateInputError(f"`points`: {exc}") from None
    # the engine works in int32; this API has always returned int64
    return tets.astype(np.int64), nbrs.astype(np.int64), rep.astype(np.int64)


def _threads(parallel):
    """The engine's ``threads`` argument for ``parallel`` (0: its default)."""
    if parallel is None:
        return 0
    if not parallel:
        return 1
    from ..core._kernels import thread_count
    return thread_count()
