"""Freeze the outputs of today's pipelines as golden files (issue 17, "Equality").

Run from the repository root, once, with the implementation to freeze::

    PYTHONPATH=$PWD python tests/golden/make_golden.py

It builds every case's input arrays deterministically (synthetic families,
PyMeshLab's sample meshes), runs each case on both Delaunay backends, checks
that the two agree (the cases where they legitimately may not, degenerate
inputs, get one answer per backend and are listed), and writes
``clouds-*.npz``, ``faces.npz`` and ``cases.json`` next to this file (format:
``tests/_golden.py``). ``tests/test_golden_outputs.py`` reruns them.

The inputs are stored, so this script only matters to regenerate the data
(which must not be done to make a changed implementation pass).
"""

import argparse
import collections
import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))  # tests/, for _golden

import _clouds  # noqa: E402
import _golden  # noqa: E402

BACKENDS = ("cgal", "qhull")
SHARD_BYTES = 3_000_000


# --------------------------------------------------------------------------
# synthetic clouds (float64, seeded; stored, so RNG streams need not stay stable)

def sphere(n, sigma, seed, radius=1.0, center=(0.0, 0.0, 0.0)):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    return u * radius * (1 + sigma * rng.normal(size=(n, 1))) + np.asarray(center), u


def ellipsoid(n, axes, sigma, seed):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    axes = np.asarray(axes, dtype=np.float64)
    p = u * axes
    nrm = p / axes ** 2
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return p + sigma * rng.normal(size=(n, 1)) * nrm, nrm


def torus(n, R, r, sigma, seed):
    rng = np.random.default_rng(seed)
    u, v = np.empty(0), np.empty(0)
    while u.size < n:  # area-uniform by rejection on the tube angle
        uu, vv = rng.uniform(0, 2 * np.pi, (2, 2 * n))
        keep = rng.uniform(0, R + r, 2 * n) < R + r * np.cos(vv)
        u, v = np.r_[u, uu[keep]], np.r_[v, vv[keep]]
    u, v = u[:n], v[:n]
    rr = r + sigma * R * rng.normal(size=n)
    p = np.stack([(R + rr * np.cos(v)) * np.cos(u), (R + rr * np.cos(v)) * np.sin(u),
                  rr * np.sin(v)], axis=1)
    nrm = np.stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)], axis=1)
    return p, nrm


def core_circle(k, R=1.0, center=(0.0, 0.0, 0.0)):
    a = np.linspace(0, 2 * np.pi, k, endpoint=False)
    return np.stack([R * np.cos(a), R * np.sin(a), np.zeros(k)], axis=1) + np.asarray(center)


def multi_torus(n, lobes, thickness, sigma, seed):
    """Genus-`lobes` surface: points with ``(y^2 + h(x))^2 + z^2 = thickness^2`` where
    ``h`` has double roots between the lobes (a tube around a chain of loops),
    found by Newton projection of uniform points. Returns points and normals."""
    h = np.poly1d(np.r_[0.0, np.repeat(np.arange(1, lobes), 2), float(lobes)], r=True)
    dh = h.deriv()
    rng = np.random.default_rng(seed)
    out = np.zeros((0, 3))
    ymax = np.sqrt(max(-h(x) for x in np.linspace(0, lobes, 400))) + 2 * thickness
    while out.shape[0] < n:
        q = rng.uniform([-0.3, -ymax, -2 * thickness], [lobes + 0.3, ymax, 2 * thickness],
                        size=(8 * n, 3))
        for _ in range(30):
            g = q[:, 1] ** 2 + h(q[:, 0])
            f = g ** 2 + q[:, 2] ** 2 - thickness ** 2
            grad = np.stack([2 * g * dh(q[:, 0]), 4 * g * q[:, 1], 2 * q[:, 2]], axis=1)
            q = q - (f / np.maximum(np.einsum("ij,ij->i", grad, grad), 1e-300))[:, None] * grad
        g = q[:, 1] ** 2 + h(q[:, 0])
        f = g ** 2 + q[:, 2] ** 2 - thickness ** 2
        out = np.vstack([out, q[np.abs(f) < 1e-12]])
    p = out[:n]
    g = p[:, 1] ** 2 + h(p[:, 0])
    grad = np.stack([2 * g * dh(p[:, 0]), 4 * g * p[:, 1], 2 * p[:, 2]], axis=1)
    nrm = grad / np.linalg.norm(grad, axis=1, keepdims=True)
    p = p + sigma * rng.normal(size=(n, 1)) * nrm
    # tube centres: the curve y^2 = -h(x), z = 0, at the middle of every lobe
    xs = np.arange(lobes) + 0.5
    inside = np.stack([xs, np.sqrt(-h(xs)), np.zeros(lobes)], axis=1)
    return p, nrm, inside


def capsule(n, radius, length, sigma, seed):
    """Cylinder of `radius` along x from 0 to `length` with hemispherical caps."""
    rng = np.random.default_rng(seed)
    a_cyl, a_caps = 2 * np.pi * radius * length, 4 * np.pi * radius ** 2
    n_cyl = int(round(n * a_cyl / (a_cyl + a_caps)))
    t = rng.uniform(0, 2 * np.pi, n_cyl)
    x = rng.uniform(0, length, n_cyl)
    nrm_c = np.stack([np.zeros(n_cyl), np.cos(t), np.sin(t)], axis=1)
    p_c = np.c_[x, radius * nrm_c[:, 1:]]
    u = rng.normal(size=(n - n_cyl, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    p_s = radius * u + np.where(u[:, :1] > 0, length, 0.0) * np.array([1.0, 0, 0])
    p = np.vstack([p_c, p_s])
    nrm = np.vstack([nrm_c, u])
    return p + sigma * radius * rng.normal(size=(n, 1)) * nrm, nrm


def box_surface(n, size, sigma, seed):
    """Uniform points on the surface of an axis-aligned box centred at 0."""
    rng = np.random.default_rng(seed)
    s = np.asarray(size, dtype=np.float64)
    areas = np.array([s[1] * s[2], s[0] * s[2], s[0] * s[1]] * 2)
    face = rng.choice(6, size=n, p=areas / areas.sum())
    p = rng.uniform(-0.5, 0.5, size=(n, 3)) * s
    axis, sign = face % 3, np.where(face < 3, 1.0, -1.0)
    p[np.arange(n), axis] = sign * 0.5 * s[axis]
    nrm = np.zeros((n, 3))
    nrm[np.arange(n), axis] = sign
    return p + sigma * s.min() * rng.normal(size=(n, 1)) * nrm, nrm


def hemisphere_with_clutter(n_cap, rim_n, sigma, seed):
    """The points of tests/_clouds.py's rim + cap + clutter cloud (rim rows first)."""
    return _clouds.hemisphere_with_clutter(n_cap, rim_n=rim_n, seed=seed, sigma=sigma)[0]


def nearest_loop(points, targets):
    """Closed polyline of the points nearest to `targets` (duplicates removed, order kept)."""
    idx = np.argmin(np.linalg.norm(points[None] - targets[:, None], axis=2), axis=1)
    _, first = np.unique(idx, return_index=True)
    idx = idx[np.sort(first)]
    return np.r_[idx, idx[0]].astype(np.int64)


def circle_targets(k, height, radius, axis=2):
    a = np.linspace(0, 2 * np.pi, k, endpoint=False)
    c = np.stack([radius * np.cos(a), radius * np.sin(a), np.full(k, height)], axis=1)
    return np.roll(c, axis - 2, axis=1)


# --------------------------------------------------------------------------
# PyMeshLab's sample meshes

def sample_mesh(name, max_points=5000):
    """Vertices and vertex normals of a PyMeshLab sample, every k-th row to stay <= max_points."""
    import pymeshlab

    path = os.path.join(os.path.dirname(pymeshlab.__file__), "tests", "sample_meshes", name)
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    m = ms.current_mesh()
    v = np.array(m.vertex_matrix(), dtype=np.float64)
    nrm = np.array(m.vertex_normal_matrix(), dtype=np.float64) if m.face_number() else None
    stride = -(-v.shape[0] // max_points)
    v = np.ascontiguousarray(v[::stride])
    if nrm is not None:
        nrm = np.ascontiguousarray(nrm[::stride])
    return v, nrm, stride


# --------------------------------------------------------------------------
# the case list

class Cases:
    def __init__(self):
        self.arrays = {}
        self.cases = []

    def array(self, key, value, dtype=np.float64):
        value = np.ascontiguousarray(np.asarray(value, dtype=dtype))
        if key in self.arrays:
            assert np.array_equal(self.arrays[key], value, equal_nan=dtype == np.float64), key
        self.arrays[key] = value
        return {"$array": key}

    def add(self, case_id, family, cloud, api, calls, init=None, tags=()):
        assert all(c["id"] != case_id for c in self.cases), case_id
        assert cloud in self.arrays, cloud
        self.cases.append({"id": case_id, "family": family, "cloud": cloud, "api": api,
                           "init": init or {}, "calls": calls, "backends": list(BACKENDS),
                           "tags": list(tags)})

    def closed(self, case_id, family, cloud, tags=(), **kwargs):
        self.add(case_id, family, cloud, "reconstruct_closed", [{"kwargs": kwargs}], tags=tags)

    def open(self, case_id, family, cloud, tags=(), **kwargs):
        self.add(case_id, family, cloud, "reconstruct_open", [{"kwargs": kwargs}], tags=tags)


def closed_seed_variants(c, family, key, points, normals, inside, *, sources):
    """One case per seed source / clean-up named in `sources`."""
    arr = c.array(key, points)
    nrm = c.array(key + "/normals", normals) if normals is not None else None
    ins = c.array(key + "/inside", inside) if inside is not None else None
    for s in sources:
        if s == "auto":
            c.closed(f"{key}-auto", family, key)
        elif s == "explicit":
            c.closed(f"{key}-explicit", family, key, inside=ins)
        elif s == "persistence-1.5":
            c.closed(f"{key}-persistence1.5", family, key, seeds="persistence",
                     min_persistence=1.5)
        elif s == "normals":
            c.closed(f"{key}-normals", family, key, normals=nrm)
        elif s == "normals-forced":  # normals given with inside points, seeds chosen explicitly
            c.closed(f"{key}-normals-forced", family, key, normals=nrm, inside=ins,
                     seeds="normals")
        elif s == "manifold":
            c.closed(f"{key}-manifold", family, key, inside=ins, make_manifold=True,
                     tags=("make_manifold",))
        elif s == "insert":
            c.closed(f"{key}-insert", family, key, inside=ins, insert_skipped_points=True,
                     tags=("insert_skipped_points",))
        elif s == "manifold+insert":
            c.closed(f"{key}-manifold-insert", family, key, make_manifold=True,
                     insert_skipped_points=True, tags=("make_manifold", "insert_skipped_points"))
        elif s == "auto-manifold":
            c.closed(f"{key}-auto-manifold", family, key, make_manifold=True,
                     tags=("make_manifold",))
        else:
            raise ValueError(s)
    return arr


def build_cases(include_samples=True):
    c = Cases()
    centre = np.zeros((1, 3))

    # spheres: sizes x noise
    for n, sigma, seed in [(200, 0.001, 1), (200, 0.02, 2), (600, 0.001, 3), (600, 0.005, 4),
                           (600, 0.02, 5), (1500, 0.001, 6), (1500, 0.005, 7), (1500, 0.02, 8),
                           (3000, 0.001, 9), (3000, 0.005, 10), (3000, 0.02, 11),
                           (1000, 0.05, 12)]:
        p, nrm = sphere(n, sigma, seed)
        key = f"sphere-n{n}-s{sigma:g}"
        sources = ["auto", "explicit", "normals"]
        if seed % 3 == 0:
            sources += ["manifold", "insert", "manifold+insert"]
        if seed % 4 == 1:
            sources += ["persistence-1.5", "normals-forced"]
        closed_seed_variants(c, "sphere", key, p, nrm, centre, sources=sources)
    # sphere with explicit outside markers too, and far from the origin / tiny scale
    p, nrm = sphere(1200, 0.005, 20)
    c.array("sphere-n1200-markers", p)
    c.closed("sphere-n1200-markers-in-out", "sphere", "sphere-n1200-markers",
             inside=c.array("sphere-n1200-markers/inside", [[0, 0, 0], [0.3, 0.1, 0.0]]),
             outside=c.array("sphere-n1200-markers/outside", [[1.5, 0, 0], [0, -2, 0.5]]))
    for tag, scale, shift in [("far", 1.0, 1e6), ("tiny", 1e-3, 0.0), ("huge", 1e4, 0.0)]:
        key = f"sphere-n1000-{tag}"
        closed_seed_variants(c, "sphere", key, scale * p[:1000] + shift, nrm[:1000],
                             scale * centre + shift, sources=["auto", "explicit"])

    # ellipsoids
    for i, (n, axes, sigma) in enumerate([(800, (2.0, 1.0, 0.5), 0.002),
                                          (1500, (3.0, 1.0, 1.0), 0.005),
                                          (2500, (1.0, 1.0, 0.25), 0.001),
                                          (1200, (2.5, 1.5, 0.8), 0.01)]):
        p, nrm = ellipsoid(n, axes, sigma, 30 + i)
        key = f"ellipsoid-n{n}-{'x'.join(f'{a:g}' for a in axes)}"
        closed_seed_variants(c, "ellipsoid", key, p, nrm, centre,
                             sources=["auto", "explicit", "normals"]
                             + (["manifold", "insert"] if i % 2 else []))

    # tori
    for i, (n, R, r, sigma) in enumerate([(1000, 1.0, 0.3, 0.002), (2500, 1.0, 0.3, 0.01),
                                          (1500, 1.0, 0.15, 0.002), (3000, 1.0, 0.15, 0.005),
                                          (1200, 1.0, 0.5, 0.002), (2500, 1.0, 0.5, 0.02)]):
        p, nrm = torus(n, R, r, sigma, 40 + i)
        key = f"torus-n{n}-r{r:g}-s{sigma:g}"
        closed_seed_variants(c, "torus", key, p, nrm, core_circle(4 + i),
                             sources=["auto", "explicit", "normals", "manifold", "persistence-1.5"]
                             + (["insert", "auto-manifold"] if i % 2 == 0 else []))
        c.closed(f"{key}-explicit-outside-hole", "torus", key,
                 inside=c.array(f"{key}/inside", core_circle(4 + i)),
                 outside=c.array(f"{key}/outside", [[0.0, 0.0, 0.0], [0.0, 0.0, 0.2]]))

    # multi-tori: genus 2 and 3 tubes, two disjoint tori, two linked tori
    for lobes, n, thickness, sigma, seed in [(2, 1500, 0.12, 0.0, 50), (2, 3000, 0.1, 0.002, 51),
                                             (3, 2500, 0.1, 0.001, 52)]:
        p, nrm, inside = multi_torus(n, lobes, thickness, sigma, seed)
        key = f"multitorus-g{lobes}-n{n}"
        closed_seed_variants(c, "multi-torus", key, p, nrm, inside,
                             sources=["auto", "explicit", "normals", "manifold", "insert"])
    p1, n1 = torus(1200, 1.0, 0.3, 0.003, 53)
    p2, n2 = torus(1200, 1.0, 0.3, 0.003, 54)
    key = "two-tori-apart"
    closed_seed_variants(c, "multi-torus", key, np.vstack([p1, p2 + [3.0, 0, 0]]),
                         np.vstack([n1, n2]),
                         np.vstack([core_circle(4), core_circle(4, center=(3.0, 0, 0))]),
                         sources=["auto", "explicit", "manifold"])
    rot = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # about x: the xz plane
    p2, n2 = torus(1200, 1.0, 0.25, 0.003, 55)
    key = "two-tori-linked"
    closed_seed_variants(c, "multi-torus", key, np.vstack([p1, p2 @ rot.T + [1.0, 0, 0]]),
                         np.vstack([n1, n2 @ rot.T]),
                         np.vstack([core_circle(4), core_circle(4) @ rot.T + [1.0, 0, 0]]),
                         sources=["auto", "explicit", "normals"])

    # thin parts: capsules, a thin plate
    for i, (n, radius, length, sigma) in enumerate([(1000, 0.1, 2.0, 0.01), (2500, 0.05, 2.0, 0.01),
                                                    (2000, 0.2, 1.0, 0.05), (1500, 0.03, 1.0, 0.0)]):
        p, nrm = capsule(n, radius, length, sigma, 60 + i)
        key = f"capsule-n{n}-r{radius:g}"
        closed_seed_variants(c, "capsule", key, p, nrm,
                             [[0.25 * length, 0, 0], [0.75 * length, 0, 0]],
                             sources=["auto", "explicit", "normals", "manifold", "persistence-1.5"])
    for i, (n, size, sigma) in enumerate([(2000, (2.0, 2.0, 0.05), 0.02),
                                          (3000, (1.0, 1.0, 0.02), 0.0)]):
        p, nrm = box_surface(n, size, sigma, 70 + i)
        key = f"plate-n{n}-t{size[2]:g}"
        closed_seed_variants(c, "thin-plate", key, p, nrm, centre,
                             sources=["auto", "explicit", "normals", "manifold+insert"])

    # k labels (regions)
    a, _ = sphere(800, 0.003, 80)
    b, _ = sphere(800, 0.003, 81, radius=0.7, center=(2.2, 0, 0))
    key = "two-spheres"
    c.array(key, np.vstack([a, b]))
    c.closed(f"{key}-regions", "k-label", key,
             regions={"$arrays": [c.array(f"{key}/r0", centre)["$array"],
                                  c.array(f"{key}/r1", [[2.2, 0, 0]])["$array"]]})
    c.closed(f"{key}-explicit-both", "k-label", key,
             inside=c.array(f"{key}/inside", [[0, 0, 0], [2.2, 0, 0]]))
    c.closed(f"{key}-auto", "k-label", key)
    c.closed(f"{key}-regions-manifold", "k-label", key, make_manifold=True,
             regions={"$arrays": [f"{key}/r0", f"{key}/r1"]})
    outer, _ = sphere(1500, 0.003, 82)
    inner, _ = sphere(700, 0.003, 83, radius=0.5)
    key = "nested-spheres"
    c.array(key, np.vstack([outer, inner]))
    c.array(f"{key}/centre", centre)
    c.array(f"{key}/shell", [[0.75, 0, 0], [-0.75, 0, 0]])
    c.closed(f"{key}-regions", "k-label", key, regions={"$arrays": [f"{key}/centre", f"{key}/shell"]})
    c.closed(f"{key}-regions-reversed", "k-label", key,
             regions={"$arrays": [f"{key}/shell", f"{key}/centre"]})
    c.closed(f"{key}-hollow", "k-label", key, inside={"$array": f"{key}/shell"},
             outside={"$array": f"{key}/centre"})
    c.closed(f"{key}-auto", "k-label", key)
    c.closed(f"{key}-regions-insert", "k-label", key, insert_skipped_points=True,
             regions={"$arrays": [f"{key}/centre", f"{key}/shell"]})
    t, _ = torus(1500, 1.0, 0.3, 0.003, 84)
    s, _ = sphere(600, 0.003, 85, radius=0.4, center=(0, 0, 0))
    key = "torus-around-sphere"
    c.array(key, np.vstack([t, s]))
    c.closed(f"{key}-regions", "k-label", key, regions={"$arrays": [
        c.array(f"{key}/r0", core_circle(5))["$array"], c.array(f"{key}/r1", centre)["$array"]]})
    c.closed(f"{key}-regions-outside", "k-label", key,
             regions={"$arrays": [f"{key}/r0", f"{key}/r1"]},
             outside=c.array(f"{key}/outside", [[0, 0, 0.6]]))
    row = [sphere(600, 0.004, 86 + k, radius=0.5, center=(1.05 * k, 0, 0))[0] for k in range(3)]
    key = "three-spheres-touching"
    c.array(key, np.vstack(row))
    c.closed(f"{key}-regions", "k-label", key, regions={"$arrays": [
        c.array(f"{key}/r{k}", [[1.05 * k, 0, 0]])["$array"] for k in range(3)]})
    c.closed(f"{key}-regions-2groups", "k-label", key, regions={"$arrays": [
        c.array(f"{key}/g0", [[0, 0, 0], [2.1, 0, 0]])["$array"], f"{key}/r1"]})

    # degenerate: cospherical, grids, lattice, symmetric solids
    for n in (200, 1000):
        p, nrm = sphere(n, 0.0, 90 + n)
        closed_seed_variants(c, "degenerate", f"cospherical-n{n}", p, nrm, centre,
                             sources=["auto", "explicit", "normals"])
    th, ph = np.meshgrid(np.linspace(0, np.pi, 12)[1:-1], np.linspace(0, 2 * np.pi, 24, endpoint=False),
                         indexing="ij")
    latlong = np.vstack([np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)],
                                  -1).reshape(-1, 3), [[0, 0, 1.0], [0, 0, -1.0]]])
    closed_seed_variants(c, "degenerate", "latlong-sphere", latlong, latlong, centre,
                         sources=["auto", "explicit"])
    for k in (5, 6):
        g = np.stack(np.meshgrid(*[np.arange(float(k))] * 3, indexing="ij"), -1).reshape(-1, 3)
        closed_seed_variants(c, "degenerate", f"grid-{k}", g, None, [[(k - 1) / 2] * 3],
                             sources=["auto", "explicit"])
        surf = g[np.any((g == 0) | (g == k - 1), axis=1)]
        closed_seed_variants(c, "degenerate", f"lattice-cube-surface-{k}", surf, None,
                             [[(k - 1) / 2] * 3], sources=["auto", "explicit", "manifold"])
    phi = (1 + 5 ** 0.5) / 2
    ico = np.array([[0, s1, s2 * phi] for s1 in (-1, 1) for s2 in (-1, 1)], dtype=np.float64)
    ico = np.vstack([ico, np.roll(ico, 1, axis=1), np.roll(ico, 2, axis=1)])
    closed_seed_variants(c, "degenerate", "icosahedron", ico, None, centre,
                         sources=["explicit", "auto"])
    oct_ = np.vstack([np.eye(3), -np.eye(3)])
    closed_seed_variants(c, "degenerate", "octahedron", oct_, None, centre, sources=["explicit"])
    a = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    prism = np.vstack([np.stack([np.cos(a), np.sin(a), np.full(16, z)], 1) for z in (-0.3, 0.0, 0.3)])
    closed_seed_variants(c, "degenerate", "polygon-prism", prism, None, centre,
                         sources=["explicit", "auto"])
    rng = np.random.default_rng(95)
    rounded = np.round(sphere(1500, 0.0, 96)[0] * 8) / 8  # coordinates on a 1/8 grid
    rounded = rounded[np.unique(rounded, axis=0, return_index=True)[1]]
    closed_seed_variants(c, "degenerate", "rounded-sphere", rng.permutation(rounded), None,
                         centre, sources=["auto", "explicit"])

    # duplicates and near-duplicates
    p, nrm = sphere(1000, 0.005, 100)
    rng = np.random.default_rng(101)
    for share in (0.05, 0.3):
        extra = rng.choice(1000, int(share * 1000), replace=False)
        order = rng.permutation(1000 + extra.size)
        q, qn = np.vstack([p, p[extra]])[order], np.vstack([nrm, nrm[extra]])[order]
        closed_seed_variants(c, "duplicates", f"sphere-dup{share:g}", q, qn, centre,
                             sources=["auto", "explicit", "normals", "manifold+insert"])
    q = np.vstack([p, p[:50] + 1e-13, p[50:100] * (1 + 1e-15)])
    closed_seed_variants(c, "duplicates", "sphere-near-dup", q, None, centre,
                         sources=["auto", "explicit"])
    tp, tn = torus(1500, 1.0, 0.3, 0.003, 102)
    q = np.vstack([tp, tp[::10], tp[::25]])
    closed_seed_variants(c, "duplicates", "torus-dup", q, None, core_circle(4),
                         sources=["auto", "explicit", "manifold"])

    # PyMeshLab's samples
    if include_samples:
        for name, sources in [
                ("bunny.obj", ["auto", "explicit", "normals", "manifold", "insert",
                               "manifold+insert", "persistence-1.5"]),
                ("bunny10k_textured.obj", ["auto", "explicit", "normals", "manifold+insert"]),
                ("cow.obj", ["auto", "explicit", "normals", "manifold", "insert"]),
                ("bone.ply", ["auto", "explicit", "normals", "manifold+insert"]),
                ("airplane.obj", ["auto", "normals", "manifold+insert", "persistence-1.5"]),
                ("chameleon.pts", ["auto", "auto-manifold", "persistence-1.5"]),
                ("cube.obj", ["auto", "explicit"])]:
            v, nrm, stride = sample_mesh(name)
            key = f"pymeshlab-{os.path.splitext(name)[0]}"
            # explicit seed: the vertex centroid (inside for these shapes; recorded either way)
            closed_seed_variants(c, "pymeshlab", key, v, nrm, v.mean(axis=0, keepdims=True),
                                 sources=sources)
        v, _, _ = sample_mesh(os.path.join("rangemaps", "face000.ply"))
        c.array("pymeshlab-face000", v)
        c.closed("pymeshlab-face000-auto-error", "error", "pymeshlab-face000")
        c.closed("pymeshlab-face000-persistence1.01", "pymeshlab", "pymeshlab-face000",
                 seeds="persistence", min_persistence=1.01)
        # open patch on the scan: one vertex per angular sector, not Delaunay neighbours
        cen = v.mean(axis=0)
        _, _, vt = np.linalg.svd(v - cen, full_matrices=False)
        uv = (v - cen) @ vt[:2].T
        ang, rad = np.arctan2(uv[:, 1], uv[:, 0]), np.linalg.norm(uv, axis=1)
        for sectors, quant in ((36, 0.85), (24, 0.6)):
            sector = ((ang + np.pi) / (2 * np.pi) * sectors).astype(int) % sectors
            loop = []
            for s in range(sectors):
                members = np.flatnonzero(sector == s)
                q = np.quantile(rad[members], quant)
                loop.append(members[np.argmin(np.abs(rad[members] - q))])
            b = c.array(f"pymeshlab-face000/loop{sectors}", np.r_[loop, loop[0]], np.int64)
            c.open(f"pymeshlab-face000-open-loop{sectors}", "open", "pymeshlab-face000",
                   boundary=b, tags=("routed",))
        c.open("pymeshlab-face000-open-loop24-manifold", "open", "pymeshlab-face000",
               boundary={"$array": "pymeshlab-face000/loop24"}, make_manifold=True,
               tags=("routed", "make_manifold"))
        v, _, _ = sample_mesh("bunny.obj")
        key = "pymeshlab-bunny"
        lo, hi = v[:, 1].min(), v[:, 1].max()
        for frac in (0.3, 0.6):
            ring = np.flatnonzero(np.abs(v[:, 1] - (lo + frac * (hi - lo))) < 0.004)
            cx = v[ring].mean(axis=0)
            ring = ring[np.argsort(np.arctan2(v[ring, 2] - cx[2], v[ring, 0] - cx[0]))][::3]
            b = c.array(f"{key}/ring{frac:g}", np.r_[ring, ring[0]], np.int64)
            c.open(f"{key}-open-ring{frac:g}", "open", key, boundary=b, tags=("routed",))

    # Reconstructor: several calls on one triangulation (reseeding on the kept forest)
    p, nrm = sphere(1500, 0.005, 110)
    key = "sphere-n1500-reseed"
    c.array(key, p)
    c.array(f"{key}/normals", nrm)
    c.array(f"{key}/a", centre)
    c.array(f"{key}/b", [[0.5, 0.0, 0.0]])
    c.array(f"{key}/out", [[0.0, 0.0, 0.0]])
    c.array(f"{key}/shell", [[0.9, 0, 0]])
    calls = [{"method": "closed", "kwargs": {"inside": {"$array": f"{key}/a"}}},
             {"method": "closed", "kwargs": {"seeds": "persistence"}},
             {"method": "closed", "kwargs": {"inside": {"$array": f"{key}/b"},
                                             "outside": {"$array": f"{key}/out"}}},
             {"method": "closed", "kwargs": {"normals": {"$array": f"{key}/normals"}}},
             {"method": "closed", "kwargs": {"regions": {"$arrays": [f"{key}/a", f"{key}/shell"]}}},
             {"method": "closed", "kwargs": {"inside": {"$array": f"{key}/a"},
                                             "make_manifold": True,
                                             "insert_skipped_points": True}},
             {"method": "closed", "kwargs": {"inside": {"$array": f"{key}/a"}}}]
    c.add(f"{key}-7calls", "reconstructor", key, "Reconstructor", calls)
    c.add(f"{key}-7calls-noreuse", "reconstructor", key, "Reconstructor", calls,
          init={"reuse": False})
    tp, tn = torus(2000, 1.0, 0.3, 0.005, 111)
    key = "torus-n2000-reseed"
    c.array(key, tp)
    calls = [{"method": "closed", "kwargs": {}},
             {"method": "closed", "kwargs": {"inside": c.array(f"{key}/core", core_circle(3))}},
             {"method": "closed", "kwargs": {"inside": c.array(f"{key}/one", [[1.0, 0, 0]])}},
             {"method": "closed", "kwargs": {"inside": {"$array": f"{key}/core"},
                                             "outside": c.array(f"{key}/hole", centre)}},
             {"method": "closed", "kwargs": {"inside": c.array(f"{key}/bad", [[9.0, 0, 0]])}},
             {"method": "closed", "kwargs": {"inside": {"$array": f"{key}/one"},
                                             "make_manifold": True}}]
    c.add(f"{key}-6calls", "reconstructor", key, "Reconstructor", calls)
    mp, _, mins = multi_torus(2000, 2, 0.12, 0.001, 112)
    key = "multitorus-g2-reseed"
    c.array(key, mp)
    calls = [{"method": "closed", "kwargs": {"inside": c.array(f"{key}/inside", mins)}},
             {"method": "closed", "kwargs": {"inside": c.array(f"{key}/one", mins[:1])}},
             {"method": "closed", "kwargs": {}},
             {"method": "closed", "kwargs": {"inside": {"$array": f"{key}/inside"}}}]
    c.add(f"{key}-4calls", "reconstructor", key, "Reconstructor", calls)

    # open patches, Delaunay: routed rims, small caps, annuli, other boundary forms
    for n_cap, rim_n, sigma, seed in [(1000, 48, 0.002, 120), (2000, 64, 0.005, 121),
                                      (3000, 96, 0.002, 122), (1500, 40, 0.02, 123)]:
        p = hemisphere_with_clutter(n_cap, rim_n, sigma, seed)
        key = f"hemisphere-n{n_cap}-rim{rim_n}"
        c.array(key, p)
        full = c.array(f"{key}/rim", np.r_[np.arange(rim_n), 0], np.int64)
        c.open(f"{key}-rim", "open", key, boundary=full)
        c.open(f"{key}-rim-reversed", "open", key,
               boundary=c.array(f"{key}/rim-rev", np.r_[np.arange(rim_n), 0][::-1], np.int64))
        for step in (4, 8):
            c.open(f"{key}-rim-every{step}", "open", key, tags=("routed",),
                   boundary=c.array(f"{key}/rim{step}", np.r_[np.arange(0, rim_n, step), 0],
                                    np.int64))
        c.open(f"{key}-rim-manifold", "open", key, boundary=full, make_manifold=True,
               tags=("make_manifold",))
        perm = np.random.default_rng(seed).permutation(rim_n)
        c.open(f"{key}-rim-vertex-set", "open", key,
               boundary_vertices=c.array(f"{key}/rimset", perm, np.int64))
        c.closed(f"{key}-closed-auto", "open-cloud-closed", key)
    for n, sigma, seed, height, k in [(3000, 1e-5, 130, 0.9, 30), (2000, 0.003, 131, 0.5, 12),
                                      (1200, 0.01, 132, 0.0, 10), (2500, 0.002, 133, -0.7, 16)]:
        p, _ = sphere(n, sigma, seed)
        key = f"sphere-n{n}-cap{height:g}"
        c.array(key, p)
        loop = nearest_loop(p, circle_targets(k, height, np.sqrt(1 - height ** 2)))
        c.open(f"{key}-open", "open", key, boundary=c.array(f"{key}/loop", loop, np.int64),
               tags=("routed",))
    # two loops on a capsule: an annulus around the tube
    p, _ = capsule(2500, 0.2, 2.0, 0.01, 140)
    key = "capsule-annulus"
    c.array(key, p)
    la = nearest_loop(p, circle_targets(14, 0.5, 0.2, axis=0))
    lb = nearest_loop(p, circle_targets(14, 1.5, 0.2, axis=0))[::-1]
    c.open(f"{key}-two-loops", "open", key, tags=("routed",),
           boundary={"$arrays": [c.array(f"{key}/la", la, np.int64)["$array"],
                                 c.array(f"{key}/lb", lb, np.int64)["$array"]]})
    c.open(f"{key}-one-loop", "open", key, boundary={"$array": f"{key}/la"}, tags=("routed",))
    edges = np.stack([la[:-1], la[1:]], axis=1)
    c.open(f"{key}-edges-form", "open", key, tags=("routed",),
           boundary_edges=c.array(f"{key}/edges", edges, np.int64))
    # a meridian loop around the tube of a torus, and a loop around its hole
    tp, _ = torus(2500, 1.0, 0.3, 0.003, 141)
    key = "torus-n2500-open"
    c.array(key, tp)
    a = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    meridian = np.stack([1 + 0.3 * np.cos(a), np.zeros(12), 0.3 * np.sin(a)], axis=1)
    c.open(f"{key}-meridian", "open", key, tags=("routed",),
           boundary=c.array(f"{key}/meridian", nearest_loop(tp, meridian), np.int64))
    c.open(f"{key}-equator", "open", key, tags=("routed",),
           boundary=c.array(f"{key}/equator", nearest_loop(tp, core_circle(16, R=1.3)
                                                           + [0, 0, 0.0]), np.int64))
    c.open(f"{key}-meridian-manifold", "open", key, make_manifold=True,
           boundary={"$array": f"{key}/meridian"}, tags=("routed", "make_manifold"))
    # Reconstructor: open patches after a closed call on the same triangulation
    p = hemisphere_with_clutter(2000, 48, 0.003, 150)
    key = "hemisphere-reseed"
    c.array(key, p)
    calls = [{"method": "open", "kwargs": {"boundary": c.array(f"{key}/rim", np.r_[np.arange(48), 0], np.int64)}},
             {"method": "closed", "kwargs": {"inside": c.array(f"{key}/in", [[0, 0, 0.5]])}},
             {"method": "open", "kwargs": {"boundary": c.array(f"{key}/rim6", np.r_[np.arange(0, 48, 6), 0], np.int64)}},
             {"method": "open", "kwargs": {"boundary": {"$array": f"{key}/rim"},
                                           "make_manifold": True}}]
    c.add(f"{key}-4calls", "reconstructor", key, "Reconstructor", calls, tags=("routed",))

    # Cech variant
    for n_cap, rim_n, sigma, seed, radius in [(300, 16, 0.01, 160, 0.35), (300, 16, 0.01, 161, 0.3),
                                              (400, 24, 0.005, 162, 0.3), (250, 12, 0.02, 163, 0.4),
                                              (350, 20, 0.002, 164, 0.32)]:
        p = hemisphere_with_clutter(n_cap, rim_n, sigma, seed)
        key = f"cech-hemisphere-n{n_cap}-s{seed}"
        c.array(key, p)
        c.open(f"{key}-r{radius:g}", "cech", key, complex="cech", radius=radius,
               boundary=c.array(f"{key}/rim", np.r_[np.arange(rim_n), 0], np.int64))
        c.open(f"{key}-r{radius:g}-every4", "cech", key, complex="cech", radius=radius,
               tags=("routed",),
               boundary=c.array(f"{key}/rim4", np.r_[np.arange(0, rim_n, 4), 0], np.int64))
    p = hemisphere_with_clutter(300, 16, 0.01, 166)
    key = "cech-hemisphere-reseed"
    c.array(key, p)
    rim = c.array(f"{key}/rim", np.r_[np.arange(16), 0], np.int64)
    calls = [{"method": "open", "kwargs": {"boundary": rim, "complex": "cech", "radius": 0.35}},
             {"method": "open", "kwargs": {"boundary": rim}},
             {"method": "open", "kwargs": {"boundary": rim, "complex": "cech", "radius": 0.3}},
             {"method": "open", "kwargs": {"complex": "cech", "radius": 0.35, "boundary":
                                           c.array(f"{key}/rim4", np.r_[0:16:4, 0], np.int64)}}]
    c.add(f"{key}-4calls", "cech", key, "Reconstructor", calls, tags=("routed",))
    p, _ = sphere(400, 0.005, 165)
    key = "cech-sphere-n400"
    c.array(key, p)
    c.open(f"{key}-cap", "cech", key, complex="cech", radius=0.3, tags=("routed",),
           boundary=c.array(f"{key}/loop", nearest_loop(p, circle_targets(8, 0.6, 0.8)), np.int64))

    # errors: the answer today is an exception
    key = "sphere-n600-s0.005"
    E = "error"
    c.closed("error-inside-outside-hull", E, key, inside=c.array("err/far", [[5.0, 5.0, 5.0]]))
    c.closed("error-inside-outside-clash", E, key, inside={"$array": f"{key}/inside"},
             outside={"$array": f"{key}/inside"})
    c.closed("error-seeds-unknown", E, key, seeds="magic")
    c.closed("error-regions-empty", E, key, regions=[])
    c.closed("error-regions-and-inside", E, key, regions={"$arrays": [f"{key}/inside"]},
             inside={"$array": f"{key}/inside"})
    c.closed("error-explicit-without-inside", E, key, seeds="explicit")
    c.closed("error-normals-missing", E, key, seeds="normals")
    c.closed("error-min-persistence-below-1", E, key, min_persistence=0.5)
    c.closed("error-min-persistence-huge", E, key, min_persistence=1e9)
    c.closed("error-normals-wrong-count", E, key, normals=c.array("err/normals3", np.ones((3, 3))))
    c.closed("error-normals-zero", E, key, normals=c.array("err/normals0", np.zeros((600, 3))))
    c.closed("sphere-n600-s0.005-normals-inward", "sphere", key,
             normals=c.array("sphere-n600-s0.005/normals-inward", -np.asarray(c.arrays[f"{key}/normals"])))
    c.closed("error-make-manifold-not-bool", E, key, make_manifold="yes")
    c.array("err/coplanar", np.c_[np.random.default_rng(170).uniform(size=(50, 2)), np.zeros(50)])
    c.closed("error-coplanar", E, "err/coplanar")
    c.array("err/three", [[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    c.closed("error-three-points", E, "err/three")
    nanp = np.array(c.arrays[key])
    nanp[7, 1] = np.nan
    c.array("err/nan", nanp)
    c.closed("error-nan", E, "err/nan")
    c.array("err/duplicate-only", np.tile([[0.5, 0.25, 0.125]], (10, 1)))
    c.closed("error-all-duplicates", E, "err/duplicate-only")
    key = "hemisphere-n1000-rim48"
    c.open("error-open-not-closed", E, key,
           boundary=c.array("err/notclosed", np.arange(10), np.int64))
    c.open("error-open-repeated-vertex", E, key,
           boundary=c.array("err/repeat", [0, 1, 2, 1, 3, 0], np.int64))
    c.open("error-open-two-vertices", E, key, boundary=c.array("err/short", [0, 1, 0], np.int64))
    c.open("error-open-index-too-large", E, key,
           boundary=c.array("err/big", [0, 1, 10 ** 6, 0], np.int64))
    c.open("error-open-edges-not-cycle", E, key,
           boundary_edges=c.array("err/path", [[0, 1], [1, 2]], np.int64))
    c.open("error-open-two-forms", E, key, boundary={"$array": f"{key}/rim"},
           boundary_vertices={"$array": f"{key}/rimset"})
    c.open("error-open-vertex-set-ambiguous", E, key,
           boundary_vertices=c.array("err/blob", np.arange(48, 120), np.int64))
    c.open("error-cech-radius-missing", E, key, complex="cech", boundary={"$array": f"{key}/rim"})
    c.open("error-cech-radius-too-small", E, key, complex="cech", radius=0.01,
           boundary={"$array": f"{key}/rim"})
    c.open("error-cech-make-manifold", E, key, complex="cech", radius=0.3, make_manifold=True,
           boundary={"$array": f"{key}/rim"})
    c.open("error-complex-unknown", E, key, complex="alpha", boundary={"$array": f"{key}/rim"})
    # two far apart components: the Cech 1-skeleton has no path between them
    a, _ = sphere(150, 0.01, 171)
    b, _ = sphere(150, 0.01, 172, center=(5.0, 0, 0))
    c.array("err/apart", np.vstack([a, b]))
    c.open("error-cech-no-path", E, "err/apart", complex="cech", radius=0.4,
           boundary=c.array("err/apart-loop", [0, 1, 150, 0], np.int64))
    return c


# --------------------------------------------------------------------------

def _strip(results):
    """Results as stored in the JSON (the triples go to faces.npz)."""
    out = []
    for r in results:
        r = dict(r)
        r.pop("triples", None)
        out.append(r)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=HERE, help="output folder (default: next to this script)")
    ap.add_argument("--no-samples", action="store_true", help="skip PyMeshLab's samples")
    ap.add_argument("--only", default=None, help="substring: build only the matching cases")
    args = ap.parse_args(argv)

    import lexfilter

    c = build_cases(include_samples=not args.no_samples)
    cases = [x for x in c.cases if args.only is None or args.only in x["id"]]
    faces = {}
    differ = []
    t_all = time.perf_counter()
    for i, case in enumerate(cases):
        t0 = time.perf_counter()
        arrays = c.arrays
        per_backend = {be: _golden.run_case(case, arrays, be) for be in case["backends"]}
        stored = {be: _strip(res) for be, res in per_backend.items()}
        first = stored[case["backends"][0]]
        if all(stored[be] == first for be in case["backends"]):
            case["expected"] = {"all": first}
        else:
            case["expected"] = stored
            fields = sorted({k for j in range(len(case["calls"]))
                             for k in set(stored["cgal"][j]) | set(stored["qhull"][j])
                             if stored["cgal"][j].get(k) != stored["qhull"][j].get(k)})
            case["backends_differ"] = fields
            differ.append((case["id"], fields))
        for res in per_backend.values():
            for r in res:
                if "triples" in r:
                    faces[r["sorted_sha256"]] = _golden.encode_sorted_faces(r["triples"])
        routed = [len(r.get("measures", {}).get("routed_segments", ())) for r in first]
        if "routed" in case["tags"]:
            assert any(routed), f"{case['id']}: tagged routed but nothing was routed"
        summary = ", ".join(r["error"]["class"] if "error" in r else
                            f"{r['n_faces']} faces g={r['measures']['topology']['genus']}"
                            for r in first)
        print(f"[{i + 1}/{len(cases)}] {case['id']}: {summary}"
              f"{' (backends differ: ' + ','.join(case['backends_differ']) + ')' if 'backends_differ' in case else ''}"
              f"  {time.perf_counter() - t0:.2f}s", flush=True)

    used = {case["cloud"] for case in cases}

    def refs(v):
        if isinstance(v, dict):
            if set(v) == {"$array"}:
                yield v["$array"]
            elif set(v) == {"$arrays"}:
                yield from v["$arrays"]
            else:
                for x in v.values():
                    yield from refs(x)
        elif isinstance(v, list):
            for x in v:
                yield from refs(x)

    for case in cases:
        used.update(refs(case["init"]))
        for call in case["calls"]:
            used.update(refs(call["kwargs"]))
    os.makedirs(args.out, exist_ok=True)
    # inputs in shards of at most SHARD_BYTES raw bytes (random floats hardly compress),
    # so that no file in the repository grows past ~3 MB
    for old in os.listdir(args.out):
        if old.startswith("clouds-") and old.endswith(".npz"):
            os.remove(os.path.join(args.out, old))
    shards, size = [{}], 0
    for k, v in sorted(c.arrays.items()):
        if k not in used:
            continue
        if size + v.nbytes > SHARD_BYTES and shards[-1]:
            shards.append({})
            size = 0
        shards[-1][k] = v
        size += v.nbytes
    for i, shard in enumerate(shards):
        np.savez_compressed(os.path.join(args.out, f"clouds-{i}.npz"), **shard)
    np.savez_compressed(os.path.join(args.out, "faces.npz"), **dict(sorted(faces.items())))
    meta = {"generator": "tests/golden/make_golden.py",
            "frozen_from": "the numba pipeline (issue 17), lexfilter " + lexfilter.__version__,
            "numpy": np.__version__, "cases": cases}
    with open(os.path.join(args.out, "cases.json"), "w") as fh:
        json.dump(meta, fh, indent=1, sort_keys=False)
        fh.write("\n")
    fam = collections.Counter(case["family"] for case in cases)
    n_calls = sum(len(case["calls"]) for case in cases)
    n_err = sum("error" in r for case in cases for res in case["expected"].values() for r in res)
    print(f"{len(cases)} cases, {n_calls} calls, {len(faces)} distinct face sets, "
          f"{n_err} error results, {time.perf_counter() - t_all:.1f}s")
    for k, v in sorted(fam.items()):
        print(f"  {k}: {v}")
    print(f"backends differ on {len(differ)} case(s):")
    for cid, fields in differ:
        print(f"  {cid}: {', '.join(fields)}")
    for name in [f"clouds-{i}.npz" for i in range(len(shards))] + ["faces.npz", "cases.json"]:
        print(f"  {name}: {os.path.getsize(os.path.join(args.out, name)) / 1e6:.2f} MB")


if __name__ == "__main__":
    main()
