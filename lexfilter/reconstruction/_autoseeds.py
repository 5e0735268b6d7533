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

from ..core._unionfind import find

__all__ = ["Void", "persistent_voids", "delaunay_radius_values"]


@numba.njit(cache=True)
def _circumcenter3(p, a, b, c, out):
    ux, uy, uz = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1], p[b, 2] - p[a, 2]
    vx, vy, vz = p[c, 0] - p[a, 0], p[c, 1] - p[a, 1], p[c, 2] - p[a, 2]
    wx, wy, wz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    w2 = wx * wx + wy * wy + wz * wz
    if w2 == 0.0:
        return np.inf
    u2 = ux * ux + uy * uy + uz * uz
    v2 = vx * vx + vy * vy + vz * vz
    # (|u|^2 v - |v|^2 u) x w / (2 |w|^2)
    sx, sy, sz = u2 * vx - v2 * ux, u2 * vy - v2 * uy, u2 * vz - v2 * uz
    cx = (sy * wz - sz * wy) / (2.0 * w2)
    cy = (sz * wx - sx * wz) / (2.0 * w2)
    cz = (sx * wy - sy * wx) / (2.0 * w2)
    out[0], out[1], out[2] = p[a, 0] + cx, p[a, 1] + cy, p[a, 2] + cz
    return cx * cx + cy * cy + cz * cz


@numba.njit(cache=True)
def _tet_values(p, tets):
    t = tets.shape[0]
    val = np.empty(t)
    cen = np.empty(3)
    for i in range(t):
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
            r2 = _circumcenter3(p, a, b, c, cen)
            if not np.isfinite(r2):
                r2 = _circumcenter3(p, a, b, d, cen)
            if np.isfinite(r2):
                dx, dy, dz = p[d, 0] - cen[0], p[d, 1] - cen[1], p[d, 2] - cen[2]
                e2 = dx * dx + dy * dy + dz * dz
                ex, ey, ez = p[c, 0] - cen[0], p[c, 1] - cen[1], p[c, 2] - cen[2]
                f2 = ex * ex + ey * ey + ez * ez
                if abs(e2 - r2) <= 1e-9 * r2 and abs(f2 - r2) <= 1e-9 * r2:
                    val[i] = np.sqrt(r2)
                    continue
            val[i] = np.inf
    return val


@numba.njit(cache=True)
def _triangle_values(p, tri, edges, opp, tet_val, n_tets):
    f = tri.shape[0]
    val = np.empty(f)
    cen = np.empty(3)
    for e in range(f):
        r2 = _circumcenter3(p, tri[e, 0], tri[e, 1], tri[e, 2], cen)
        attached = not np.isfinite(r2)
        if not attached:
            for s in range(2):
                d = opp[e, s]
                if d < 0:
                    continue
                dx, dy, dz = p[d, 0] - cen[0], p[d, 1] - cen[1], p[d, 2] - cen[2]
                if dx * dx + dy * dy + dz * dz < r2:
                    attached = True
        if attached:
            u, v = edges[e, 0], edges[e, 1]
            tu = tet_val[u]
            tv = np.inf if v == n_tets else tet_val[v]
            val[e] = min(tu, tv)
        else:
            val[e] = np.sqrt(r2)
    return val


def delaunay_radius_values(points, tetrahedra, dual):
    """Filtration values of tetrahedra and triangles (Delaunay radius).

    Returns
    -------
    tet_values : (t,) float64
        Circumradius; ``inf`` for flat non-cocircular tetrahedra.
    triangle_values : (f,) float64
    """
    tv = _tet_values(points, tetrahedra)
    fv = _triangle_values(points, dual.triangles, dual.dual_edges, dual.opposite, tv, dual.n_tets)
    return tv, fv


@numba.njit(cache=True)
def _elder_rule(edges, order_desc, edge_val, birth, fatness, birth_tet, n_vertices):
    """One union-find pass in decreasing order; returns every death and, for each
    dying component, where its members sit in a linked list of all vertices.

    Members are kept as linked lists (``nxt``) concatenated on each union, so
    the members of a component at the moment it dies are the ``size`` entries
    from its ``head``: later unions append whole lists at the ends and never
    split that run.
    """
    parent = np.arange(n_vertices)
    head = np.arange(n_vertices).astype(np.int32)
    tail = np.arange(n_vertices).astype(np.int32)
    nxt = np.full(n_vertices, -1, dtype=np.int32)
    size = np.ones(n_vertices, dtype=np.int32)
    n = order_desc.shape[0]
    dead_tet = np.empty(n_vertices, dtype=np.int64)
    dead_birth = np.empty(n_vertices)
    dead_death = np.empty(n_vertices)
    dead_head = np.empty(n_vertices, dtype=np.int64)
    dead_size = np.empty(n_vertices, dtype=np.int64)
    k = 0
    for idx in range(n):
        e = order_desc[idx]
        ru = find(parent, edges[e, 0])
        rv = find(parent, edges[e, 1])
        if ru == rv:
            continue
        # the younger (smaller birth) dies; equal births (cospherical input): the
        # thinner birth tetrahedron dies, so a void is represented by a fat, central
        # tetrahedron rather than a sliver at the surface; then the larger index
        bu, bv = birth[ru], birth[rv]
        if bu < bv or (bu == bv and (fatness[birth_tet[ru]] < fatness[birth_tet[rv]] or (
                fatness[birth_tet[ru]] == fatness[birth_tet[rv]]
                and birth_tet[ru] > birth_tet[rv]))):
            ru, rv = rv, ru
        dead_tet[k] = birth_tet[rv]
        dead_birth[k] = birth[rv]
        dead_death[k] = edge_val[e]
        dead_head[k] = head[rv]
        dead_size[k] = size[rv]
        k += 1
        parent[rv] = ru
        nxt[tail[ru]] = head[rv]
        tail[ru] = tail[rv]
        size[ru] += size[rv]
    return dead_tet[:k], dead_birth[:k], dead_death[:k], dead_head[:k], dead_size[:k], nxt


@numba.njit(cache=True)
def _walk_list(nxt, start, count):
    out = np.empty(count, dtype=np.int64)
    x = start
    for i in range(count):
        out[i] = x
        x = nxt[x]
    return out


@numba.njit(cache=True)
def _volumes(p, tets):
    out = np.empty(tets.shape[0])
    for i in range(tets.shape[0]):
        a, b, c, d = tets[i, 0], tets[i, 1], tets[i, 2], tets[i, 3]
        ux, uy, uz = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1], p[b, 2] - p[a, 2]
        vx, vy, vz = p[c, 0] - p[a, 0], p[c, 1] - p[a, 1], p[c, 2] - p[a, 2]
        wx, wy, wz = p[d, 0] - p[a, 0], p[d, 1] - p[a, 1], p[d, 2] - p[a, 2]
        out[i] = abs(ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx)
                     + uz * (vx * wy - vy * wx)) / 6.0
    return out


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
    birth = np.empty(t + 1)
    birth[:t] = tv
    birth[t] = np.inf
    birth_tet = np.arange(t + 1, dtype=np.int64)
    edges = dual.dual_edges
    # flat tetrahedra with no circumsphere are outside: join them to infinity first
    order_desc = np.argsort(-fv)
    pre = np.flatnonzero(~np.isfinite(tv))
    if pre.size:
        extra = np.empty((pre.size, 2), dtype=np.int64)
        extra[:, 0] = pre
        extra[:, 1] = t
        edges = np.vstack([edges, extra])
        fv = np.concatenate([fv, np.full(pre.size, np.inf)])
        order_desc = np.concatenate([np.arange(dual.triangles.shape[0], edges.shape[0]), order_desc])
        birth[pre] = -np.inf  # never the elder against infinity
    fat = np.empty(t + 1)
    fat[:t] = _volumes(points, tetrahedra)
    fat[t] = np.inf
    dt, db, dd, dh, dn, nxt = _elder_rule(edges, order_desc, fv, birth, fat, birth_tet, t + 1)
    keep = np.isfinite(db) & (dd > 0)
    dt, db, dd, dh, dn = dt[keep], db[keep], dd[keep], dh[keep], dn[keep]
    ratio = db / dd
    if ratio.size > top:  # only the few most persistent are wanted: no full sort
        cand = np.argpartition(-ratio, top - 1)[:top]
        cut = ratio[cand].min()
        cand = np.flatnonzero(ratio >= cut)  # keep every tie at the cut
        dt, db, dd, dh, dn, ratio = dt[cand], db[cand], dd[cand], dh[cand], dn[cand], ratio[cand]
    best = np.lexsort((dt, -ratio))[:top]

    def members(start, count):
        m = _walk_list(nxt, start, count)
        return np.sort(m[m < t])  # the infinite vertex never dies, but be safe

    return [Void(int(dt[i]), float(db[i]), float(dd[i]), float(ratio[i]),
                 functools.partial(members, int(dh[i]), int(dn[i]))) for i in best]
