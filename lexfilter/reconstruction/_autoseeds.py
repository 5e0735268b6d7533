"""Automatic inside seeds: the most persistent enclosed voids (DESIGN §5).

The inside of a sampled closed object is an enclosed void of the Delaunay
(alpha) filtration that lives long. By Alexander duality the 2-dimensional
persistence of the filtration is the 0-dimensional persistence of the dual
graph processed in *decreasing* order, which is one union-find pass:

- a tetrahedron is born at its circumradius (the infinite vertex at ``inf``);
- a triangle enters at its Delaunay radius: its circumradius if its smallest
  circumsphere contains neither opposite vertex, otherwise ("attached") the
  smaller value of its two tetrahedra;
- when a triangle joins two components the younger (smaller birth) dies
  (elder rule); persistence is the scale-free ratio birth / death.

Exactly flat tetrahedra have no circumsphere; a flat tetrahedron on
cocircular points gets the circle's radius, any other flat one (only possible
on the hull) belongs to the outside and is merged with the infinite vertex
up front, so it cannot pose as an infinitely persistent void.
"""

import dataclasses
import functools

import numba
import numpy as np

from ..core._kernels import argsort_nonnegative, in_threads
from ..core._unionfind import load_block, packed_find

__all__ = ["Void", "persistent_voids", "delaunay_radius_values"]


@numba.njit(cache=True, inline="always")
def _circumcenter3(p, a, b, c):
    """Circumcentre (x, y, z) of triangle abc and its squared radius (inf if flat)."""
    ux, uy, uz = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1], p[b, 2] - p[a, 2]
    vx, vy, vz = p[c, 0] - p[a, 0], p[c, 1] - p[a, 1], p[c, 2] - p[a, 2]
    wx, wy, wz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    w2 = wx * wx + wy * wy + wz * wz
    if w2 == 0.0:
        return 0.0, 0.0, 0.0, np.inf
    u2 = ux * ux + uy * uy + uz * uz
    v2 = vx * vx + vy * vy + vz * vz
    # (|u|^2 v - |v|^2 u) x w / (2 |w|^2)
    sx, sy, sz = u2 * vx - v2 * ux, u2 * vy - v2 * uy, u2 * vz - v2 * uz
    cx = (sy * wz - sz * wy) / (2.0 * w2)
    cy = (sz * wx - sx * wz) / (2.0 * w2)
    cz = (sx * wy - sy * wx) / (2.0 * w2)
    return p[a, 0] + cx, p[a, 1] + cy, p[a, 2] + cz, cx * cx + cy * cy + cz * cz


@numba.njit(cache=True, nogil=True)
def _tet_values(lo, hi, p, tets, val):
    """Circumradius of tetrahedra lo..hi-1 into `val` (rows independent: see in_threads)."""
    for i in range(lo, hi):
        a, b, c, d = tets[i, 0], tets[i, 1], tets[i, 2], tets[i, 3]
        ux, uy, uz = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1], p[b, 2] - p[a, 2]
        vx, vy, vz = p[c, 0] - p[a, 0], p[c, 1] - p[a, 1], p[c, 2] - p[a, 2]
        wx, wy, wz = p[d, 0] - p[a, 0], p[d, 1] - p[a, 1], p[d, 2] - p[a, 2]
        det = ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx)
        u2 = ux * ux + uy * uy + uz * uz
        v2 = vx * vx + vy * vy + vz * vz
        w2 = wx * wx + wy * wy + wz * wz
        scale = np.sqrt(u2 * v2 * w2)
        if abs(det) > 1e-12 * scale:
            # Cramer on 2 q.x = |q|^2 for q in {u, v, w}
            cx = (u2 * (vy * wz - vz * wy) - uy * (v2 * wz - vz * w2) + uz * (v2 * wy - vy * w2)) / (2 * det)
            cy = (ux * (v2 * wz - vz * w2) - u2 * (vx * wz - vz * wx) + uz * (vx * w2 - v2 * wx)) / (2 * det)
            cz = (ux * (vy * w2 - v2 * wy) - uy * (vx * w2 - v2 * wx) + u2 * (vx * wy - vy * wx)) / (2 * det)
            val[i] = np.sqrt(cx * cx + cy * cy + cz * cz)
        else:
            # flat: finite only if the fourth point is on the circle of the others
            x, y, z, r2 = _circumcenter3(p, a, b, c)
            if not np.isfinite(r2):
                x, y, z, r2 = _circumcenter3(p, a, b, d)
            val[i] = np.inf
            if np.isfinite(r2):
                dx, dy, dz = p[d, 0] - x, p[d, 1] - y, p[d, 2] - z
                e2 = dx * dx + dy * dy + dz * dz
                ex, ey, ez = p[c, 0] - x, p[c, 1] - y, p[c, 2] - z
                f2 = ex * ex + ey * ey + ez * ez
                if abs(e2 - r2) <= 1e-9 * r2 and abs(f2 - r2) <= 1e-9 * r2:
                    val[i] = np.sqrt(r2)


@numba.njit(cache=True, nogil=True)
def _triangle_values(lo, hi, p, tri, edges, opp, tet_val, n_tets, val):
    """Delaunay radius of triangles lo..hi-1 into `val` (rows independent: see in_threads)."""
    for e in range(lo, hi):
        x, y, z, r2 = _circumcenter3(p, tri[e, 0], tri[e, 1], tri[e, 2])
        attached = not np.isfinite(r2)
        if not attached:
            for s in range(2):
                d = opp[e, s]
                if d < 0:
                    continue
                dx, dy, dz = p[d, 0] - x, p[d, 1] - y, p[d, 2] - z
                if dx * dx + dy * dy + dz * dz < r2:
                    attached = True
        if attached:
            u, v = edges[e, 0], edges[e, 1]
            tu = tet_val[u]
            tv = np.inf if v == n_tets else tet_val[v]
            val[e] = min(tu, tv)
        else:
            val[e] = np.sqrt(r2)


def delaunay_radius_values(points, tetrahedra, dual):
    """Filtration values of tetrahedra and triangles (Delaunay radius).

    Returns
    -------
    tet_values : (t,) float64
        Circumradius; ``inf`` for flat non-cocircular tetrahedra.
    triangle_values : (f,) float64
    """
    tv = np.empty(tetrahedra.shape[0])
    in_threads(_tet_values, tv.shape[0], points, tetrahedra, tv)
    fv = np.empty(dual.triangles.shape[0])
    in_threads(_triangle_values, fv.shape[0], points, dual.triangles, dual.dual_edges,
               dual.opposite, tv, dual.n_tets, fv)
    return tv, fv


_BLOCK = 512


@numba.njit(cache=True, nogil=True)
def _walk_list(nxt, start, count):
    out = np.empty(count, dtype=np.int64)
    x = start
    for i in range(count):
        out[i] = x
        x = nxt[x]
    return out


@numba.njit(cache=True, inline="always")
def _fatness(p, tets, i):
    """Volume of tetrahedron i (``inf`` for the infinite vertex): read only to
    break equal births, so computed then rather than for every tetrahedron."""
    if i >= tets.shape[0]:
        return np.inf
    a, b, c, d = tets[i, 0], tets[i, 1], tets[i, 2], tets[i, 3]
    ux, uy, uz = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1], p[b, 2] - p[a, 2]
    vx, vy, vz = p[c, 0] - p[a, 0], p[c, 1] - p[a, 1], p[c, 2] - p[a, 2]
    wx, wy, wz = p[d, 0] - p[a, 0], p[d, 1] - p[a, 1], p[d, 2] - p[a, 2]
    return abs(ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx)
               + uz * (vx * wy - vy * wx)) / 6.0


@dataclasses.dataclass(frozen=True)
class Void:
    """An enclosed void of the Delaunay filtration.

    Attributes
    ----------
    tetrahedron : int
        Its oldest tetrahedron (largest circumradius), used as the seed.
    birth, death : float
        Filtration values (lengths) at which it appears and fills up.
    persistence : float
        ``birth / death`` (scale-free, >= 1).

    Methods
    -------
    members()
        The tetrahedra of the void just before it fills up (recorded during
        the pass as a run of a linked list): the inside seeds of the automatic closed reconstruction.
        A single tetrahedron would not do on (nearly) cospherical input,
        where every circumradius ties up to rounding and the "oldest" may be
        a sliver at the surface.
    """

    tetrahedron: int
    birth: float
    death: float
    persistence: float
    members: object = dataclasses.field(default=None, repr=False, compare=False)


# columns of the per-root rows: one 32-byte row (one cache line) per root;
# births as the int64 view of their double, which orders like the double for
# the values met here (>= 0, inf, or -inf)
_BIRTH, _TET, _HEAD, _TAIL = 0, 1, 2, 3


@numba.njit(cache=True, nogil=True)
def _elder_rule(edges, order, pre, infinite, edge_val, p, tets, parent, root, nxt, dead,
                dead_value):
    """One union-find pass in decreasing order; records every death and, for each
    dying component, where its members sit in a linked list of all vertices.

    ``order`` is ascending and visited from its end; the tetrahedra in ``pre``
    are joined to ``infinite`` first (value inf). Work arrays come from the
    caller (NumPy allocations get transparent huge pages): ``parent`` (n,)
    int32 all -1 (a root holds minus its size, so the packed form's
    ``packed_find`` applies); ``root`` (n, 4) int64 rows
    (birth bits, birth tetrahedron, head, tail), ``nxt`` = -1. Death k is
    ``dead[k] = (birth bits, tetrahedron, head, size)`` and ``dead_value[k]``.
    Points ``p`` and ``tets`` give the volumes that break equal births.
    Returns the number of deaths.

    Members are kept as linked lists (``nxt``), the elder's list first, so the
    members of a component at the moment it dies are the ``size`` entries
    from its ``head``: later unions append whole lists at the ends and never
    split that run. Union by size keeps the trees shallow; the elder's row
    moves to whichever root survives. Edges are handled in blocks whose
    endpoints and parents are loaded first (independent loads, many cache
    misses in flight), as in the min cut.
    """
    k = 0
    for i in range(pre.shape[0]):
        ru, rv = packed_find(parent, pre[i]), packed_find(parent, infinite)
        k = _link(ru, rv, np.inf, p, tets, parent, root, nxt, dead, dead_value, k)
    m = order.shape[0]
    be = np.empty(_BLOCK, dtype=np.int64)
    bu = np.empty(_BLOCK, dtype=np.int64)
    bv = np.empty(_BLOCK, dtype=np.int64)
    pu = np.empty(_BLOCK, dtype=np.int64)
    pv = np.empty(_BLOCK, dtype=np.int64)
    hi = m
    while hi > 0:
        lo = max(hi - _BLOCK, 0)
        cnt = hi - lo
        load_block(order, hi, cnt, edges, parent, be, bu, bv, pu, pv)
        for j in range(cnt):
            ru = packed_find(parent, bu[j])
            rv = packed_find(parent, bv[j])
            if ru != rv:  # the edge's value is only read when it kills
                k = _link(ru, rv, edge_val[be[j]], p, tets, parent, root, nxt, dead,
                          dead_value, k)
        hi = lo
    return k


@numba.njit(cache=True, inline="always")
def _link(ru, rv, value, p, tets, parent, root, nxt, dead, dead_value, k):
    """Unite two distinct roots: the younger dies (record it), the elder's row survives."""
    if ru == rv:
        return k
    # the younger (smaller birth) dies; equal births (cospherical input): the
    # thinner birth tetrahedron dies, so a void is represented by a fat, central
    # tetrahedron rather than a sliver at the surface; then the larger index
    bu, bv = root[ru, _BIRTH], root[rv, _BIRTH]
    young_u = bu < bv
    if bu == bv:
        tu, tv = root[ru, _TET], root[rv, _TET]
        fu, fv = _fatness(p, tets, tu), _fatness(p, tets, tv)
        young_u = fu < fv or (fu == fv and tu > tv)
    old, young = (rv, ru) if young_u else (ru, rv)
    dead[k, 0] = root[young, _BIRTH]
    dead[k, 1] = root[young, _TET]
    dead[k, 2] = root[young, _HEAD]
    dead[k, 3] = -parent[young]
    dead_value[k] = value
    nxt[root[old, _TAIL]] = root[young, _HEAD]  # the elder's members first
    birth, tet = root[old, _BIRTH], root[old, _TET]
    first, last = root[old, _HEAD], root[young, _TAIL]
    if parent[ru] > parent[rv]:  # ru is the smaller tree
        ru, rv = rv, ru
    parent[ru] += parent[rv]
    parent[rv] = ru
    root[ru, _BIRTH], root[ru, _TET], root[ru, _HEAD], root[ru, _TAIL] = birth, tet, first, last
    return k + 1


@numba.njit(cache=True, nogil=True)
def _singletons(lo, hi, birth_bits, parent, root, nxt):
    """Vertices lo..hi-1 as singleton components (one pass instead of four column fills)."""
    for i in range(lo, hi):
        parent[i] = -1
        root[i, _BIRTH] = birth_bits[i]
        root[i, _TET] = root[i, _HEAD] = root[i, _TAIL] = i
        nxt[i] = -1


def _deaths(edges, edge_values, tet_values, points, tetrahedra):
    """Every death of the decreasing union-find pass over the dual graph.

    Vertices ``0 .. t-1`` are born at ``tet_values`` (flat ones, ``inf``, go
    to the infinite vertex ``t`` first); ``edges`` enter at ``edge_values``,
    largest first, ties by larger index first. Returns ``(tet, birth, death,
    head, size, nxt)``: per death the dying component's birth tetrahedron and
    values, and its members as ``size`` links of ``nxt`` from ``head``.
    """
    t = tet_values.shape[0]
    n = t + 1
    birth = np.empty(n)
    birth[:t] = tet_values
    birth[t] = np.inf
    pre = np.flatnonzero(~np.isfinite(tet_values))
    birth[pre] = -np.inf  # never the elder against infinity
    order = argsort_nonnegative(edge_values)  # visited from the end: decreasing
    parent = np.empty(n, dtype=np.int32)
    root = np.empty((n, 4), dtype=np.int64)
    nxt = np.empty(n, dtype=np.int64)
    in_threads(_singletons, n, birth.view(np.int64), parent, root, nxt)
    dead = np.empty((n, 4), dtype=np.int64)
    dead_value = np.empty(n)
    k = _elder_rule(edges, order, pre, t, edge_values, points, tetrahedra, parent, root, nxt,
                    dead, dead_value)
    dead = dead[:k]
    return (dead[:, 1], np.ascontiguousarray(dead[:, 0]).view(np.float64), dead_value[:k],
            dead[:, 2], dead[:, 3], nxt)


def persistent_voids(points, tetrahedra, dual, *, values=None, top=16):
    """Enclosed voids of the Delaunay filtration, most persistent first.

    Parameters
    ----------
    points : (n, 3) float64
    tetrahedra : (t, 4) int64
    dual : DualGraph
    values : tuple, optional
        ``(tet_values, triangle_values)`` if already computed.
    top : int
        How many voids to return.

    Returns
    -------
    list of Void
    """
    tv, fv = values if values is not None else delaunay_radius_values(points, tetrahedra, dual)
    t = dual.n_tets
    dt, db, dd, dh, dn, nxt = _deaths(dual.dual_edges, fv, tv, points, tetrahedra)
    keep = np.isfinite(db) & (dd > 0)
    dt, db, dd, dh, dn = dt[keep], db[keep], dd[keep], dh[keep], dn[keep]
    ratio = db / dd
    if ratio.size > top:  # only the few most persistent are wanted: no full sort
        cand = np.argpartition(-ratio, top - 1)[:top]
        cut = ratio[cand].min()
        cand = np.flatnonzero(ratio >= cut)  # keep every tie at the cut
        dt, db, dd, dh, dn, ratio = dt[cand], db[cand], dd[cand], dh[cand], dn[cand], ratio[cand]
    best = np.lexsort((dt, -ratio))[:top]

    return [Void(int(dt[i]), float(db[i]), float(dd[i]), float(ratio[i]),
                 functools.partial(_members, nxt, t, int(dh[i]), int(dn[i]))) for i in best]


def _members(nxt, t, start, count):
    """Sorted tetrahedra of a void: ``count`` links of ``nxt`` from ``start``
    (module level, so that voids, and a Reconstructor keeping them, pickle)."""
    m = _walk_list(nxt, start, count)
    mask = np.zeros(t + 1, dtype=bool)  # sorted without a sort (millions of members)
    mask[m] = True
    return np.flatnonzero(mask[:t])  # the infinite vertex never dies, but be safe
