"""PROTOTYPE (issue 19, not the library): inside/outside labelling of the Delaunay
tetrahedra from how deeply their circumscribed balls intersect, as explicit seeds
for the lexicographic min cut.

numba is used here because this is a benchmark-side prototype; the production
path is the C++ engine's.

The labelling (Power Crust's intersection-depth rule, applied to every
Delaunay ball, not only to the poles):

- two tetrahedra sharing a triangle have circumspheres through its three
  vertices; the cosine of the angle at which the spheres meet,
  ``w = (r1^2 + r2^2 - d^2) / (2 r1 r2)``, is near +1 when the balls overlap
  deeply (same side of a densely sampled surface) and near -1 when they
  barely touch (one ball on each side: the surface passes between them,
  Amenta-Choi-Kolluri 2001, Lemma on polar balls);
- a hull triangle joins its tetrahedron to the outside, a half-space:
  ``w = s / r`` with ``s`` the signed distance of the circumcentre beyond the
  hull plane (the limit of the same formula for an infinite ball);
- constraints "same side" (``w > 0``) and "opposite sides" (``w < 0``) are
  taken greedily by decreasing ``|w|`` into a union-find with parity
  (Kruskal on a signed graph; a constraint contradicting the ones already
  taken is a conflict and is dropped);
- a tetrahedron is **confident** when the constraints with ``|w| >= tau``
  alone connect it to the outside; its label is its parity relative to the
  outside. The confident tetrahedra are the seeds on both sides; the min cut
  decides the rest (and stays the lexicographic optimum for those seeds).
- Power Crust's pole rule on top: the two poles of a sample (its farthest
  incident circumcentre, or the outside on the hull, and the farthest one
  on the other side) lie on opposite sides, a constraint of weight
  ``pole_weight`` (0.7: above tau, below the clear ball intersections).
  Measured on the test set: it joins detached limbs of coarse meshes
  (extra components) and lifts the points used on noisy clouds, but adds
  non-manifold edges there.
- ``kappa`` (balls smaller than ``kappa`` x the local spacing carry no
  information) and ``outlier_ratio`` (tetrahedra of isolated samples carry
  none) were tried on the noisy shapes and did not help; off by default.
"""

import time

import numba
import numpy as np


def circumspheres(points, tets):
    """Circumcentres (t, 3) and radii (t,) of the tetrahedra; inf radius when flat."""
    a = points[tets[:, 0]]
    u = points[tets[:, 1]] - a
    v = points[tets[:, 2]] - a
    w = points[tets[:, 3]] - a
    vw, wu, uv = np.cross(v, w), np.cross(w, u), np.cross(u, v)
    det = np.einsum("ij,ij->i", u, vw)
    num = ((u * u).sum(1)[:, None] * vw + (v * v).sum(1)[:, None] * wu
           + (w * w).sum(1)[:, None] * uv)
    scale = np.maximum(np.abs(u).max(1), np.maximum(np.abs(v).max(1), np.abs(w).max(1)))
    flat = np.abs(det) <= 1e-12 * scale ** 3
    with np.errstate(divide="ignore", invalid="ignore"):
        off = num / (2 * det[:, None])
    off[flat] = 0.0
    r = np.linalg.norm(off, axis=1)
    r[flat] = np.inf
    return a + off, r


def intersection_weights(points, tets, dual, centres, radii):
    """Signed weight of every dual edge (triangle): cos of the circumspheres' angle."""
    e = dual.dual_edges.astype(np.int64)
    inf = dual.n_tets
    u, v = e[:, 0], e[:, 1]
    hull = v == inf
    w = np.zeros(e.shape[0])
    ii = ~hull
    r1, r2 = radii[u[ii]], radii[v[ii]]
    d2 = ((centres[u[ii]] - centres[v[ii]]) ** 2).sum(1)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        w[ii] = (r1 * r1 + r2 * r2 - d2) / (2 * r1 * r2)
    # hull triangle: plane through it, normal away from the tetrahedron's opposite vertex
    tri = dual.triangles[hull].astype(np.int64)
    opp = dual.opposite[hull, 0].astype(np.int64)
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    side = np.einsum("ij,ij->i", points[opp] - a, n)
    n[side > 0] *= -1
    s = np.einsum("ij,ij->i", centres[u[hull]] - a, n)
    with np.errstate(invalid="ignore", divide="ignore"):
        w[hull] = s / radii[u[hull]]
    w[~np.isfinite(w)] = 0.0  # flat tetrahedra: no information
    return np.clip(w, -1.0, 1.0), n, tri


@numba.njit(cache=True)
def _find(parent, parity, x):
    p = 0
    r = x
    while parent[r] != r:
        p ^= parity[r]
        r = parent[r]
    # path compression with parities
    q = x
    acc = p
    while parent[q] != q:
        nxt = parent[q]
        old = parity[q]
        parent[q] = r
        parity[q] = acc
        acc ^= old
        q = nxt
    return r, p


@numba.njit(cache=True)
def _signed_union_find(n, edges, signs, order, n_take):
    parent = np.arange(n)
    parity = np.zeros(n, dtype=np.int8)
    rank = np.zeros(n, dtype=np.int32)
    conflicts = 0
    for k in range(n_take):
        e = order[k]
        ru, pu = _find(parent, parity, edges[e, 0])
        rv, pv = _find(parent, parity, edges[e, 1])
        s = signs[e]
        if ru == rv:
            if (pu ^ pv) != s:
                conflicts += 1
            continue
        if rank[ru] < rank[rv]:
            ru, rv = rv, ru
            pu, pv = pv, pu
        parent[rv] = ru
        parity[rv] = pu ^ pv ^ s
        if rank[ru] == rank[rv]:
            rank[ru] += 1
    roots = np.empty(n, dtype=np.int64)
    par = np.empty(n, dtype=np.int8)
    for x in range(n):
        r, p = _find(parent, parity, x)
        roots[x] = r
        par[x] = p
    return roots, par, conflicts


@numba.njit(cache=True)
def _poles(points, centres, radii, indptr, inc, hull_dir, is_hull, inf):
    """Power Crust's poles of every sample: p+ = the farthest incident circumcentre
    (the outside when the sample is on the hull), p- = the farthest one on the
    other side of p+. Returns (p+, p-) tetrahedron ids (-1 when none)."""
    n = points.shape[0]
    plus = np.full(n, -1, dtype=np.int64)
    minus = np.full(n, -1, dtype=np.int64)
    for p in range(n):
        best = -1.0
        dx = 0.0
        dy = 0.0
        dz = 0.0
        if is_hull[p]:
            plus[p] = inf
            dx, dy, dz = hull_dir[p, 0], hull_dir[p, 1], hull_dir[p, 2]
        else:
            for k in range(indptr[p], indptr[p + 1]):
                t = inc[k]
                if not np.isfinite(radii[t]):
                    continue
                ex = centres[t, 0] - points[p, 0]
                ey = centres[t, 1] - points[p, 1]
                ez = centres[t, 2] - points[p, 2]
                d = ex * ex + ey * ey + ez * ez
                if d > best:
                    best = d
                    plus[p] = t
                    dx, dy, dz = ex, ey, ez
            if plus[p] < 0:
                continue
        best = -1.0
        for k in range(indptr[p], indptr[p + 1]):
            t = inc[k]
            if not np.isfinite(radii[t]):
                continue
            ex = centres[t, 0] - points[p, 0]
            ey = centres[t, 1] - points[p, 1]
            ez = centres[t, 2] - points[p, 2]
            if ex * dx + ey * dy + ez * dz >= 0:
                continue
            d = ex * ex + ey * ey + ez * ez
            if d > best:
                best = d
                minus[p] = t
    return plus, minus


def pole_constraints(rec, centres, radii, hull_normals, hull_tri, weight):
    """(p+, p-) pairs as 'opposite sides' constraints of weight -`weight`."""
    pts = rec.local_points
    n = pts.shape[0]
    hull_dir = np.zeros((n, 3))
    for k in range(3):
        np.add.at(hull_dir, hull_tri[:, k], hull_normals)
    is_hull = np.zeros(n, dtype=np.bool_)
    is_hull[hull_tri.ravel()] = True
    indptr, inc = rec.vertex_tetrahedra
    plus, minus = _poles(pts, centres, radii, indptr, inc, hull_dir, is_hull,
                         rec.dual.n_tets)
    ok = (plus >= 0) & (minus >= 0)
    pairs = np.stack([plus[ok], minus[ok]], axis=1)
    return pairs, np.full(pairs.shape[0], -float(weight))


def _drop_small_islands(labels, edges, inf, min_share, min_tets=10):
    """Uncertain again: confident tetrahedra in small same-label islands.

    Flat tetrahedra between surface samples can get the wrong label; seeded,
    each such island becomes a small extra component of the surface. An
    island is a connected set of equally labelled tetrahedra (dual edges
    between equal labels); kept: the outside's own island, and islands with
    at least `min_tets` tetrahedra and `min_share` of the largest island of
    their label."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    u, v = edges[:, 0], edges[:, 1]
    same = (labels[u] == labels[v]) & (labels[u] >= 0)
    n = inf + 1
    _, comp = connected_components(coo_matrix((np.ones(int(same.sum()), dtype=np.int8),
                                               (u[same], v[same])), shape=(n, n)),
                                   directed=False)
    size = np.bincount(comp, minlength=comp.max() + 1)
    keep = np.zeros(size.size, dtype=bool)
    for lab in (0, 1):
        comps = np.unique(comp[labels == lab])
        if comps.size == 0:
            continue
        big = size[comps].max()
        keep[comps[(size[comps] >= min_tets) & (size[comps] >= min_share * big)]] = True
    keep[comp[inf]] = True
    drop = (labels >= 0) & ~keep[comp]
    labels[drop] = -1
    return int(drop.sum())


def label_tetrahedra(rec, tau=0.5, min_share=0.01, kappa=0.0, outlier_ratio=0.0, k_spacing=6,
                     pole_weight=0.7):
    """Confident inside/outside labels of the Delaunay tetrahedra.

    Returns
    -------
    labels : (t + 1,) int8
        1 inside, 0 outside, -1 uncertain (index t: the outside vertex).
    stats : dict
    """
    t0 = time.perf_counter()
    tt = rec.tetrahedralization
    dual = rec.dual
    pts = rec.local_points
    centres, radii = circumspheres(pts, tt.tetrahedra)
    w, hull_n, hull_tri = intersection_weights(pts, tt.tetrahedra, dual, centres, radii)
    small = np.zeros(inf_n := dual.n_tets + 1, dtype=bool)
    n_outliers = 0
    if kappa > 0 or outlier_ratio > 0:
        from scipy.spatial import cKDTree
        d, _ = cKDTree(pts).query(pts, k=k_spacing + 1)
        spacing = d[:, 1:].mean(axis=1)  # local spacing at each sample
        tet_spacing = spacing[tt.tetrahedra].max(axis=1)
        if kappa > 0:  # balls not much larger than the spacing: noise scale, no information
            small[:-1] = radii < kappa * tet_spacing
        if outlier_ratio > 0:  # isolated samples: their tetrahedra tell nothing
            out = spacing > outlier_ratio * np.median(spacing)
            n_outliers = int(out.sum())
            small[:-1] |= out[tt.tetrahedra].any(axis=1)
    e = dual.dual_edges
    w[small[e[:, 0]] | small[e[:, 1]]] = 0.0
    edges = dual.dual_edges.astype(np.int64)
    n_pole = 0
    if pole_weight > 0:
        pairs, pw = pole_constraints(rec, centres, radii, hull_n, hull_tri, pole_weight)
        keep = ~(small[pairs[:, 0]] | small[pairs[:, 1]])
        pairs, pw = pairs[keep], pw[keep]
        n_pole = int(pairs.shape[0])
        edges = np.vstack([edges, pairs])
        w = np.concatenate([w, pw])
    order = np.argsort(-np.abs(w), kind="stable")
    n_take = int(np.searchsorted(-np.abs(w)[order], -tau, side="right"))
    signs = (w < 0).astype(np.int8)
    inf = dual.n_tets
    roots, par, conflicts = _signed_union_find(inf + 1, edges, signs, order, n_take)
    labels = np.full(inf + 1, -1, dtype=np.int8)
    conf = roots == roots[inf]
    labels[conf] = (par[conf] ^ par[inf]).astype(np.int8)
    dropped = _drop_small_islands(labels, dual.dual_edges.astype(np.int64), inf, min_share)
    stats = {"seconds": time.perf_counter() - t0, "tau": tau, "n_tets": int(inf),
             "inside": int((labels[:inf] == 1).sum()), "outside": int((labels[:inf] == 0).sum()),
             "uncertain": int((labels[:inf] == -1).sum()), "conflicts": int(conflicts),
             "constraints_taken": n_take, "island_tets_dropped": dropped,
             "small_ball_tets": int(small[:-1].sum()), "outlier_points": n_outliers,
             "pole_constraints": n_pole}
    return labels, stats


def reconstruct_labelled(points, tau=0.5, min_share=0.01, kappa=0.0, outlier_ratio=0.0,
                         pole_weight=0.7, **closed_kwargs):
    """Closed reconstruction with the prototype's confident tetrahedra as seeds.

    The seeds reach the public explicit-seed path as points: the centroid of
    each confident tetrahedron (inside -> ``inside``, outside -> ``outside``),
    kept only when the point locator puts it back in its own tetrahedron.
    """
    from lexfilter.reconstruction._reconstructor import Reconstructor
    rec = Reconstructor(points, reuse=False)
    labels, stats = label_tetrahedra(rec, tau, min_share, kappa, outlier_ratio,
                                     pole_weight=pole_weight)
    t0 = time.perf_counter()
    tets = rec.tetrahedralization.tetrahedra
    n = tets.shape[0]
    cand = np.flatnonzero(labels[:n] >= 0)
    cen = rec.local_points[tets[cand]].mean(axis=1) + rec.centroid
    back = rec.locate(cen)
    keep = back == cand
    cand, cen = cand[keep], cen[keep]
    inside = cen[labels[cand] == 1]
    outside = cen[labels[cand] == 0]
    stats["seeds_dropped_by_locator"] = int((~keep).sum())
    stats["seconds_seed_points"] = time.perf_counter() - t0
    if inside.shape[0] == 0:  # nothing confidently inside: say so, fall back to the default
        stats["fallback"] = "no confident inside tetrahedron; default seeds"
        return rec.closed(**closed_kwargs), stats
    r = rec.closed(inside=inside, outside=outside, seeds="explicit", **closed_kwargs)
    stats["seconds"] += stats["seconds_seed_points"]
    return r, stats
