"""The engine's inside/outside labelling (engine autolabel.hpp, issue 19) and
``seeds="auto"`` built on it."""

import os
import sys
import warnings

import numpy as np
import pytest

import lexfilter
from lexfilter import InvalidInputError, SeedError
from lexfilter.reconstruction._autolabel import label_tetrahedra
from lexfilter.reconstruction._reconstructor import Reconstructor

shapes = pytest.importorskip("benchmarks.shapes")


def _sphere(n, seed):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 3))
    return p / np.linalg.norm(p, axis=1, keepdims=True)


def _labelled(points, **kw):
    rec = Reconstructor(points, backend="cgal", reuse=False)
    tt = rec.tetrahedralization
    return rec, label_tetrahedra(rec.local_points, tt.tetrahedra, tt.neighbors, **kw)


def test_sphere_labels_match_the_inside_and_the_confidence_is_a_share():
    rec, lab = _labelled(_sphere(2000, 0))
    tets = rec.tetrahedralization.tetrahedra
    truth = np.linalg.norm(rec.local_points[tets].mean(axis=1) + rec.centroid, axis=1) < 1
    seed = lab.seed[:-1]
    assert lab.labels[-1] == 0 and lab.confidence[-1] == 1 and lab.seed[-1]
    assert np.all((lab.confidence >= 0) & (lab.confidence <= 1))
    assert seed.mean() > 0.95  # few left uncertain on a dense sphere
    assert np.array_equal(lab.labels[:-1][seed] == 1, truth[seed])
    assert lab.stats["uncertain"] == int((~seed).sum())
    assert lab.stats["two_sided_share"] > 0.99


# sigma 0.003: the ball labelling alone; 0.014 (about 0.55 x the spacing):
# the noise check's full pass and its big-ball components. pole_weight 0.995
# puts the pole pairs in the strongest level, which then contradicts itself
# (measured; the sorted path); on 2 threads the union-find passes run on 2 ranges of
# tetrahedra and the triangles between them
@pytest.mark.parametrize("sigma, options", [(0.003, {}), (0.014, {}),
                                            (0.003, {"pole_weight": 0.995}),
                                            (0.003, {"tau": 0.5})])
def test_labels_do_not_depend_on_the_thread_count(sigma, options):
    p = _sphere(20_000, 2) * (1 + sigma * np.random.default_rng(2).normal(size=(20_000, 1)))
    rec = Reconstructor(p, backend="cgal", reuse=False)
    tt = rec.tetrahedralization
    one, two = (label_tetrahedra(rec.local_points, tt.tetrahedra, tt.neighbors, threads=k,
                                 **options) for k in (1, 2))
    assert np.array_equal(one.labels, two.labels) and np.array_equal(one.seed, two.seed)
    assert np.array_equal(one.confidence, two.confidence)
    counts = [{k: v for k, v in lab.stats.items() if k != "timings"} for lab in (one, two)]
    assert counts[0] == counts[1]
    # the noise check's scale-aware labels (measured: they replace the ball labels here)
    assert one.stats["noise_mode"] == (sigma > 0.01)


def test_engine_agrees_with_the_python_prototype_where_both_are_confident():
    # appended: tests/ stays first (both folders have a _clouds module)
    sys.path.append(os.path.join(os.path.dirname(os.path.dirname(__file__)), "benchmarks"))
    proto = pytest.importorskip("_autoseeds_proto")
    s = shapes.make_shape("multitorus_g2")
    rec = Reconstructor(s.points, reuse=False)
    ref, _ = proto.label_tetrahedra(rec)  # tau 0.5, greedy only
    tt = rec.tetrahedralization
    lab = label_tetrahedra(rec.local_points, tt.tetrahedra, tt.neighbors, tau=0.5)
    both = (ref >= 0) & lab.seed
    assert both.mean() > 0.9
    agree = (ref[both] == lab.labels[both]).mean()
    assert agree > 0.999, agree


@pytest.mark.parametrize("name", ["multitorus_g0", "multitorus_g2", "sparse_g2_300a",
                                  "sparse_g2_300_thin", "torus_density10"])
def test_auto_seeds_get_the_genus_of_synthetic_shapes(name):
    s = shapes.make_shape(name)
    r = lexfilter.reconstruct_closed(s.points)
    t = r.topology
    assert r.seeds.source == "labelling"
    assert t.watertight and t.manifold and t.components == 1 and t.genus == s.genus
    assert r.info.point_share >= 0.99


def test_persistence_stays_available_and_fails_where_auto_does_not():
    s = shapes.make_shape("sparse_g2_300a")
    with pytest.raises(SeedError, match="no enclosed volume"):
        lexfilter.reconstruct_closed(s.points, seeds="persistence")
    assert lexfilter.reconstruct_closed(s.points).topology.genus == 2


@pytest.mark.parametrize("which", ["flipped", "random"])
def test_normals_are_only_a_hint(which):
    s = shapes.make_shape("multitorus_g1")
    rng = np.random.default_rng(3)
    if which == "flipped":  # estimated normals pointing inwards
        c = s.points.mean(axis=0)
        normals = -(s.points - c)
    else:
        normals = rng.normal(size=s.points.shape)
    r = lexfilter.reconstruct_closed(s.points, normals=normals)
    assert r.seeds.source == "labelling"
    assert r.topology.watertight and r.topology.manifold and r.topology.genus == 1


def test_noisy_closed_input_gets_a_result_not_a_seed_error():
    s = shapes.make_shape("sphere_noise2_out5")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lexfilter.LexfilterWarning)
        r = lexfilter.reconstruct_closed(s.points)
    assert r.topology.watertight and r.faces.shape[0] > 0


def test_open_hemisphere_is_pointed_to_the_open_patch():
    # a range scan (face000) ends in a SeedError (tests/test_closed.py); a sampled
    # hemisphere's cap (a third of the area) gets a result and a warning
    p = _sphere(3000, 1)
    p[:, 2] = np.abs(p[:, 2])
    with pytest.warns(lexfilter.LexfilterWarning, match="open scan, use the open patch"):
        lexfilter.reconstruct_closed(p)


def test_closed_cad_mesh_with_large_faces_is_not_taken_for_an_open_scan():
    if not shapes.cgal_available():
        pytest.skip(f"CGAL's data meshes are not installed ({shapes.CGAL_DATA})")
    s = shapes.make_shape("cgal_couplingdown")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lexfilter.LexfilterWarning)
        r = lexfilter.reconstruct_closed(s.points)
    assert r.topology.watertight and r.info.point_share > 0.5


def test_outside_markers_win_over_the_labelling():
    s = shapes.make_shape("multitorus_g1")
    r0 = lexfilter.reconstruct_closed(s.points)
    r1 = lexfilter.reconstruct_closed(s.points, outside=[[0.0, 0.0, 0.0]])  # the torus' hole
    assert r1.seeds.source == "labelling"
    assert r1.topology.genus == r0.topology.genus == 1


def test_engine_closed_pipeline_labels_without_inside_markers():
    from lexfilter import _engine
    s = shapes.make_shape("multitorus_g2")
    r = _engine.reconstruct_closed(s.points, None)
    t = r["topology"]
    assert r["seed_message"].startswith("inside/outside labelling")
    assert t["watertight"] and t["manifold"] and t["genus"] == 2


def test_engine_closed_pipeline_refuses_a_cloud_with_nothing_inside():
    from lexfilter import _engine
    rng = np.random.default_rng(0)
    xy = rng.uniform(-1, 1, (500, 2))  # a flat-ish sheet: no inside
    p = np.c_[xy, 1e-3 * rng.normal(size=500)]
    with pytest.raises(SeedError, match="open patch"):
        _engine.reconstruct_closed(p, None)


def test_bad_triangulation_is_a_clear_error():
    p = _sphere(20, 0)
    with pytest.raises(InvalidInputError, match="`tetrahedra` has vertex 99"):
        label_tetrahedra(p, [[0, 1, 2, 99]], [[-1, -1, -1, -1]])
    with pytest.raises(InvalidInputError, match="`tau` must lie in"):
        label_tetrahedra(p, [[0, 1, 2, 3]], [[-1, -1, -1, -1]], tau=1.5)
