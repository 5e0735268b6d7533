"""The benchmark-side prototype labelling of issue 19 (benchmarks/_autoseeds_proto.py)."""

import os
import sys

import numpy as np
import pytest

# imported under the name the benchmark's child processes use: numba's on-disk
# cache of the kernels records the module name
# appended: tests/ stays first (both folders have a _clouds module)
sys.path.append(os.path.join(os.path.dirname(os.path.dirname(__file__)), "benchmarks"))
proto = pytest.importorskip("_autoseeds_proto")


def test_circumsphere_of_a_regular_tetrahedron():
    p = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=np.float64)
    c, r = proto.circumspheres(p, np.array([[0, 1, 2, 3]]))
    np.testing.assert_allclose(c[0], 0, atol=1e-12)
    assert r[0] == pytest.approx(np.sqrt(3))


def test_flat_tetrahedron_has_infinite_radius():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=np.float64)
    _, r = proto.circumspheres(p, np.array([[0, 1, 2, 3]]))
    assert np.isinf(r[0])


def _sphere(n, seed):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 3))
    return p / np.linalg.norm(p, axis=1, keepdims=True)


def test_sphere_labels_agree_with_the_inside():
    from lexfilter.reconstruction._reconstructor import Reconstructor
    rec = Reconstructor(_sphere(2000, 0), backend="qhull", reuse=False)
    labels, stats = proto.label_tetrahedra(rec)
    tets = rec.tetrahedralization.tetrahedra
    inside_truth = np.linalg.norm(rec.local_points[tets].mean(axis=1) + rec.centroid, axis=1) < 1
    n = tets.shape[0]
    confident = labels[:n] >= 0
    # every finite Delaunay tetrahedron of points on a sphere is inside it
    assert inside_truth.all()
    assert confident.mean() > 0.9 and (labels[:n][confident] == 1).all()
    assert labels[n] == 0  # the outside vertex


def test_two_tori_from_300_points():
    shapes = pytest.importorskip("benchmarks.shapes")
    s = shapes.make_shape("sparse_g2_300a", voxel_scale=2.0)
    r, stats = proto.reconstruct_labelled(s.points)
    t = r.topology
    assert t.watertight and t.manifold and t.components == 1
    assert t.genus == 2
    assert r.info.point_share == 1.0
    assert stats["inside"] > 0 and stats["outside"] > 0
