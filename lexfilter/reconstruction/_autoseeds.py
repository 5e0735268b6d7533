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
from ..geometry._dual import face_triangle, triangle_offsets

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
        The sorted tetrahedra of the void just before it fills up (a fresh
        int32 array at each call): the inside seeds of the automatic closed
        reconstruction. A single
        tetrahedron would not do on (nearly) cospherical input, where every
        circumradius ties up to rounding and the "oldest" may be a sliver at
        the surface.
    """

    tetrahedron: int
    birth: float
    death: float
    persistence: float
    members: object = dataclasses.field(default=None, repr=False, compare=False)


@numba.njit(cache=True, nogil=True)
def _elder_rule(edges, order, pre, infinite, birth, p, tets, parent, dead):
    """One union-find pass in decreasing order; records every death.

    ``order`` is ascending and visited from its end; the vertices in ``pre``
    are joined to ``infinite`` first (value inf, edge -1). ``parent`` (n,)
    int32 comes in holding every vertex's root code (:func:`_birth_codes`;
    allocated by the caller: NumPy allocations get transparent huge pages).
    Death k is ``dead[k] = (vertex, edge)``, the dying component's eldest
    vertex and the edge that killed it. Points ``p`` and ``tets`` give the
    volumes that break equal births. Returns the number of deaths.

    The younger root is always linked under the elder, so a component's root
    *is* its eldest vertex and a link reads nothing but the two births (no
    per-root rows, no member lists: the members of the few voids wanted are
    found afterwards, :class:`_VoidMembers`). Linking by age is linking by a
    priority unrelated to the trees' shapes, which with path halving keeps
    them shallow. Edges are handled in blocks whose endpoints and parents
    are loaded first (independent loads, many cache misses in flight), as in
    the min cut.
    """
    k = 0
    for i in range(pre.shape[0]):
        ru, rv = packed_find(parent, pre[i]), packed_find(parent, infinite)
        k = _link(ru, rv, -1, birth, p, tets, parent, dead, k)
    m = order.shape[0]
    be = np.empty(_BLOCK, dtype=np.int64)
    bu = np.empty(_BLOCK, dtype=np.int32)
    bv = np.empty(_BLOCK, dtype=np.int32)
    pu = np.empty(_BLOCK, dtype=np.int32)
    pv = np.empty(_BLOCK, dtype=np.int32)
    hi = m
    while hi > 0:
        lo = max(hi - _BLOCK, 0)
        cnt = hi - lo
        load_block(order, hi, cnt, edges, parent, be, bu, bv, pu, pv)
        for j in range(cnt):
            ru = packed_find(parent, bu[j])
            rv = packed_find(parent, bv[j])
            if ru != rv:
                k = _link(ru, rv, be[j], birth, p, tets, parent, dead, k)
        hi = lo
    return k


@numba.njit(cache=True, inline="always")
def _link(ru, rv, e, birth, p, tets, parent, dead, k):
    """Unite two distinct roots: the younger dies (record it) and goes under the elder."""
    if ru == rv:
        return k
    # a root's code orders like its birth (see _birth_codes): equal codes only
    # are settled on the exact births. The younger (smaller birth) dies; equal
    # births (cospherical input): the thinner birth tetrahedron dies, so a
    # void is represented by a fat, central tetrahedron rather than a sliver
    # at the surface; then the larger index
    cu, cv = parent[ru], parent[rv]
    young_u = cu > cv
    if cu == cv:
        bu, bv = birth[ru], birth[rv]
        young_u = bu < bv
        if bu == bv:
            fu, fv = _fatness(p, tets, ru), _fatness(p, tets, rv)
            young_u = fu < fv or (fu == fv and ru > rv)
    old, young = (rv, ru) if young_u else (ru, rv)
    dead[k, 0] = young
    dead[k, 1] = e
    parent[young] = old
    return k + 1


def _birth_codes(birth):
    """Packed-root codes (negative int32) that order like the births, reversed.

    A root's code is ``-1 - b`` with ``b`` the bits of its birth rounded to
    float32 (-inf as 0), which never decreases with the birth; so the link
    decides from the two codes it has already loaded, and reads the exact
    births only when the codes are equal.
    """
    with np.errstate(over="ignore"):  # beyond float32: inf, still in order
        b = birth.astype(np.float32)
    np.maximum(b, 0.0, out=b)  # -inf (flat tetrahedra, joined up front) as 0
    b += 0.0  # and -0.0 as +0.0: the sign bit would make the code positive
    bits = b.view(np.int32)
    np.subtract(-1, bits, out=bits)
    return bits


def _elder_pass(edges, edge_values, tet_values, points, tetrahedra):
    """Every death of the decreasing union-find pass over the dual graph.

    Vertices ``0 .. t-1`` are born at ``tet_values`` (flat ones, ``inf``, go
    to the infinite vertex ``t`` first); ``edges`` enter at ``edge_values``,
    largest first, ties by larger index first. Returns ``(dead, birth)``:
    ``dead[k] = (tet, edge)``, the dying component's birth tetrahedron and
    the edge that killed it (``-1`` for the flat tetrahedra joined to the
    infinite vertex up front), and the births per dual vertex.
    """
    t = tet_values.shape[0]
    n = t + 1
    birth = np.empty(n)
    birth[:t] = tet_values
    birth[t] = np.inf
    pre = np.flatnonzero(~np.isfinite(tet_values))
    birth[pre] = -np.inf  # never the elder against infinity
    order = argsort_nonnegative(edge_values)  # visited from the end: decreasing
    parent = _birth_codes(birth)
    dead = np.empty((n, 2), dtype=np.int64)
    k = _elder_rule(edges, order, pre, t, birth, points, tetrahedra, parent, dead)
    return dead[:k], birth


def _deaths(edges, edge_values, tet_values, points, tetrahedra):
    """:func:`_elder_pass` as ``(tet, birth, death value, edge)`` per death."""
    dead, birth = _elder_pass(edges, edge_values, tet_values, points, tetrahedra)
    tet, edge = dead[:, 0], dead[:, 1]
    value = np.full(tet.shape[0], np.inf)
    value[edge >= 0] = edge_values[edge[edge >= 0]]
    return tet, birth[tet], value, edge


@numba.njit(cache=True, nogil=True)
def _ratios(lo, hi, dead, birth, edge_values, out):
    """Persistence ``birth / death`` of deaths lo..hi-1 into ``out``; ``-inf`` for
    those that are no void (infinite birth: flat; zero death value) (rows
    independent: see in_threads). One pass instead of a gather per column."""
    for i in range(lo, hi):
        b = birth[dead[i, 0]]
        e = dead[i, 1]
        d = edge_values[e] if e >= 0 else np.inf
        out[i] = b / d if np.isfinite(b) and d > 0 else -np.inf


@numba.njit(cache=True, nogil=True)
def _flood(nbrs, start, values, tet, edge, inside, queue):
    """Mark in ``inside`` the tetrahedra joined to ``tet`` by triangles the pass
    met before ``edge`` (larger value, or equal value and larger index); the
    hull is never crossed (a dying component never holds the infinite vertex).
    They are also the first entries of ``queue`` (breadth first); returns
    their number."""
    dv = values[edge]
    inside[tet] = True
    queue[0] = tet
    head, tail = 0, 1
    while head < tail:
        x = queue[head]
        head += 1
        for k in range(4):
            y = nbrs[x, k]
            if y < 0 or inside[y]:
                continue
            e = face_triangle(nbrs, start, x, k)
            w = values[e]
            if w > dv or (w == dv and e > edge):
                inside[y] = True
                queue[tail] = y
                tail += 1
    return tail


class _VoidMembers:
    """The members of voids of one pass: a flood fill from the birth
    tetrahedron through the triangles met before the death."""

    def __init__(self, neighbors, triangle_values):
        self.neighbors = neighbors
        self.triangle_values = triangle_values
        self._start = triangle_offsets(neighbors)
        self._inside = np.zeros(neighbors.shape[0], dtype=bool)  # kept all False between calls
        self._queue = np.empty(neighbors.shape[0], dtype=np.int64)

    def __call__(self, tet, edge):
        count = _flood(self.neighbors, self._start, self.triangle_values, tet, edge,
                       self._inside, self._queue)
        if 32 * count < self._inside.shape[0]:  # a small void: sort its few members
            m = np.sort(self._queue[:count])
        else:  # sorted without a sort (millions of members)
            m = np.flatnonzero(self._inside)
        self._inside[m] = False
        return m


def _copy_of(members):
    """A void's members (module level, so voids, and a Reconstructor keeping them, pickle)."""
    return members.copy()


def persistent_voids(points, tetrahedra, neighbors, dual, *, values=None, top=16):
    """Enclosed voids of the Delaunay filtration, most persistent first.

    Parameters
    ----------
    points : (n, 3) float64
    tetrahedra, neighbors : (t, 4) int64
        The tetrahedralisation ``dual`` was built from (the void members are
        found by walking it).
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
    dead, birth = _elder_pass(dual.dual_edges, fv, tv, points, tetrahedra)
    ratio = np.empty(dead.shape[0])
    in_threads(_ratios, ratio.shape[0], dead, birth, fv, ratio)
    cand = np.flatnonzero(ratio > -np.inf)
    if cand.size > top:  # only the few most persistent are wanted: no full sort
        part = np.argpartition(-ratio, top - 1)[:top]
        cand = np.flatnonzero(ratio >= ratio[part].min())  # keep every tie at the cut
    dt, de, ratio = dead[cand, 0], dead[cand, 1], ratio[cand]
    db, dd = birth[dt], fv[de]
    best = np.lexsort((dt, -ratio))[:top]
    # members now, stored as int32: a lazy flood fill would keep the
    # neighbours and triangle values alive as long as the result is kept
    members = _VoidMembers(np.ascontiguousarray(neighbors, dtype=np.int64), fv)
    small = np.int32 if dual.n_tets < 2**31 else np.int64
    return [Void(int(dt[i]), float(db[i]), float(dd[i]), float(ratio[i]),
                 functools.partial(_copy_of, members(int(dt[i]), int(de[i])).astype(small)))
            for i in best]
