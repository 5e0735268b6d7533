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

The pipelines take the voids from the C++ engine (engine/src/voids.cpp,
:func:`voids_from_engine`). The NumPy functions here are its reference, with
the same arithmetic and tie rules, kept as the oracle the engine is tested
against (tests/test_autoseeds.py); they are plain and slow (the elder rule is
a Python loop).
"""

import dataclasses
import functools

import numpy as np

__all__ = ["Void", "persistent_voids", "delaunay_radius_values", "voids_from_engine"]


def _circumcenters3(p, a, b, c):
    """Circumcentres (k, 3) of triangles abc and their squared radii (inf if flat)."""
    u = p[b] - p[a]
    v = p[c] - p[a]
    ux, uy, uz = u[:, 0], u[:, 1], u[:, 2]
    vx, vy, vz = v[:, 0], v[:, 1], v[:, 2]
    wx, wy, wz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    w2 = wx * wx + wy * wy + wz * wz
    u2 = ux * ux + uy * uy + uz * uz
    v2 = vx * vx + vy * vy + vz * vz
    # (|u|^2 v - |v|^2 u) x w / (2 |w|^2)
    sx, sy, sz = u2 * vx - v2 * ux, u2 * vy - v2 * uy, u2 * vz - v2 * uz
    with np.errstate(divide="ignore", invalid="ignore"):
        cx = (sy * wz - sz * wy) / (2.0 * w2)
        cy = (sz * wx - sx * wz) / (2.0 * w2)
        cz = (sx * wy - sy * wx) / (2.0 * w2)
    centre = np.c_[p[a, 0] + cx, p[a, 1] + cy, p[a, 2] + cz]
    r2 = np.where(w2 == 0.0, np.inf, cx * cx + cy * cy + cz * cz)
    return centre, r2


def _sq(p, d, centre):
    e = p[d] - centre
    return e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1] + e[:, 2] * e[:, 2]


def _tet_values(p, tets):
    a, b, c, d = tets[:, 0], tets[:, 1], tets[:, 2], tets[:, 3]
    u, v, w = p[b] - p[a], p[c] - p[a], p[d] - p[a]
    ux, uy, uz = u[:, 0], u[:, 1], u[:, 2]
    vx, vy, vz = v[:, 0], v[:, 1], v[:, 2]
    wx, wy, wz = w[:, 0], w[:, 1], w[:, 2]
    det = ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx) + uz * (vx * wy - vy * wx)
    u2 = ux * ux + uy * uy + uz * uz
    v2 = vx * vx + vy * vy + vz * vz
    w2 = wx * wx + wy * wy + wz * wz
    fat = np.abs(det) > 1e-12 * np.sqrt(u2 * v2 * w2)
    val = np.full(tets.shape[0], np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        # Cramer on 2 q.x = |q|^2 for q in {u, v, w}
        cx = (u2 * (vy * wz - vz * wy) - uy * (v2 * wz - vz * w2) + uz * (v2 * wy - vy * w2)) / (2 * det)
        cy = (ux * (v2 * wz - vz * w2) - u2 * (vx * wz - vz * wx) + uz * (vx * w2 - v2 * wx)) / (2 * det)
        cz = (ux * (vy * w2 - v2 * wy) - uy * (vx * w2 - v2 * wx) + u2 * (vx * wy - vy * wx)) / (2 * det)
    val[fat] = np.sqrt(cx * cx + cy * cy + cz * cz)[fat]
    flat = np.flatnonzero(~fat)
    if flat.size:  # finite only if the fourth point is on the circle of the others
        fa, fb, fc, fd = (tets[flat, k] for k in range(4))
        centre, r2 = _circumcenters3(p, fa, fb, fc)
        redo = ~np.isfinite(r2)
        if redo.any():
            centre[redo], r2[redo] = _circumcenters3(p, fa[redo], fb[redo], fd[redo])
        e2, f2 = _sq(p, fd, centre), _sq(p, fc, centre)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(r2) & (np.abs(e2 - r2) <= 1e-9 * r2) & (np.abs(f2 - r2) <= 1e-9 * r2)
        val[flat[ok]] = np.sqrt(r2[ok])
    return val


def delaunay_radius_values(points, tetrahedra, dual):
    """Filtration values of tetrahedra and triangles (Delaunay radius), NumPy reference.

    Returns
    -------
    tet_values : (t,) float64
        Circumradius; ``inf`` for flat non-cocircular tetrahedra.
    triangle_values : (f,) float64
    """
    p = np.ascontiguousarray(points, dtype=np.float64)
    tv = _tet_values(p, np.asarray(tetrahedra, dtype=np.int64))
    tri = np.asarray(dual.triangles, dtype=np.int64)
    centre, r2 = _circumcenters3(p, tri[:, 0], tri[:, 1], tri[:, 2])
    attached = ~np.isfinite(r2)
    for s in range(2):
        d = np.asarray(dual.opposite[:, s], dtype=np.int64)
        has = d >= 0
        inside = np.zeros(tri.shape[0], dtype=bool)
        inside[has] = _sq(p, d[has], centre[has]) < r2[has]
        attached |= inside
    u, v = dual.dual_edges[:, 0], dual.dual_edges[:, 1]
    tu = tv[u]
    tw = np.where(v == dual.n_tets, np.inf, tv[np.minimum(v, dual.n_tets - 1)])
    fv = np.where(attached, np.where(tw < tu, tw, tu), np.sqrt(np.where(attached, 0.0, r2)))
    return tv, fv


def _volumes(p, tets, ids):
    """Volumes of tetrahedra ``ids`` (``inf`` for the infinite vertex ``len(tets)``)."""
    out = np.full(len(ids), np.inf)
    ids = np.asarray(ids)
    fin = ids < tets.shape[0]
    t = tets[ids[fin]]
    u, v, w = (p[t[:, k]] - p[t[:, 0]] for k in (1, 2, 3))
    ux, uy, uz = u[:, 0], u[:, 1], u[:, 2]
    vx, vy, vz = v[:, 0], v[:, 1], v[:, 2]
    wx, wy, wz = w[:, 0], w[:, 1], w[:, 2]
    out[fin] = np.abs(ux * (vy * wz - vz * wy) - uy * (vx * wz - vz * wx)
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


def _find(parent, x):
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


def _deaths(edges, edge_values, tet_values, points, tetrahedra):
    """Every death of the decreasing union-find pass over the dual graph (reference).

    Vertices ``0 .. t-1`` are born at ``tet_values`` (flat ones, ``inf``, go
    to the infinite vertex ``t`` first); ``edges`` enter at ``edge_values``,
    largest first, ties by larger index first; the younger root dies (equal
    births: the smaller volume, then the larger index). Returns ``(tet,
    birth, death value, edge)`` per death, ``edge = -1`` for the flat
    tetrahedra joined up front.
    """
    t = len(tet_values)
    birth = np.empty(t + 1)
    birth[:t] = tet_values
    birth[t] = np.inf
    pre = np.flatnonzero(~np.isfinite(np.asarray(tet_values)))
    birth[pre] = -np.inf
    p = np.asarray(points, dtype=np.float64)
    tets = np.asarray(tetrahedra, dtype=np.int64)
    parent = list(range(t + 1))
    births = birth.tolist()
    fat = {}

    def fatness(x):
        if x not in fat:
            fat[x] = float(_volumes(p, tets, [x])[0])
        return fat[x]

    out_t, out_e = [], []
    ev = np.asarray(edge_values, dtype=np.float64)
    order = np.argsort(np.where(ev == 0.0, 0.0, ev), kind="stable")[::-1]
    steps = [(int(x), t, -1) for x in pre]
    e_list = np.asarray(edges).tolist()
    steps += [(e_list[e][0], e_list[e][1], int(e)) for e in order.tolist()]
    for u, v, e in steps:
        ru, rv = _find(parent, u), _find(parent, v)
        if ru == rv:
            continue
        bu, bv = births[ru], births[rv]
        young_u = bu < bv
        if bu == bv:
            fu, fw = fatness(ru), fatness(rv)
            young_u = fu < fw or (fu == fw and ru > rv)
        old, young = (rv, ru) if young_u else (ru, rv)
        parent[young] = old
        out_t.append(young)
        out_e.append(e)
    tet = np.array(out_t, dtype=np.int64)
    edge = np.array(out_e, dtype=np.int64)
    value = np.full(tet.shape[0], np.inf)
    value[edge >= 0] = ev[edge[edge >= 0]]
    return tet, birth[tet], value, edge


def _face_triangles(neighbors):
    """(t, 4): the row in ``dual.triangles`` of face k of every tetrahedron (a face
    is listed by the smaller of its two tetrahedra, or by its only one on the hull)."""
    nb = np.asarray(neighbors, dtype=np.int64)
    t = nb.shape[0]
    listed = (nb < 0) | (nb > np.arange(t)[:, None])
    row = np.cumsum(listed.ravel()).reshape(t, 4) - 1
    out = np.where(listed, row, -1)
    x, k = np.nonzero(~listed)  # listed by the smaller neighbour, at its face towards x
    y = nb[x, k]
    back = np.argmax(nb[y] == x[:, None], axis=1)
    out[x, k] = out[y, back]
    return out


class _VoidMembers:
    """The members of voids (reference): a breadth-first flood from the birth
    tetrahedron through the triangles met before the death (larger value, or
    equal value and larger index), never across the hull."""

    def __init__(self, neighbors, triangle_values):
        self.neighbors = np.asarray(neighbors, dtype=np.int64)
        self.values = np.asarray(triangle_values)
        self.faces = _face_triangles(self.neighbors)

    def __call__(self, tet, edge):
        dv = self.values[edge]
        seen = {tet}
        queue = [tet]
        for x in queue:
            for k in range(4):
                y = int(self.neighbors[x, k])
                if y < 0 or y in seen:
                    continue
                e = int(self.faces[x, k])
                w = self.values[e]
                if w > dv or (w == dv and e > edge):
                    seen.add(y)
                    queue.append(y)
        return np.array(sorted(seen), dtype=np.int64)


def _copy_of(members):
    """A void's members (module level, so voids, and a Reconstructor keeping them, pickle)."""
    return members.copy()


def persistent_voids(points, tetrahedra, neighbors, dual, *, values=None, top=16):
    """Enclosed voids of the Delaunay filtration, most persistent first (reference).

    Parameters
    ----------
    points : (n, 3) float64
    tetrahedra, neighbors : (t, 4) int64
        The tetrahedralisation ``dual`` was built from.
    dual : DualGraph
    values : tuple, optional
        ``(tet_values, triangle_values)`` if already computed.
    top : int
        How many voids to return.

    Returns
    -------
    list of Void
        By persistence descending, then tetrahedron ascending.
    """
    tv, fv = values if values is not None else delaunay_radius_values(points, tetrahedra, dual)
    dt, db, dd, de = _deaths(dual.dual_edges, fv, tv, points, tetrahedra)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(db) & (dd > 0), db / dd, -np.inf)
    cand = np.flatnonzero(ratio > -np.inf)
    best = cand[np.lexsort((dt[cand], -ratio[cand]))][:top]
    members = _VoidMembers(neighbors, fv)
    return [Void(int(dt[i]), float(db[i]), float(dd[i]), float(ratio[i]),
                 functools.partial(_copy_of, members(int(dt[i]), int(de[i])).astype(np.int32)))
            for i in best]


def voids_from_engine(engine, top=16):
    """:func:`persistent_voids` computed by the engine's :class:`ClosedComplex`
    (engine/src/voids.cpp), members included (int32)."""
    out = []
    for v in engine.voids(top):
        members = engine.void_members(v)
        out.append(Void(int(v[0]), float(v[1]), float(v[2]), float(v[3]),
                        functools.partial(_copy_of, members)))
    return out
