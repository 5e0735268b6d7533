"""Freeze the outputs of the engine's inside/outside labelling (issue 19, "Speed").

Run from the repository root, once, with the implementation to freeze::

    PYTHONPATH=$PWD python tests/golden/make_autolabel_golden.py

For each case it stores the cloud (and normals), triangulates it with the
engine's CGAL Delaunay (``_engine.delaunay_3d``), runs ``_engine.auto_label``
with the case's options and writes ``autolabel.npz`` next to this file: the
inputs, the SHA-256 of the triangulation (so that a changed Delaunay is told
apart from a changed labelling), the labels, seeds and confidences of every
tetrahedron and the reported counts. ``tests/test_autolabel_golden.py``
reruns them: a faster labelling must reproduce them bit for bit.

The clouds are stored, so this script only matters to regenerate the data
(which must not be done to make a changed implementation pass; a deliberate
change of the labelling's decisions regenerates it and says so in its commit).
"""

import hashlib
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
OUT = os.path.join(HERE, "autolabel.npz")

# reported counts compared exactly (two_sided_share too: it is a ratio of counts)
STATS = ("inside_seeds", "outside_seeds", "uncertain", "island_tets_dropped", "conflicts",
         "pole_pairs", "clusters_voted", "vote_iterations", "two_sided_share")


def triangulation_sha256(tets, nbrs):
    """SHA-256 of the tetrahedra and neighbours as little-endian int64, C order."""
    h = hashlib.sha256()
    for a in (tets, nbrs):
        h.update(np.ascontiguousarray(np.asarray(a, dtype="<i8")).tobytes())
    return h.hexdigest()


def _noisy_sphere(n, sigma, seed):
    # the cloud of benchmarks/bench_autolabel.py
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    return p * (1 + sigma * rng.normal(size=(n, 1)))


def _ply_points(path):
    import pymeshlab
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    return np.array(ms.current_mesh().vertex_matrix(), dtype=np.float64)


def _cases():
    """(id, cloud name, points, normals or None, options) of every case."""
    sys.path.insert(0, ROOT)
    from benchmarks import shapes

    def shape(name):
        return np.asarray(shapes.make_shape(name).points, dtype=np.float64)

    torus = _ply_points(os.path.join(ROOT, "sample_data", "torus.ply"))
    # float32 values (stored so), given to the engine as float64
    random_normals = np.random.default_rng(19).normal(size=torus.shape).astype(np.float32)
    multitorus = shape("multitorus_g2")
    out = [
        ("multitorus_g2", "multitorus_g2", multitorus, None, {}),
        ("multitorus_g2_tau0.5", "multitorus_g2", multitorus, None, {"tau": 0.5}),
        # pole pairs as strong as the strongest faces: they contradict some of them
        ("multitorus_g2_poles0.995", "multitorus_g2", multitorus, None, {"pole_weight": 0.995}),
        ("sparse_g2_300a", "sparse_g2_300a", shape("sparse_g2_300a"), None, {}),
        ("sparse_g2_300_thin", "sparse_g2_300_thin", shape("sparse_g2_300_thin"), None, {}),
        ("torus_noise0.5", "torus_noise0.5", shape("torus_noise0.5"), None, {}),
        ("sphere_noise2_out5", "sphere_noise2_out5", shape("sphere_noise2_out5"), None, {}),
        ("torus_density10", "torus_density10", shape("torus_density10"), None, {}),
        ("cgal_cheese", "cgal_cheese", shape("cgal_cheese"), None, {}),
        ("cgal_couplingdown", "cgal_couplingdown", shape("cgal_couplingdown"), None, {}),
        ("pml_cow", "pml_cow", shape("pml_cow"), None, {}),
        ("sample_torus", "sample_torus", torus, None, {}),
        ("sample_torus_random_normals", "sample_torus", torus, random_normals, {}),
        ("sample_torus_no_poles", "sample_torus", torus, None, {"pole_weight": 0.0}),
        ("sample_torus_poles0.995", "sample_torus", torus, None, {"pole_weight": 0.995}),
        ("sample_torus_tau0.98", "sample_torus", torus, None, {"tau": 0.98}),
        ("cgal_couplingdown_poles1", "cgal_couplingdown", shape("cgal_couplingdown"), None,
         {"pole_weight": 1.0}),
        ("noisy_sphere_20k", "noisy_sphere_20k", _noisy_sphere(20_000, 0.002, 0), None, {}),
    ]
    return out


def run_case(engine, points, normals, options, threads):
    """The triangulation and the labelling of one case."""
    tets, nbrs, _, _, _ = engine.delaunay_3d(points, threads=threads)
    lab = engine.auto_label(points, tets, nbrs, normals=normals, threads=threads, **options)
    return tets, nbrs, lab


def main():
    sys.path.insert(0, ROOT)
    from lexfilter import _engine

    arrays, meta = {}, []
    for cid, cloud, points, normals, options in _cases():
        if normals is not None:
            arrays[f"{cid}/normals"] = normals
            normals = np.asarray(normals, dtype=np.float64)
        tets, nbrs, lab = run_case(_engine, points, normals, options, threads=1)
        arrays[f"clouds/{cloud}"] = points
        arrays[f"{cid}/labels"] = lab["labels"]
        arrays[f"{cid}/seed"] = lab["seed"]
        arrays[f"{cid}/confidence"] = lab["confidence"]
        meta.append({"id": cid, "cloud": cloud, "options": options,
                     "normals": normals is not None,
                     "triangulation_sha256": triangulation_sha256(tets, nbrs),
                     "tetrahedra": int(tets.shape[0]),
                     "stats": {k: lab[k] for k in STATS}})
        print(cid, points.shape[0], "points", tets.shape[0], "tetrahedra",
              {k: lab[k] for k in STATS})
    arrays["cases.json"] = np.frombuffer(json.dumps(meta, indent=1).encode(), dtype=np.uint8)
    np.savez_compressed(OUT, **arrays)
    print("wrote", OUT, os.path.getsize(OUT), "bytes")


if __name__ == "__main__":
    main()
