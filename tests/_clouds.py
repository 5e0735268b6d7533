"""Synthetic clouds with known topology, and PyMeshLab's shipped sample meshes."""

import functools
import os

import numpy as np
import pytest


def sphere(n, sigma=0.002, seed=0, radius=1.0, center=(0.0, 0.0, 0.0)):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    return p * radius * (1 + sigma * rng.normal(size=(n, 1))) + np.asarray(center)


def fibonacci_sphere(n):
    """n points spread evenly on the unit sphere (the Fibonacci lattice), noise-free."""
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = np.pi * (1 + 5 ** 0.5) * i
    return np.stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi),
                     np.cos(phi)], axis=1)


def torus(n, R=1.0, r=0.3, sigma=0.002, seed=0):
    rng = np.random.default_rng(seed)
    u = np.empty(0)
    v = np.empty(0)
    while u.size < n:  # area-uniform by rejection on the tube angle
        uu, vv = rng.uniform(0, 2 * np.pi, (2, 2 * n))
        keep = rng.uniform(0, R + r, 2 * n) < R + r * np.cos(vv)
        u, v = np.r_[u, uu[keep]], np.r_[v, vv[keep]]
    u, v = u[:n], v[:n]
    rr = r + sigma * R * rng.normal(size=n)
    return np.stack([(R + rr * np.cos(v)) * np.cos(u), (R + rr * np.cos(v)) * np.sin(u),
                     rr * np.sin(v)], axis=1)


def write_ply(path, points, *, binary=False):
    """A minimal PLY of vertices only, written by hand (tests need broken files too); returns str(path)."""
    points = np.asarray(points)
    header = (f"ply\nformat {'binary_little_endian' if binary else 'ascii'} 1.0\n"
              f"element vertex {len(points)}\nproperty float x\nproperty float y\n"
              f"property float z\nend_header\n")
    with open(path, "wb" if binary else "w") as fh:
        if binary:
            fh.write(header.encode())
            fh.write(np.asarray(points, dtype="<f4").tobytes())
        else:
            fh.write(header)
            np.savetxt(fh, points, fmt="%.7g")
    return str(path)


def core_circle(k=4, R=1.0):
    a = np.linspace(0, 2 * np.pi, k, endpoint=False)
    return np.stack([R * np.cos(a), R * np.sin(a), np.zeros(k)], axis=1)


def sample_mesh_dir():
    pymeshlab = pytest.importorskip("pymeshlab")
    d = os.path.join(os.path.dirname(pymeshlab.__file__), "tests", "sample_meshes")
    if not os.path.isdir(d):
        pytest.skip("this PyMeshLab ships no tests/sample_meshes")
    return d


@functools.lru_cache(maxsize=None)
def sample_vertices(name):
    """Vertices of one of PyMeshLab's sample meshes, loaded through PyMeshLab."""
    import pymeshlab

    path = os.path.join(sample_mesh_dir(), name)
    if not os.path.exists(path):
        pytest.skip(f"PyMeshLab sample {name} not shipped with this version")
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    m = ms.current_mesh()
    return np.array(m.vertex_matrix(), dtype=np.float64), np.array(m.face_matrix(), dtype=np.int64)


def hemisphere_with_clutter(n_cap, rim_n=96, seed=0, sigma=0.002):
    """Rim circle (indices 0..rim_n-1) + noisy upper cap + 10% clutter below."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi, rim_n, endpoint=False)
    rim = np.stack([np.cos(t), np.sin(t), np.zeros(rim_n)], axis=1)
    v = rng.normal(size=(3 * n_cap, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    cap = v[v[:, 2] > 0.03][:n_cap - rim_n]
    cap *= 1 + sigma * rng.normal(size=(cap.shape[0], 1))
    clutter = rng.uniform([-1, -1, -0.7], [1, 1, -0.1], size=(n_cap // 10, 3))
    return np.vstack([rim, cap, clutter]), rim_n, n_cap
