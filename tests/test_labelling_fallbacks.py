"""The engine's ``seeds="labelling"`` (engine/src/seeds.cpp, issue 19): the
inside/outside labelling with its trust checks and persistence fallbacks, one
implementation for the Python API and the MeshLab filters. Each path against
the Python reference the API ran before (tests/_autolabel_reference.py)."""

import os
import re
import warnings

import numpy as np
import pytest

import lexfilter
from lexfilter import LexfilterWarning, SeedError, _engine
from lexfilter.reconstruction._closed import _seed_report
from lexfilter.reconstruction._reconstructor import Reconstructor

import _autolabel_reference as reference
from _clouds import sample_vertices

shapes = pytest.importorskip("benchmarks.shapes")
DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data")


def _unit_sphere(n, seed, upper_half=False):
    p = np.random.default_rng(seed).normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    if upper_half:
        p[:, 2] = np.abs(p[:, 2])
    return p


def _cloud(name):
    if name == "hemisphere":  # a third of the surface is a cap: warning
        return _unit_sphere(3000, 1, upper_half=True)
    if name == "sphere":
        return _unit_sphere(3000, 1)
    if name == "eight_points":  # nothing confidently inside
        return np.random.default_rng(4).normal(size=(8, 3))
    return shapes.make_shape(name).points


def _reference_report(points, outside=None, normals=None, min_persistence=2.0):
    """The seeds the Python API chose before the checks moved into the engine."""
    rec = Reconstructor(points, backend="cgal", reuse=False)
    located = rec.locate(outside) if outside is not None else np.zeros(0, dtype=np.int64)
    out_tets = np.unique(np.where(np.r_[rec.dual.infinite, located] < 0, rec.dual.infinite,
                                  np.r_[rec.dual.infinite, located]))

    def persistence():
        r = rec.engine.reconstruct(seeds="persistence", outside=outside,
                                   min_persistence=min_persistence)
        return _seed_report(r["seeds"])

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        report = reference.labelling_seeds(rec, out_tets, normals, min_persistence, persistence)
    return report, [str(w.message) for w in caught]


def _pairs(tetrahedra, labels):
    return sorted(zip(np.asarray(tetrahedra).tolist(), np.asarray(labels).tolist()))


@pytest.mark.parametrize("name, kwargs", [
    ("sphere", {}),
    ("hemisphere", {}),                                   # the cap warning
    ("sphere_noise2_out5", {}),                           # voids: noise thicker than the sampling
    ("eight_points", {"min_persistence": 1.01}),          # voids: nothing confidently inside
    ("multitorus_g1", {"outside": [[0.0, 0.0, 0.0]]}),    # an outside marker in the hole
    ("multitorus_g2", {"normals": "random"}),             # normals only a hint
])
def test_engine_report_equals_the_python_reference(name, kwargs):
    points = _cloud(name)
    kwargs = dict(kwargs)
    if kwargs.get("normals") == "random":
        kwargs["normals"] = np.random.default_rng(3).normal(size=points.shape)
    if "outside" in kwargs:
        kwargs["outside"] = np.asarray(kwargs["outside"], dtype=np.float64)
    want, want_warnings = _reference_report(points, **kwargs)
    got = _engine.ClosedComplex(points).reconstruct(seeds="labelling", **kwargs)["seeds"]
    assert got["source"] == want.source
    assert got["warnings"] == want_warnings
    # the labelling's seeds, less those dropped around pinches of its cut
    # (test_labelling_pinches.py), which the message counts before the warnings
    pinch = re.search(r"; (\d+) seed tetrahedra around pinches of the cut left to it "
                      r"\(pinches \d+(?: -> \d+)+\)(, \d+ non-manifold edges and \d+ vertices remain "
                      r"\(make_manifold repairs them\))?", got["message"])
    dropped = int(pinch.group(1)) if pinch else 0
    message = got["message"].replace(pinch.group(0), "") if pinch else got["message"]
    assert message == want.message
    kept, labelled = _pairs(got["tetrahedra"], got["labels"]), _pairs(want.tetrahedra, want.labels)
    assert set(kept) <= set(labelled) and len(kept) == len(labelled) - dropped


def test_open_scan_is_a_seed_error_naming_the_open_patch():
    p, _ = sample_vertices(os.path.join("rangemaps", "face000.ply"))
    with pytest.raises(SeedError, match=r"labelling found \d+% of its surface area in triangles "
                                        r"over 8x the median edge.*use the open patch"):
        _engine.reconstruct_closed(p, None)  # the engine alone, as the MeshLab filters run it


def test_nothing_inside_and_no_void_standing_out_is_a_seed_error():
    p = np.random.default_rng(0).normal(size=(8, 3))
    with pytest.raises(SeedError, match=r"labelling found no confident inside tetrahedron and "
                                        r"the most persistent void has persistence 1 "
                                        r"\(< min_persistence=1.01\).*open patch"):
        _engine.reconstruct_closed(p, None, min_persistence=1.01)


def test_nothing_inside_falls_back_on_the_void_standing_out():
    r = _engine.reconstruct_closed(_cloud("eight_points"), None, min_persistence=1.01)
    assert r["seeds"]["source"] == "persistence"
    assert r["seeds"]["message"].startswith(
        "labelling not trusted (no confident inside tetrahedron); 1 void(s) with persistence")
    assert r["seeds"]["n_used_voids"] == 1


def test_noise_thicker_than_the_sampling_falls_back_on_the_voids():
    # the ball labelling alone (noise_labels=False: as before the scale-aware
    # seeds of noise_labels.hpp) puts the noisy sphere's void outside
    points = _cloud("sphere_noise2_out5")
    r = _engine.ClosedComplex(points).reconstruct(seeds="labelling", noise_labels=False)
    assert r["seeds"]["source"] == "persistence" and r["seeds"]["warnings"] == []
    assert r["seeds"]["message"].startswith("labelling not trusted (it puts ")
    assert "% of the persistent void outside (noise thicker than the sampling?)); 1 void(s)" in \
        r["seeds"]["message"]


def test_noisy_sphere_keeps_the_labelling_with_its_scale_aware_seeds():
    points = _cloud("sphere_noise2_out5")
    r = _engine.reconstruct_closed(points, None)
    assert r["seeds"]["source"] == "labelling" and r["seeds"]["warnings"] == []
    assert "noise wider than the sampling: scale-aware seeds" in r["seeds"]["message"]
    api = lexfilter.reconstruct_closed(points)  # the Python API runs the same
    assert api.seeds.source == "labelling" and api.seeds.message == r["seeds"]["message"]
    np.testing.assert_array_equal(api.faces, r["faces"])


def test_a_cap_keeps_the_labelling_with_a_warning():
    points = _cloud("hemisphere")
    r = _engine.reconstruct_closed(points, None)
    (warning,) = r["seeds"]["warnings"]
    assert r["seeds"]["source"] == "labelling"
    assert warning.startswith("unsure inside/outside labelling (33% of its surface area")
    assert warning.endswith("if the cloud is an open scan, use the open patch (reconstruct_open)")
    assert r["seeds"]["message"].endswith("; " + warning)
    with pytest.warns(LexfilterWarning, match="open scan, use the open patch") as caught:
        api = lexfilter.reconstruct_closed(points)
    assert [str(w.message) for w in caught if str(w.message) == warning] == [warning]
    assert warning in api.info.warnings and api.seeds.message == r["seeds"]["message"]
    np.testing.assert_array_equal(api.faces, r["faces"])


def test_trusted_labelling_has_no_warning():
    r = _engine.reconstruct_closed(_cloud("sphere"), None)
    assert r["seeds"]["source"] == "labelling" and r["seeds"]["warnings"] == []
    assert r["topology"]["watertight"] and r["topology"]["genus"] == 0


def test_bad_min_persistence_is_refused_by_the_labelling_too():
    with pytest.raises(lexfilter.InvalidInputError, match="`min_persistence` must be >= 1"):
        _engine.reconstruct_closed(_cloud("sphere"), None, min_persistence=0.5)


@pytest.mark.parametrize("name", ["humanoid_vertices", "wire_cube_g5_vertices"])
def test_sliver_voids_beyond_the_diagonal_do_not_overrule_the_labelling(name):
    """Voids born at circumradii far beyond the cloud's diagonal are flat slivers in an
    outside pocket, no cavity: the labelling is kept (it put them outside, rightly)."""
    # benchmarks/shapes.py's make_shape(name).points (PyMeshLab 2025.7), frozen: building
    # them took 11-13 s each, and at voxel_scale 1.5 or 2 their voids are no slivers
    points = np.load(os.path.join(DATA, f"{name}.npz"))["points"]
    c = _engine.ClosedComplex(points)
    diagonal = np.linalg.norm(np.ptp(points, axis=0))
    births = [v[1] for v in c.voids(16) if v[3] >= 2.0]
    assert births and min(births) > 1e6 * diagonal  # what used to make it fall back
    r = c.reconstruct(seeds="labelling")
    assert r["seeds"]["source"] == "labelling" and r["seeds"]["warnings"] == []
    want, want_warnings = _reference_report(points)
    assert (want.source, want.message, want_warnings) == ("labelling", r["seeds"]["message"], [])
