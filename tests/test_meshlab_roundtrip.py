"""The MeshLab round trip (issue 6): selections and picked points made in MeshLab, read back.

Fixtures in ``tests/data/roundtrip/`` (regenerate with ``make_fixtures.py``):

- ``sphere_markers.ply``: 316 sphere points (no point within 0.12 of the
  equator) plus two seed markers near the centre (rows 316, 317).
- ``sphere_ring.ply``: the same 316 points plus the equator drawn as 16
  points (rows 316..331).
- ``*_meshlab.ply``: those clouds after ``select_markers.mlx`` /
  ``select_equator.mlx`` ("Conditional Vertex Selection"), saved by Debian's
  MeshLab 2020.09 ``meshlabserver -m vf`` (vertex flags: ``property int
  flags``, bit 0x20 = selected). ``-m vc vq`` and no mask drop the
  selection; ``vf`` is the mask that keeps it.
- ``*.pp``: PickPoints files written by hand from the format MeshLab saves
  (attribute order varies between MeshLab builds; one inactive point).

The tests marked ``meshlab`` run the real ``meshlabserver`` under
``xvfb-run`` and skip with a reason when either is missing.
"""

import os
import re
import shutil
import subprocess

import numpy as np
import pytest

pymeshlab = pytest.importorskip("pymeshlab")
import lexfilter  # noqa: E402,F401  (registers the filters)
from lexfilter.io import read_pickpoints, split_seeds  # noqa: E402

DATA = os.path.join(os.path.dirname(os.path.abspath(__file__)), "data", "roundtrip")
N_SPHERE = 316
MARKERS = np.array([316, 317])
RING = np.arange(316, 332)


def data(name):
    return os.path.join(DATA, name)


def _meshlab_missing():
    missing = [t for t in ("meshlabserver", "xvfb-run") if shutil.which(t) is None]
    return f"needs {' and '.join(missing)} (apt-get install meshlab xvfb)" if missing else ""


needs_meshlab = pytest.mark.skipif(bool(_meshlab_missing()), reason=_meshlab_missing() or "ok")


def run_meshlabserver(*args, timeout=120):
    """Run ``xvfb-run -a meshlabserver ARGS``; return its log (stdout + stderr)."""
    proc = subprocess.run(["xvfb-run", "-a", "meshlabserver", *args], capture_output=True,
                          text=True, timeout=timeout)
    log = proc.stdout + proc.stderr
    if proc.returncode != 0:
        pytest.fail(f"meshlabserver {' '.join(args)} failed ({proc.returncode}):\n{log[-2000:]}")
    return log


def load(path):
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    return ms


def input_points(name):
    """Coordinates of an input cloud as MeshLab stores them (float32)."""
    pts = np.loadtxt(data(name), skiprows=7)
    return pts.astype(np.float32).astype(np.float64)


# --- files written by MeshLab, committed -------------------------------------------------

@pytest.mark.parametrize("name, selected", [("sphere_markers_meshlab.ply", MARKERS),
                                            ("sphere_ring_meshlab.ply", RING)])
def test_pymeshlab_reads_meshlab_2020_vertex_flags_as_selection(name, selected):
    ms = load(data(name))
    m = ms.current_mesh()
    np.testing.assert_array_equal(np.flatnonzero(m.vertex_selection_array()), selected)
    src = name.replace("_meshlab", "")
    np.testing.assert_array_equal(m.vertex_matrix(), input_points(src))


def test_closed_filter_from_meshlab_selection_markers():
    ms = load(data("sphere_markers_meshlab.ply"))
    out = ms.generate_surface_reconstruction_lexicographic_closed(seedsource="selection")
    m = ms.current_mesh()
    assert m.label().endswith("lexicographic closed")
    faces = m.face_matrix()
    # the markers are seeds, not surface points; every sphere point is on the surface
    assert not np.isin(faces, MARKERS).any()
    assert np.unique(faces).size == N_SPHERE
    assert out["is_watertight"] and out["genus"] == 0
    assert out["faces_number"] == 2 * N_SPHERE - 4 == faces.shape[0]


def test_open_filter_from_meshlab_selection_ring():
    ms = load(data("sphere_ring_meshlab.ply"))
    out = ms.generate_surface_reconstruction_lexicographic_open(boundarysource="selection")
    faces = ms.current_mesh().face_matrix()
    assert out["boundary_loops"] == 1 and out["is_mesh_two_manifold"]
    assert out["euler_characteristic"] == 1  # a disc
    assert np.isin(RING, faces).all()
    # the patch is a cap: all of it on one side of the equator
    z = ms.current_mesh().vertex_matrix()[np.unique(faces), 2]
    assert (z > -0.2).all() or (z < 0.2).all()


# --- PickPoints files ----------------------------------------------------------------------

def test_read_handwritten_pp_skips_inactive_and_splits_out_names():
    picked = read_pickpoints(data("sphere_ring_picked_points.pp"))
    assert picked.names == ("1", "out top") and picked.n_inactive == 1
    inside, outside = split_seeds(picked)
    np.testing.assert_allclose(inside, [[-0.001, 0.002, 0.003]])
    np.testing.assert_allclose(outside, [[0.0, 0.0, 1.5]])


def test_closed_filter_from_pp():
    ms = load(data("sphere_ring.ply"))
    out = ms.generate_surface_reconstruction_lexicographic_closed(
        seedsource="pickpoints", ppfile=data("sphere_ring_picked_points.pp"))
    assert out["is_watertight"] and out["genus"] == 0
    assert out["points_used"] == N_SPHERE + RING.size


def test_open_filter_from_pp_snaps_and_routes():
    ms = load(data("sphere_ring.ply"))
    out = ms.generate_surface_reconstruction_lexicographic_open(
        boundarysource="pickpoints", ppfile=data("sphere_ring_boundary.pp"))
    faces = ms.current_mesh().face_matrix()
    assert out["boundary_loops"] == 1 and out["euler_characteristic"] == 1
    assert np.isin(RING[::2], faces).all()  # the 8 picked ring points, snapped


# --- real meshlabserver --------------------------------------------------------------------

@needs_meshlab
@pytest.mark.parametrize("name, script, selected", [
    ("sphere_markers", "select_markers.mlx", MARKERS),
    ("sphere_ring", "select_equator.mlx", RING)])
def test_meshlabserver_selection_survives_vf_mask(tmp_path, name, script, selected):
    out = str(tmp_path / f"{name}_sel.ply")
    log = run_meshlabserver("-i", data(f"{name}.ply"), "-o", out, "-m", "vf", "-s", data(script))
    assert f"selected {selected.size} vertices" in log
    with open(out, "rb") as fh:
        assert b"property int flags" in fh.read(400)
    ms = load(out)  # keep the MeshSet alive while using its mesh
    np.testing.assert_array_equal(np.flatnonzero(ms.current_mesh().vertex_selection_array()),
                                  selected)


@needs_meshlab
@pytest.mark.parametrize("mask", [[], ["-m", "vc", "vq"]])
def test_meshlabserver_other_masks_drop_the_selection(tmp_path, mask):
    out = str(tmp_path / "nosel.ply")
    run_meshlabserver("-i", data("sphere_markers.ply"), "-o", out, *mask, "-s",
                      data("select_markers.mlx"))
    ms = load(out)
    assert not ms.current_mesh().vertex_selection_array().any()


@needs_meshlab
def test_meshlabserver_round_trip_closed(tmp_path):
    """Select in MeshLab, reconstruct with the filter, open the result in MeshLab again."""
    sel = str(tmp_path / "sel.ply")
    run_meshlabserver("-i", data("sphere_markers.ply"), "-o", sel, "-m", "vf", "-s",
                      data("select_markers.mlx"))
    ms = load(sel)
    out = ms.generate_surface_reconstruction_lexicographic_closed(seedsource="selection")
    result = str(tmp_path / "result.ply")
    ms.save_current_mesh(result)
    back = str(tmp_path / "back.ply")
    project = str(tmp_path / "back.mlp")
    log = run_meshlabserver("-i", result, "-o", back, "-w", project)
    nv, nf = map(int, re.search(r"\((\d+) vn (\d+) fn\)", log).groups())
    assert (nv, nf) == (N_SPHERE + MARKERS.size, out["faces_number"])
    assert os.path.exists(project)
    ms_back = load(back)
    np.testing.assert_array_equal(ms_back.current_mesh().face_matrix(),
                                  ms.current_mesh().face_matrix())
