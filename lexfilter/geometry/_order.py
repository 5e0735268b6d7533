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

import numba
import numpy as np

from ..core._kernels import argsort_nonnegative, in_threads, sort3
from ..core._validation import as_points, as_simplices

__all__ = [
    "edge_radii",
    "triangle_radii",
    "tetrahedron_radii",
    "simplex_order",
    "triangle_order",
]


_NO_IDS = np.zeros(0, dtype=np.int64)  # no renumbering


@numba.njit(cache=True, inline="always")
def _sqdist(p, i, j):
    # i < j always: one expression per edge keeps equal edges bit-identical
    s = 0.0
    for k in range(p.shape[1]):
        d = p[i, k] - p[j, k]
        s += d * d
    return s


@numba.njit(cache=True, nogil=True)
def _triangle_radii_kernel(lo, hi, p, tri, ids, rb, rc):
    dim = p.shape[1]
    mapped = ids.shape[0] > 0
    for t in range(lo, hi):  # independent rows: see in_threads
        a, b, c = sort3(tri[t, 0], tri[t, 1], tri[t, 2])  # callers may pass unsorted rows
        if mapped:  # vertices in the order of their numbers ``ids``: the same
            # expressions, hence the same bits, as on the caller's numbering
            ia, ib, ic = ids[a], ids[b], ids[c]
            if ia > ib:
                a, b, ia, ib = b, a, ib, ia
            if ib > ic:
                b, c, ib, ic = c, b, ic, ib
            if ia > ib:
                a, b = b, a
        eab = _sqdist(p, a, b)
        eac = _sqdist(p, a, c)
        ebc = _sqdist(p, b, c)
        # |u x v|^2 = |u|^2 |v|^2 - (u.v)^2, with u = b - a, v = c - a
        uv = 0.0
        for k in range(dim):
            uv += (p[b, k] - p[a, k]) * (p[c, k] - p[a, k])
        cross2 = eab * eac - uv * uv
        longest = max(eab, eac, ebc)
        if cross2 > 0.0:
            r_c = np.sqrt(eab * eac * ebc / cross2) * 0.5
        else:
            r_c = np.inf
        if 2.0 * longest >= eab + eac + ebc or not np.isfinite(r_c):
            # right or obtuse (or flat): ball on the longest edge
            r_b = np.sqrt(longest) * 0.5
        else:
            r_b = r_c
        rb[t] = r_b
        rc[t] = r_c


@numba.njit(cache=True)
def _circumsphere(p, idx, k, center):
    """Circumcentre of the simplex p[idx[:k]] in its affine hull; returns r^2 or inf."""
    dim = p.shape[1]
    m = k - 1
    # Gram system G y = g/2 with G_ij = (q_i . q_j), q_i = p_i - p_0
    G = np.empty((m, m))
    rhs = np.empty(m)
    q = np.empty((m, dim))
    for i in range(m):
        for d in range(dim):
            q[i, d] = p[idx[i + 1], d] - p[idx[0], d]
    for i in range(m):
        for j in range(m):
            s = 0.0
            for d in range(dim):
                s += q[i, d] * q[j, d]
            G[i, j] = s
        rhs[i] = 0.5 * G[i, i]
    # Gaussian elimination with partial pivoting; a tiny pivot means flat
    scale = 0.0
    for i in range(m):
        scale = max(scale, G[i, i])
    for col in range(m):
        piv = col
        for r in range(col + 1, m):
            if abs(G[r, col]) > abs(G[piv, col]):
                piv = r
        if abs(G[piv, col]) <= 1e-14 * scale:
            return np.inf
        if piv != col:
            for c in range(m):
                G[col, c], G[piv, c] = G[piv, c], G[col, c]
            rhs[col], rhs[piv] = rhs[piv], rhs[col]
        for r in range(col + 1, m):
            f = G[r, col] / G[col, col]
            for c in range(col, m):
                G[r, c] -= f * G[col, c]
            rhs[r] -= f * rhs[col]
    y = np.empty(m)
    for i in range(m - 1, -1, -1):
        s = rhs[i]
        for c in range(i + 1, m):
            s -= G[i, c] * y[c]
        y[i] = s / G[i, i]
    r2 = 0.0
    for d in range(dim):
        off = 0.0
        for i in range(m):
            off += y[i] * q[i, d]
        center[d] = p[idx[0], d] + off
        r2 += off * off
    return r2


@numba.njit(cache=True, nogil=True)
def _tetrahedron_radii_kernel(p, tets, rb, rc):
    dim = p.shape[1]
    center = np.empty(dim)
    idx = np.empty(4, dtype=np.int64)
    sub = np.empty(4, dtype=np.int64)
    for t in range(tets.shape[0]):
        for k in range(4):
            idx[k] = tets[t, k]
        idx.sort()
        r2 = _circumsphere(p, idx, 4, center)
        rc[t] = np.sqrt(r2)
        # smallest enclosing ball: the smallest candidate ball (on a subset of
        # 2, 3 or 4 vertices) that contains all four vertices
        best = np.inf
        for mask in range(3, 16):
            k = 0
            for v in range(4):
                if mask >> v & 1:
                    sub[k] = idx[v]
                    k += 1
            if k < 2:
                continue
            s2 = _circumsphere(p, sub, k, center)
            if not s2 < best:
                continue
            ok = True
            for v in range(4):
                d2 = 0.0
                for d in range(dim):
                    e = p[idx[v], d] - center[d]
                    d2 += e * e
                if d2 > s2 * (1.0 + 1e-12):
                    ok = False
                    break
            if ok:
                best = s2
        rb[t] = np.sqrt(best)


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
    pts, tri = _prepare(points, triangles, 3, "triangles")
    rb = np.empty(tri.shape[0])
    rc = np.empty(tri.shape[0])
    in_threads(_triangle_radii_kernel, tri.shape[0], pts, tri, _NO_IDS, rb, rc)
    return rb, rc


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
    pts, tets = _prepare(points, tetrahedra, 4, "tetrahedra")
    rb = np.empty(tets.shape[0])
    rc = np.empty(tets.shape[0])
    _tetrahedron_radii_kernel(pts, tets, rb, rc)
    return rb, rc


@numba.njit(cache=True, inline="always")
def _sorted_ids(simp, i, ids, out):
    """Row i of `simp` through `ids` (the caller's vertex numbering), sorted, into `out`."""
    k = simp.shape[1]
    for c in range(k):
        v = ids[simp[i, c]]
        m = c
        while m > 0 and out[m - 1] > v:  # insertion sort of at most 4 values
            out[m] = out[m - 1]
            m -= 1
        out[m] = v


@numba.njit(cache=True, inline="always")
def _before(i, j, r_c, simp, ids, a, b):
    """Tie rule between simplices of equal R_B: R_C descending, then sorted tuple
    (of the vertex numbers ``ids`` when given; rows of `simp` are sorted then)."""
    if r_c[i] != r_c[j]:
        return r_c[i] > r_c[j]
    if ids.shape[0]:
        _sorted_ids(simp, i, ids, a)
        _sorted_ids(simp, j, ids, b)
        for c in range(simp.shape[1]):
            if a[c] != b[c]:
                return a[c] < b[c]
        return i < j
    for c in range(simp.shape[1]):
        if simp[i, c] != simp[j, c]:
            return simp[i, c] < simp[j, c]
    return i < j


@numba.njit(cache=True, nogil=True)
def _settle_ties(perm, ties, r_c, simp, ids):
    """Sort each run of equal R_B in `perm` (given by `ties`) by the tie rule (merge sort)."""
    ka = np.empty(simp.shape[1], dtype=np.int64)
    kb = np.empty(simp.shape[1], dtype=np.int64)
    longest = 0
    for r in range(ties.shape[0]):
        longest = max(longest, ties[r, 1] - ties[r, 0])
    buf = np.empty(longest, dtype=perm.dtype)  # runs are short, the array is not
    for r in range(ties.shape[0]):
        s, e = ties[r, 0], ties[r, 1]
        k = e - s
        width = 1
        while width < k:
            lo = s
            while lo < e:
                mid = min(lo + width, e)
                hi = min(lo + 2 * width, e)
                a, b, o = lo, mid, lo - s
                while a < mid and b < hi:
                    if _before(perm[b], perm[a], r_c, simp, ids, ka, kb):
                        buf[o] = perm[b]
                        b += 1
                    else:
                        buf[o] = perm[a]
                        a += 1
                    o += 1
                while a < mid:
                    buf[o] = perm[a]
                    a += 1
                    o += 1
                while b < hi:
                    buf[o] = perm[b]
                    b += 1
                    o += 1
                lo = hi
            for x in range(s, e):
                perm[x] = buf[x - s]
            width *= 2


def order_from_keys(r_b, r_c, simplices, *, rows_sorted=False, vertex_ids=None):
    """Indices sorting simplices by ``(r_b asc, r_c desc, sorted vertex tuple asc)``.

    One full sort on ``r_b``; only the runs of exactly equal ``r_b`` are then
    sorted by the tie rule, so the result does not depend on the order in
    which the simplices were given. ``vertex_ids`` (n,) int64: the tuples
    compared are those of ``vertex_ids[simplex]`` (the caller's numbering
    of vertices renumbered internally).
    """
    simp = simplices if rows_sorted else np.sort(simplices, axis=1)
    ids = _NO_IDS if vertex_ids is None else np.ascontiguousarray(vertex_ids, dtype=np.int64)
    perm, ties = argsort_nonnegative(r_b, return_ties=True)  # radii are >= 0
    _settle_ties(perm, ties, r_c, np.ascontiguousarray(simp), ids)
    return perm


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
        r_b, r_c = triangle_radii(points, simp)
    elif k == 4:
        r_b, r_c = tetrahedron_radii(points, simp)
    else:
        from .._errors import InvalidInputError
        raise InvalidInputError(
            f"`simplices` must have shape (m, 2), (m, 3) or (m, 4), got {simp.shape}")
    return order_from_keys(r_b, r_c, as_simplices(simp, "simplices", allow_empty=True))


def triangle_order(points, triangles):
    """Shorthand for :func:`simplex_order` on triangles."""
    r_b, r_c = triangle_radii(points, triangles)
    return order_from_keys(r_b, r_c, as_simplices(triangles, "triangles", allow_empty=True))


def sorted_triangle_order(points, triangles, vertex_ids=None):
    """:func:`triangle_order` for trusted input: finite points, rows already sorted.

    The pipelines' dual graphs satisfy this; skipping validation saves two
    full passes over ~13 triangles per point. ``vertex_ids``: see
    :func:`order_from_keys`.
    """
    rb = np.empty(triangles.shape[0])
    rc = np.empty(triangles.shape[0])
    ids = _NO_IDS if vertex_ids is None else np.ascontiguousarray(vertex_ids, dtype=np.int64)
    in_threads(_triangle_radii_kernel, triangles.shape[0], points, triangles, ids, rb, rc)
    return order_from_keys(rb, rc, triangles, rows_sorted=True, vertex_ids=ids)


def engine_sorted_triangle_order(points, triangles, vertex_ids):
    """:func:`sorted_triangle_order` computed by the C++ engine (engine/src/order.cpp).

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
