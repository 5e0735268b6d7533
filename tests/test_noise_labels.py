"""Scale-aware seeds on noisy clouds (engine/src/noise_labels.hpp, issue 19): noise
wider than the sample spacing, with and without outliers, gets the right genus
from ``seeds="auto"`` without the persistence fallback; noise-free clouds keep
the ball labelling."""

import warnings

import numpy as np
import pytest

import lexfilter
from lexfilter.reconstruction._autolabel import label_tetrahedra
from lexfilter.reconstruction._reconstructor import Reconstructor


def _torus(n, rng, major=0.6, minor=0.25):
    """n area-uniform samples of a torus (rejection on the angle around the tube)."""
    chunks, total = [], 0
    while total < n:
        u, v, w = rng.random((3, 2 * n))
        theta, phi = 2 * np.pi * u, 2 * np.pi * v
        keep = w < (major + minor * np.cos(phi)) / (major + minor)
        ring = major + minor * np.cos(phi[keep])
        chunk = np.c_[ring * np.cos(theta[keep]), ring * np.sin(theta[keep]),
                      minor * np.sin(phi[keep])]
        chunks.append(chunk)
        total += chunk.shape[0]
    return np.vstack(chunks)[:n]


def _sphere(n, rng):
    p = rng.normal(size=(n, 3))
    return p / np.linalg.norm(p, axis=1, keepdims=True)


def _perturbed(points, rng, noise, outliers):
    """Gaussian noise (sigma = noise x bounding-box diagonal) and a share of uniform
    outliers in the box grown by 10 % (as benchmarks/shapes.py)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    noisy = points + rng.normal(scale=noise * np.linalg.norm(hi - lo), size=points.shape)
    k = int(round(outliers * points.shape[0] / (1 - outliers)))
    pad = 0.1 * (hi - lo)
    return np.vstack([noisy, rng.uniform(lo - pad, hi + pad, size=(k, 3))])


def _stats(points):
    rec = Reconstructor(points, backend="cgal", reuse=False)
    tt = rec.tetrahedralization
    return label_tetrahedra(rec.local_points, tt.tetrahedra, tt.neighbors).stats


NOISY = [
    # name, points, rng seed, genus: sigma 1-2 % of the diagonal, about the sample spacing
    ("torus, 1% noise", lambda rng: _perturbed(_torus(6000, rng), rng, 0.01, 0.0), 19, 1),
    ("torus, 1% noise, 5% outliers",
     lambda rng: _perturbed(_torus(6000, rng), rng, 0.01, 0.05), 19, 1),
    ("sphere, 2% noise, 5% outliers",
     lambda rng: _perturbed(_sphere(3000, rng), rng, 0.02, 0.05), 19, 0),
    # a draw where the ball labelling keeps the big balls inside and a seed on each side
    # of 55 % of the points, but puts wrong seeds in the noise layer (genus wrong, not a
    # 2-manifold even with make_manifold): only the thickness sees the noise
    ("sphere, 2% noise, 5% outliers, other draw",
     lambda rng: _perturbed(_sphere(3000, rng), rng, 0.02, 0.05), 0, 0),
]


@pytest.mark.parametrize("name, make, seed, genus", NOISY, ids=[c[0] for c in NOISY])
def test_noisy_clouds_get_the_genus_from_the_labelling(name, make, seed, genus):
    points = make(np.random.default_rng(seed))
    stats = _stats(points)
    assert stats["noise_mode"], stats
    assert stats["thickness"] >= 0.5  # the noise layer is as thick as it is wide
    assert stats["uncertain"] > 0 and stats["inside_seeds"] > 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # trusted: no unsure-labelling warning
        r = lexfilter.reconstruct_closed(points, make_manifold=True)
    assert r.seeds.source == "labelling", r.seeds.message  # not the persistence fallback
    assert "scale-aware seeds" in r.seeds.message
    t = r.topology
    assert (t.watertight, t.manifold, t.components, t.genus) == (True, True, 1, genus)


def test_the_ball_labelling_fails_on_noise_as_the_switch_expects():
    # what the switch reads off the ball labelling where the noise is wide
    rng = np.random.default_rng(19)
    stats = _stats(_perturbed(_torus(6000, rng), rng, 0.01, 0.0))
    assert stats["enclosed_outside_share"] > 0.5 and stats["ball_two_sided_share"] < 0.3
    assert stats["two_sided_share"] > stats["ball_two_sided_share"]


def test_outliers_are_counted_and_left_off_the_surface():
    rng = np.random.default_rng(5)
    clean = _perturbed(_sphere(3000, rng), rng, 0.02, 0.0)
    far = rng.uniform(-3, 3, size=(200, 3))
    far = far[np.linalg.norm(far, axis=1) > 1.6][:100]  # well away from the surface
    points = np.vstack([clean, far])
    stats = _stats(points)
    assert stats["outliers"] >= 0.9 * far.shape[0]
    r = lexfilter.reconstruct_closed(points, make_manifold=True)
    used = np.unique(r.faces)
    assert not np.isin(np.arange(clean.shape[0], points.shape[0]), used).any()
    assert r.topology.genus == 0 and r.topology.components == 1


@pytest.mark.parametrize("noise", [0.0, 0.001])
def test_clean_clouds_keep_the_ball_labelling(noise):
    rng = np.random.default_rng(7)
    points = _perturbed(_torus(4000, rng), rng, noise, 0.0)
    stats = _stats(points)
    assert not stats["noise_mode"] and stats["ball_two_sided_share"] > 0.9
    assert stats["thickness"] == 0  # not even computed
    r = lexfilter.reconstruct_closed(points)
    assert r.seeds.source == "labelling" and r.topology.genus == 1


def test_scale_aware_labels_do_not_depend_on_the_thread_count():
    rng = np.random.default_rng(11)
    points = _perturbed(_sphere(3000, rng), rng, 0.02, 0.05)
    rec = Reconstructor(points, backend="cgal", reuse=False)
    tt = rec.tetrahedralization
    one, two = (label_tetrahedra(rec.local_points, tt.tetrahedra, tt.neighbors, threads=k)
                for k in (1, 2))
    assert one.stats["noise_mode"] and two.stats["noise_mode"]
    assert np.array_equal(one.labels, two.labels) and np.array_equal(one.seed, two.seed)
    assert np.array_equal(one.confidence, two.confidence)


def test_the_switch_reads_the_frozen_ball_labelling():
    # tests/golden/autolabel.npz froze the ball labelling of sphere_noise2_out5 (2 %
    # noise, 5 % outliers) before this switch: with it on, the labels change there and
    # the ball labelling's share it read is the frozen one
    import json
    import os
    import sys

    from lexfilter import _engine

    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "golden"))
    import make_autolabel_golden as golden

    data = np.load(golden.OUT)
    case = next(c for c in json.loads(data["cases.json"].tobytes().decode())
                if c["cloud"] == "sphere_noise2_out5")
    points = data[f"clouds/{case['cloud']}"]
    _, _, lab = golden.run_case(_engine, points, None, case["options"], 1)
    assert lab["noise_mode"]
    assert lab["ball_two_sided_share"] == case["stats"]["two_sided_share"]
    assert not np.array_equal(lab["labels"], data[f"{case['id']}/labels"])


def _thickness(hood):
    """sqrt(smallest / middle eigenvalue) of each neighbourhood's covariance, (n, m, 3)."""
    mean = hood.mean(axis=1)
    cov = (np.einsum("nki,nkj->nij", hood, hood) / hood.shape[1]
           - np.einsum("ni,nj->nij", mean, mean))
    ev = np.linalg.eigvalsh(cov)
    return np.where(ev[:, 1] > 0, np.sqrt(np.maximum(ev[:, 0], 0) / ev[:, 1]), 0.0)


def _reference_spacing_stats(points, k=8, outlier_ratio=3.0):
    """Thickness and outlier count of the check's k-NN pass, from SciPy's kd-tree."""
    from scipy.spatial import cKDTree

    d, idx = cKDTree(points).query(points, k + 1)
    knn = d[:, k]
    thickness = _thickness(points[idx])  # the point itself first
    inlier = knn <= outlier_ratio * np.median(knn)
    _, near = cKDTree(points[inlier]).query(points, k)
    spacing = np.median(knn[inlier][near], axis=1)
    return np.median(thickness[inlier]), int(np.count_nonzero(knn > 2.5 * spacing))


@pytest.mark.parametrize("threads", [1, 2])
def test_the_neighbourhoods_searched_along_the_delaunay_graph_are_the_nearest(threads):
    # the check's k-NN pass follows the Delaunay graph (the kd-tree only where
    # distances tie): a neighbour it missed would change the thickness of its
    # neighbourhood and the spacing, so both are compared with SciPy's kd-tree
    from lexfilter import _engine

    rng = np.random.default_rng(23)
    points = _perturbed(_sphere(4000, rng), rng, 0.02, 0.05)
    tets, nbrs, *_ = _engine.delaunay_3d(points, threads=1)
    r = _engine.auto_label(points, tets, nbrs, threads=threads)
    assert r["noise_mode"]  # the whole pass ran
    thickness, outliers = _reference_spacing_stats(points)
    assert r["thickness"] == pytest.approx(thickness, rel=1e-9)
    assert r["outliers"] == outliers > 0


@pytest.mark.parametrize("threads", [1, 2])
def test_the_thickness_estimate_is_the_median_over_every_stride_th_vertex(threads):
    # a mildly noisy cloud (a seed on each side of 0.3-0.9 of the points) is first
    # estimated on every stride-th vertex, searched by walks around each vertex's
    # tetrahedra; thin, it ends there (no full k-NN pass) with that estimate
    from scipy.spatial import cKDTree

    from lexfilter import _engine

    rng = np.random.default_rng(3)
    points = _perturbed(_sphere(50_000, rng), rng, 0.0012, 0.0)
    tets, nbrs, *_ = _engine.delaunay_3d(points, threads=1)
    r = _engine.auto_label(points, tets, nbrs, threads=threads)
    assert 0.3 <= r["ball_two_sided_share"] < 0.9 and "noise_knn" not in r["timings"]
    vertices = points[np.unique(tets)]
    probes = vertices[::max(1, vertices.shape[0] // 20000)]
    assert probes.shape[0] < vertices.shape[0]
    _, idx = cKDTree(vertices).query(probes, 9)  # k + 1, the probe itself first
    assert 0 < r["thickness"] == pytest.approx(np.median(_thickness(vertices[idx])), rel=1e-9)
