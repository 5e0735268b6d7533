"""The total order on simplices of a point cloud (paper §6.1).

One order, written down once::

    key(σ) = (R_B(σ) ascending, R_C(σ) descending, sorted vertex tuple ascending)

R_B is the radius of the smallest ball enclosing σ (half the longest edge for
a right or obtuse triangle, otherwise the circumradius) and R_C the
circumradius (``inf`` for a flat triangle). Ties of R_B are common (every
obtuse triangle on one longest edge shares it), hence the second key; the
vertex tuple makes the order total and bit-for-bit deterministic.

Every edge length is computed from the sorted vertex pair ``p[i] - p[j]``
(i < j) by the same expression, so triangles sharing a longest edge get
exactly equal R_B and the tie rule, not rounding, decides between them.
"""

import numpy as np

from ..core._validation import as_points, as_simplices

__all__ = [
    "edge_radii",
    "triangle_radii",
    "tetrahedron_radii",
    "simplex_order",
    "triangle_order",
]

_INDEX_LIMIT = 2**31 - 1  # the engine's int32 vertex indices


def _engine_arrays(pts, simp):
    """Points as (n, 3) (a plane cloud gets z = 0, which adds exact zeros to every
    sum, so the radii keep their bits) and vertex rows as int32, for the engine."""
    from .. import _engine

    if pts.shape[0] >= _INDEX_LIMIT:
        from .._errors import InvalidInputError
        raise InvalidInputError(
            f"`points` has {pts.shape[0]} rows; the engine indexes at most {_INDEX_LIMIT - 1}")
    if pts.shape[1] == 2:
        pts = np.concatenate([pts, np.zeros((pts.shape[0], 1))], axis=1)
    return _engine, pts, simp.astype(np.int32)


def _prepare(points, simplices, k, name):
    pts = as_points(points, "points", dims=(2, 3))
    simp = as_simplices(simplices, name, allow_empty=True)
    if simp.shape[1] != k:
        raise ValueError(f"`{name}` must have shape (m, {k}), got {simp.shape}")
    if simp.size and simp.max() >= pts.shape[0]:
        from .._errors import InvalidInputError
        raise InvalidInputError(
            f"`{name}` has vertex {simp.max()} but `points` has {pts.shape[0]} rows")
    return pts, simp


def edge_radii(points, edges):
    """Smallest-enclosing-ball radius of each edge (half its length).

    Parameters
    ----------
    points : (n, 2) or (n, 3) float64
    edges : (m, 2) int64

    Returns
    -------
    r_b : (m,) float64
    """
    pts, e = _prepare(points, edges, 2, "edges")
    e = np.sort(e, axis=1)
    d = pts[e[:, 0]] - pts[e[:, 1]]
    return np.sqrt(np.einsum("ij,ij->i", d, d)) * 0.5


def triangle_radii(points, triangles):
    """Smallest-enclosing-ball radius R_B and circumradius R_C of triangles.

    Parameters
    ----------
    points : (n, 2) or (n, 3) float64
    triangles : (m, 3) int64

    Returns
    -------
    r_b, r_c : (m,) float64
        ``r_c`` is ``inf`` for a flat (collinear) triangle, whose ``r_b`` is
        half its longest edge.
    """
    engine, pts, tri = _engine_arrays(*_prepare(points, triangles, 3, "triangles"))
    return engine.triangle_radii(pts, tri, threads=0)


def tetrahedron_radii(points, tetrahedra):
    """Smallest-enclosing-ball radius R_B and circumradius R_C of tetrahedra.

    Flat tetrahedra (common in scans) get ``r_c = inf``; their ``r_b`` is
    still the exact smallest enclosing ball of the four points.

    Parameters
    ----------
    points : (n, 3) float64
    tetrahedra : (m, 4) int64

    Returns
    -------
    r_b, r_c : (m,) float64
    """
    engine, pts, tets = _engine_arrays(*_prepare(points, tetrahedra, 4, "tetrahedra"))
    return engine.tetrahedron_radii(pts, tets)


def order_from_keys(r_b, r_c, simplices):
    """Indices sorting simplices by ``(r_b asc, r_c desc, sorted vertex tuple asc)``.

    Exact ties (the same simplex listed twice) keep their index order, so
    the result is a pure function of the input.
    """
    simp = np.sort(simplices, axis=1)
    keys = [simp[:, c] for c in range(simp.shape[1] - 1, -1, -1)]
    return np.lexsort(keys + [-np.asarray(r_c), np.asarray(r_b)])  # last key first


def simplex_order(points, simplices):
    """The §6.1 total order of edges, triangles or tetrahedra, smallest first.

    Parameters
    ----------
    points : (n, 2) or (n, 3) float64
    simplices : (m, k) int64, k in {2, 3, 4}

    Returns
    -------
    order : (m,) int64
        ``order[0]`` is the index of the smallest simplex; this is the
        ``order`` argument of every function in :mod:`lexfilter.core`.

    Notes
    -----
    Key ``(R_B asc, R_C desc, sorted vertex tuple asc)``; an edge's R_C is its
    R_B. The order is a pure function of the input, bit for bit.

    Examples
    --------
    >>> import numpy as np
    >>> pts = np.array([[0., 0], [1, 0], [0, 1], [1, 1]])
    >>> simplex_order(pts, [[0, 1, 3], [0, 1, 2]]).tolist()
    [1, 0]
    """
    simp = np.asarray(simplices)
    k = simp.shape[1] if simp.ndim == 2 else -1
    if k == 2:
        r_b = edge_radii(points, simp)
        r_c = r_b
    elif k == 3:
        return triangle_order(points, simp)
    elif k == 4:
        r_b, r_c = tetrahedron_radii(points, simp)
    else:
        from .._errors import InvalidInputError
        raise InvalidInputError(
            f"`simplices` must have shape (m, 2), (m, 3) or (m, 4), got {simp.shape}")
    return order_from_keys(r_b, r_c, as_simplices(simp, "simplices", allow_empty=True))


def triangle_order(points, triangles):
    """Shorthand for :func:`simplex_order` on triangles (computed by the C++ engine,
    engine/src/order.cpp)."""
    engine, pts, tri = _engine_arrays(*_prepare(points, triangles, 3, "triangles"))
    return engine.triangle_order(pts, tri, threads=0).astype(np.int64)


def sorted_triangle_order(points, triangles, vertex_ids=None):
    """:func:`triangle_order` for trusted input: finite (n, 3) points, rows already sorted.

    The pipelines' dual graphs satisfy this; no validation pass over the
    ~13 triangles per point. ``vertex_ids``: see
    :func:`engine_sorted_triangle_order`.
    """
    if vertex_ids is not None:
        return engine_sorted_triangle_order(points, triangles, vertex_ids)
    from .. import _engine
    return _engine.triangle_order(points, triangles, threads=0).astype(np.int64)


def engine_sorted_triangle_order(points, triangles, vertex_ids):
    """:func:`triangle_order` with the tie rule on the caller's vertex numbers.

    ``points`` (n, 3) in the internal numbering, ``triangles`` (f, 3) rows
    sorted, ``vertex_ids`` (n,) the caller's number of each internal vertex
    (the tie rule compares those). The engine sees the triangles in the
    caller's numbering and the points in that order, so it evaluates the
    same expressions on the same vertex order, bit for bit; returns int64
    indices into `triangles`, smallest first.
    """
    from .. import _engine

    ids = np.asarray(vertex_ids)
    local = np.empty_like(points)
    local[ids] = points  # row ids[i] is internal vertex i
    tri = ids.astype(np.int32)[triangles]
    return _engine.triangle_order(local, tri, threads=0).astype(np.int64)
