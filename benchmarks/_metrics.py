"""Metrics of the report, computed the same way for every method's output.

- surface sampling: area-weighted random points on the triangles;
- distance of points to a triangle mesh: candidate triangles from a k-d tree
  over dense surface samples plus every triangle centroid, then the exact
  point-triangle distance to the k candidates (so long thin triangles are
  measured by their surface, not their vertices);
- ground truths: analytic (sphere, torus, thin box), a mesh (PyMeshLab's
  samples that come with faces), or the input points (no ground truth).
"""

import numpy as np
from scipy.spatial import cKDTree


def triangle_areas(v, f):
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def sample_mesh(v, f, n, rng):
    """`n` area-weighted uniform random points on the triangles; (points, triangle ids)."""
    area = triangle_areas(v, f)
    tot = area.sum()
    if not np.isfinite(tot) or tot <= 0:
        t = rng.integers(0, f.shape[0], n)
    else:
        t = rng.choice(f.shape[0], size=n, p=area / tot)
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    w0, w1, w2 = 1 - s, s * (1 - r2), s * r2
    p = (w0[:, None] * v[f[t, 0]] + w1[:, None] * v[f[t, 1]] + w2[:, None] * v[f[t, 2]])
    return p, t


def point_triangle_distance(p, a, b, c):
    """Exact Euclidean distance from p[i] to triangle (a[i], b[i], c[i]) (Ericson 5.1.5)."""
    ab, ac, ap = b - a, c - a, p - a
    d1 = np.einsum("ij,ij->i", ab, ap)
    d2 = np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3 = np.einsum("ij,ij->i", ab, bp)
    d4 = np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5 = np.einsum("ij,ij->i", ab, cp)
    d6 = np.einsum("ij,ij->i", ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v = vb / denom
        w = vc / denom
        q = a + ab * v[:, None] + ac * w[:, None]  # interior
        # edge regions
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    m = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
    q[m] = a[m] + t_ab[m, None] * ab[m]
    m2 = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
    q[m2] = a[m2] + t_ac[m2, None] * ac[m2]
    m3 = (va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0)
    q[m3] = b[m3] + t_bc[m3, None] * (c[m3] - b[m3])
    # vertex regions (checked last so they win)
    ma = (d1 <= 0) & (d2 <= 0)
    q[ma] = a[ma]
    mb = (d3 >= 0) & (d4 <= d3)
    q[mb] = b[mb]
    mc = (d6 >= 0) & (d5 <= d6)
    q[mc] = c[mc]
    bad = ~np.isfinite(q).all(axis=1)  # degenerate triangles: nearest vertex
    if bad.any():
        q[bad] = np.where(
            (np.linalg.norm(p[bad] - a[bad], axis=1) <= np.linalg.norm(p[bad] - b[bad], axis=1))[:, None],
            a[bad], b[bad])
    return np.linalg.norm(p - q, axis=1)


class MeshDistance:
    """Exact distance from query points to the surface of a triangle mesh.

    Upper bound: distance to the nearest of dense surface samples. Exact
    value: every triangle whose bounding sphere comes within that bound is
    a candidate (triangles bucketed by bounding radius, one k-d tree of
    centres per bucket), and the minimum exact point-triangle distance over
    the candidates is taken."""

    def __init__(self, v, f, rng, n_samples=200_000):
        self.v = np.asarray(v, dtype=np.float64)
        self.f = np.asarray(f, dtype=np.int64)
        s, _ = sample_mesh(self.v, self.f, n_samples, rng)
        tri = self.v[self.f]
        cen = tri.mean(axis=1)
        rad = np.linalg.norm(tri - cen[:, None, :], axis=2).max(axis=1)
        self.sample_tree = cKDTree(np.vstack([s, self.v[np.unique(self.f)]]))
        rmin = max(rad.max() * 1e-6, rad[rad > 0].min() if (rad > 0).any() else 1e-12)
        b = np.floor(np.log2(np.maximum(rad, rmin) / rmin)).astype(int)
        self.buckets = []
        for k in np.unique(b):
            ids = np.flatnonzero(b == k)
            self.buckets.append((cKDTree(cen[ids]), float(rad[ids].max()), ids))

    def __call__(self, q, chunk=20_000):
        out = np.empty(q.shape[0])
        for i in range(0, q.shape[0], chunk):
            qq = q[i:i + chunk]
            best = self.sample_tree.query(qq)[0]
            for tree, r, ids in self.buckets:
                lists = tree.query_ball_point(qq, best + r)
                lens = np.fromiter((len(x) for x in lists), dtype=np.int64, count=len(lists))
                if lens.sum() == 0:
                    continue
                qi = np.repeat(np.arange(qq.shape[0]), lens)
                t = ids[np.concatenate([np.asarray(x, dtype=np.int64) for x in lists if x])]
                d = point_triangle_distance(qq[qi], self.v[self.f[t, 0]], self.v[self.f[t, 1]],
                                            self.v[self.f[t, 2]])
                np.minimum.at(best, qi, d)
            out[i:i + chunk] = best
        return out


# --------------------------------------------------------------------------- ground truths

class SphereGT:
    kind = "analytic sphere"

    def __init__(self, radius=1.0):
        self.r = radius
        self.diag = 2 * np.sqrt(3) * radius

    def sample(self, n, rng):
        p = rng.normal(size=(n, 3))
        return self.r * p / np.linalg.norm(p, axis=1, keepdims=True)

    def distance(self, q):
        return np.abs(np.linalg.norm(q, axis=1) - self.r)


class TorusGT:
    kind = "analytic torus"

    def __init__(self, R=1.0, r=0.3):
        self.R, self.r = R, r
        self.diag = float(np.linalg.norm([2 * (R + r), 2 * (R + r), 2 * r]))

    def sample(self, n, rng):
        u = np.empty(0)
        v = np.empty(0)
        while u.size < n:
            uu, vv = rng.uniform(0, 2 * np.pi, (2, 2 * n))
            keep = rng.uniform(0, self.R + self.r, 2 * n) < self.R + self.r * np.cos(vv)
            u, v = np.r_[u, uu[keep]], np.r_[v, vv[keep]]
        u, v = u[:n], v[:n]
        R, r = self.R, self.r
        return np.stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u),
                         r * np.sin(v)], axis=1)

    def distance(self, q):
        rho = np.hypot(q[:, 0], q[:, 1]) - self.R
        return np.abs(np.hypot(rho, q[:, 2]) - self.r)


class BoxGT:
    """Surface of the axis-aligned box [-h, h] (half extents)."""
    kind = "analytic box"

    def __init__(self, half):
        self.h = np.asarray(half, dtype=np.float64)
        self.diag = float(2 * np.linalg.norm(self.h))

    def sample(self, n, rng):
        hx, hy, hz = self.h
        areas = np.array([hy * hz, hy * hz, hx * hz, hx * hz, hx * hy, hx * hy])
        face = rng.choice(6, size=n, p=areas / areas.sum())
        p = rng.uniform(-1, 1, (n, 3)) * self.h
        axis = face // 2
        sign = np.where(face % 2 == 0, -1.0, 1.0)
        p[np.arange(n), axis] = sign * self.h[axis]
        return p

    def distance(self, q):
        a = np.abs(q) - self.h
        outside = np.linalg.norm(np.maximum(a, 0), axis=1)
        inside = np.minimum(-a.max(axis=1), np.inf)
        return np.where((a > 0).any(axis=1), outside, inside)


class MeshGT:
    kind = "mesh"

    def __init__(self, v, f, rng, name):
        used = np.unique(f)
        self.v, self.f = v, f
        self.kind = f"surface of {name}"
        self.diag = float(np.linalg.norm(v[used].max(axis=0) - v[used].min(axis=0)))
        self._md = MeshDistance(v, f, rng, n_samples=400_000)

    def sample(self, n, rng):
        return sample_mesh(self.v, self.f, n, rng)[0]

    def distance(self, q):
        return self._md(q)


class PointsGT:
    kind = "input points (no ground truth)"

    def __init__(self, p):
        self.p = p
        self.diag = float(np.linalg.norm(p.max(axis=0) - p.min(axis=0)))
        self.tree = cKDTree(p)

    def sample(self, n, rng):
        return self.p

    def distance(self, q):
        return self.tree.query(q)[0]


# --------------------------------------------------------------------------- per-output metrics

def weld(v, f):
    """Merge vertices with identical coordinates; drop faces that become degenerate."""
    u, inv = np.unique(v, axis=0, return_inverse=True)
    inv = inv.ravel()
    g = inv[f]
    ok = (g[:, 0] != g[:, 1]) & (g[:, 1] != g[:, 2]) & (g[:, 0] != g[:, 2])
    return u, g[ok], int((~ok).sum())


def input_index_map(points, v, diag, tree=None):
    """Input-point index of each output vertex (-1 if it is not an input point)."""
    tree = tree or cKDTree(points)
    d, i = tree.query(v, distance_upper_bound=1e-9 * diag)
    i = np.where(np.isfinite(d), i, -1)
    return i


def distances(gt, v, f, rng, n_samples):
    """Both-way distances as fractions of the ground-truth diagonal."""
    s, _ = sample_mesh(v, f, n_samples, rng)
    d_out = gt.distance(s) / gt.diag
    g = gt.sample(n_samples, rng)
    d_in = MeshDistance(v, f, rng, n_samples=n_samples)(g) / gt.diag

    def stats(d):
        return {"mean": float(d.mean()), "p95": float(np.quantile(d, 0.95)), "max": float(d.max())}
    return {"out_to_gt": stats(d_out), "gt_to_out": stats(d_in)}
