"""Regenerate the bundled sample clouds (deterministic; run from the repo root).

    python sample_data/make_samples.py

Writes, through PyMeshLab (binary PLY):
- torus.ply (12k points, R = 1, r = 0.3, noise 0.2% of R) and
  torus_picked_points.pp: four inside seeds on the core circle, one outside
  seed in the hole;
- sphere.ply (8k points, noise 0.2%) and sphere_picked_points.pp (centre);
- hemisphere.ply (8k cap points + 10% clutter below) and
  hemisphere_picked_points.pp: 64 rim points in order, the boundary of the
  open patch.
"""

import os

import numpy as np
import pymeshlab

HERE = os.path.dirname(os.path.abspath(__file__))


def _save(name, points):
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=points), name)
    ms.save_current_mesh(os.path.join(HERE, name), binary=True, save_vertex_color=False)


def _pp(name, points, names):
    import sys
    sys.path.insert(0, os.path.dirname(HERE))
    from lexfilter.io import write_pickpoints
    write_pickpoints(os.path.join(HERE, name), points, names, data_file=name.split("_")[0])


def unit_vectors(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def torus(rng, n, R=1.0, r=0.3, sigma=0.002):
    u, v = rng.uniform(0, 2 * np.pi, (2, n))
    # area-uniform: accept v with density (R + r cos v)
    keep = rng.uniform(0, R + r, n) < R + r * np.cos(v)
    while keep.sum() < n:
        extra_u, extra_v = rng.uniform(0, 2 * np.pi, (2, n))
        u, v = np.r_[u, extra_u], np.r_[v, extra_v]
        keep = np.r_[keep, rng.uniform(0, R + r, n) < R + r * np.cos(extra_v)]
    u, v = u[keep][:n], v[keep][:n]
    rr = r + sigma * R * rng.normal(size=n)
    return np.stack([(R + rr * np.cos(v)) * np.cos(u), (R + rr * np.cos(v)) * np.sin(u),
                     rr * np.sin(v)], axis=1)


def main():
    rng = np.random.default_rng(20201)
    _save("torus.ply", torus(rng, 12000))
    ang = np.linspace(0, 2 * np.pi, 4, endpoint=False)
    seeds = np.stack([np.cos(ang), np.sin(ang), np.zeros(4)], axis=1)
    _pp("torus_picked_points.pp", np.vstack([seeds, [[0, 0, 0]]]),
        ["in1", "in2", "in3", "in4", "out_hole"])

    s = unit_vectors(rng, 8000) * (1 + 0.002 * rng.normal(size=(8000, 1)))
    _save("sphere.ply", s)
    _pp("sphere_picked_points.pp", [[0.0, 0.0, 0.0]], ["inside"])

    rim_n = 64
    t = np.linspace(0, 2 * np.pi, rim_n, endpoint=False)
    rim = np.stack([np.cos(t), np.sin(t), np.zeros(rim_n)], axis=1)
    cap = unit_vectors(rng, 12000)
    cap = cap[cap[:, 2] > 0.05][:8000 - rim_n]
    cap *= 1 + 0.002 * rng.normal(size=(cap.shape[0], 1))
    clutter = rng.uniform([-1, -1, -0.6], [1, 1, -0.1], size=(800, 3))
    _save("hemisphere.ply", np.vstack([rim, cap, clutter]))
    _pp("hemisphere_picked_points.pp", rim, [f"rim{i}" for i in range(rim_n)])


if __name__ == "__main__":
    main()
