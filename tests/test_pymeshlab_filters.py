"""The two filters driven exactly as a PyMeshLab user would, and the manifest they come from."""

import json
import os

import numpy as np
import pytest

pymeshlab = pytest.importorskip("pymeshlab")

import lexfilter  # noqa: E402  (registers the filters)
from lexfilter import BoundaryError, FilterScriptError, SeedError  # noqa: E402
from lexfilter.io import write_pickpoints  # noqa: E402
from lexfilter.meshlab import register, registered_filters  # noqa: E402
from lexfilter.meshlab._manifest import load_manifest  # noqa: E402

from _clouds import sample_mesh_dir, sphere, torus, core_circle  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLOSED = "generate_surface_reconstruction_lexicographic_closed"
OPEN = "generate_surface_reconstruction_lexicographic_open"


class PythonFilters(pymeshlab.MeshSet):
    """A MeshSet whose two filters are the package's Python implementation of the
    manifest (what backend='qhull' runs, and the native plugin's reference: the host
    tests check the native build against it); pymeshlab.MeshSet itself has the native
    ones bound when the plugin has everything."""


register(PythonFilters)


def _meshset(points, name="cloud"):
    ms = PythonFilters()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.asarray(points, dtype=np.float64)), name)
    return ms


def test_manifest_read_by_registration_is_the_repository_one():
    with open(os.path.join(ROOT, "plugin_manifest.json")) as fh:
        root = json.load(fh)
    assert load_manifest() == root
    names = [f["python_name"] for f in root["filters"]]
    assert names == registered_filters() == [CLOSED, OPEN]
    assert [f["display_name"] for f in root["filters"]] == [
        "Lexicographic closed reconstruction", "Lexicographic open patch"]
    for spec in root["filters"]:
        assert "SoCG 2020" in spec["description"]
        for p in spec["parameters"]:
            assert p["name"] == p["name"].lower() and p["name"].isalnum()
            assert {"type", "default", "description", "mlx_type"} <= set(p)
        # the bound method documents every parameter of the manifest
        doc = getattr(pymeshlab.MeshSet, spec["python_name"]).__doc__
        assert all(p["name"] in doc for p in spec["parameters"])


def test_registration_is_idempotent_and_touches_nothing_else():
    before = {k: v for k, v in vars(pymeshlab.MeshSet).items() if "lexicographic" not in k}
    first = getattr(pymeshlab.MeshSet, CLOSED)
    assert register() == [CLOSED, OPEN]
    assert register() == [CLOSED, OPEN]
    after = {k: v for k, v in vars(pymeshlab.MeshSet).items() if "lexicographic" not in k}
    assert before.keys() == after.keys()
    assert callable(getattr(pymeshlab.MeshSet, CLOSED)) and first.__name__ == CLOSED


def test_closed_filter_as_a_user_runs_it(tmp_path):
    path = os.path.join(sample_mesh_dir(), "bunny.obj")
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    cloud = ms.current_mesh()
    v0 = cloud.vertex_matrix().copy()
    f0 = cloud.face_matrix().copy()
    out = ms.generate_surface_reconstruction_lexicographic_closed()
    assert ms.mesh_number() == 2
    new = ms.current_mesh()
    assert new.label() == "bunny.obj lexicographic closed"
    assert np.array_equal(new.vertex_matrix(), v0)  # the cloud's vertices, same order
    # the cloud layer is left untouched
    assert np.array_equal(ms.mesh(0).vertex_matrix(), v0)
    assert np.array_equal(ms.mesh(0).face_matrix(), f0)
    assert out["is_watertight"] and out["genus"] == 0
    assert out["faces_number"] == new.face_number() == 56172
    assert out["inside_seeds"] > 0 and out["outside_seeds"] >= 1  # persistence voids
    # PyMeshLab agrees on the topology of the new layer
    topo = ms.get_topological_measures()
    assert topo["boundary_edges"] == 0 and topo["genus"] == 0
    assert topo["non_two_manifold_edges"] == 0
    ms.save_current_mesh(str(tmp_path / "bunny_closed.ply"))
    assert (tmp_path / "bunny_closed.ply").stat().st_size > 0


def test_closed_filter_with_pickpoints_and_enum_as_int(tmp_path):
    p = torus(12_000, seed=1)
    pp = tmp_path / "seeds.pp"
    write_pickpoints(pp, np.vstack([core_circle(4), [[0, 0, 0]]]),
                     ["in1", "in2", "in3", "in4", "out_hole"])
    ms = _meshset(p)
    out = ms.generate_surface_reconstruction_lexicographic_closed(
        seedsource=2, ppfile=str(pp), makemanifold=True, backend="qhull")
    assert out["seed_source"] == "explicit" and out["genus"] == 1


def test_closed_filter_inserting_skipped_points():
    p = sphere(6000, sigma=0.02, seed=4)
    ms = _meshset(p)
    plain = ms.generate_surface_reconstruction_lexicographic_closed(makemanifold=True)
    ms.set_current_mesh(0)
    out = ms.generate_surface_reconstruction_lexicographic_closed(makemanifold=True,
                                                                  insertskippedpoints=True)
    assert ms.mesh_number() == 3 and np.array_equal(ms.current_mesh().vertex_matrix(), p)
    used = np.unique(ms.current_mesh().face_matrix()).size
    assert plain["points_inserted"] == 0 < out["points_inserted"]
    assert used == out["points_used"] == plain["points_used"] + out["points_inserted"]
    topo = ms.get_topological_measures()
    assert topo["boundary_edges"] == 0 and topo["genus"] == 0
    assert topo["non_two_manifold_edges"] == 0 and topo["non_two_manifold_vertices"] == 0


def test_closed_filter_with_selected_markers():
    p = sphere(5000, seed=2)
    pts = np.vstack([p, [[0.0, 0.0, 0.0]]])  # one marker vertex at the centre
    ms = _meshset(pts)
    ms.compute_selection_by_condition_per_vertex(condselect="(x*x+y*y+z*z) < 0.01")
    assert ms.current_mesh().selected_vertex_number() == 1
    out = ms.generate_surface_reconstruction_lexicographic_closed(seedsource="selection")
    faces = ms.current_mesh().face_matrix()
    assert out["is_watertight"] and 5000 not in faces  # the marker is no surface vertex
    assert ms.current_mesh().vertex_number() == 5001


# keys the filters share with PyMeshLab's get_topological_measures (issue 20, item 8)
PYMESHLAB_TOPOLOGY_KEYS = ("faces_number", "edges_number", "vertices_number",
                           "unreferenced_vertices", "boundary_edges", "non_two_manifold_edges",
                           "non_two_manifold_vertices", "connected_components_number",
                           "is_mesh_two_manifold")


@pytest.mark.parametrize("kind", ["closed_markers", "closed_nonmanifold", "open"])
def test_returned_topology_uses_pymeshlab_names_and_values(tmp_path, kind):
    """The returned dict says what ms.get_topological_measures() says on the new layer,
    under the same names; no duplicate face count, no argument in a stage name."""
    if kind == "open":  # a cap bounded by a picked ring
        p = sphere(900, sigma=0.01, seed=1)
        t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
        ring = np.c_[np.cos(t), np.sin(t), np.zeros_like(t)]
        write_pickpoints(tmp_path / "ring.pp", ring)
        ms = _meshset(np.r_[p[p[:, 2] > 0.05], ring])
        out = ms.generate_surface_reconstruction_lexicographic_open(
            boundarysource="pickpoints", ppfile=str(tmp_path / "ring.pp"), backend="qhull")
        assert out["boundary_loops"] == 1 and out["boundary_cycle_edges"] == 24
    else:
        p = sphere(4000, sigma=0.02 if kind == "closed_nonmanifold" else 0.0, seed=6)
        ms = _meshset(np.vstack([p, [[0.0, 0.0, 0.0]]]))  # a marker, left out of the mesh
        ms.compute_selection_by_condition_per_vertex(condselect="(x*x+y*y+z*z) < 0.01")
        out = ms.generate_surface_reconstruction_lexicographic_closed(seedsource="selection",
                                                                      backend="qhull")
    theirs = ms.get_topological_measures()
    faces = ms.current_mesh().face_matrix()
    edges = np.sort(np.r_[faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]], axis=1)
    per_edge = np.unique(edges, axis=0, return_counts=True)[1]
    assert out["non_two_manifold_edges"] == np.count_nonzero(per_edge > 2)
    # PyMeshLab's own count of an edge in 4+ faces varies between runs (1 or 3 for the
    # same mesh), so that key is compared on the counted edges above only
    keys = [k for k in PYMESHLAB_TOPOLOGY_KEYS if k != "non_two_manifold_edges"
            or per_edge.max() <= 3]
    assert {k: out[k] for k in keys} == {k: theirs[k] for k in keys}
    if kind == "closed_nonmanifold":
        assert not out["is_mesh_two_manifold"] and out["genus"] is None
    if kind == "closed_markers":
        assert out["unreferenced_vertices"] >= 1 and out["genus"] == theirs["genus"] == 0
    assert not [k for k in out if k.startswith("topology_") or k == "n_faces"]
    assert not [k for k in out if k.startswith("seconds_") and k[-1].isdigit()]


def test_closed_filter_with_normals():
    p = sphere(6000, seed=3)
    ms = PythonFilters()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=p, v_normals_matrix=p / np.linalg.norm(p, axis=1)[:, None]))
    out = ms.generate_surface_reconstruction_lexicographic_closed(seedsource="normals")
    assert out["seed_source"] == "normals" and out["is_watertight"]


def test_open_filter_from_selection_pickpoints_and_edge_layer(tmp_path):
    rim_n = 48
    t = np.linspace(0, 2 * np.pi, rim_n, endpoint=False)
    rim = np.stack([np.cos(t), np.sin(t), np.zeros(rim_n)], axis=1)
    rng = np.random.default_rng(4)
    v = rng.normal(size=(9000, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    cloud = np.vstack([rim, v[v[:, 2] > 0.05][:3000]])

    ms = _meshset(cloud)
    ms.compute_selection_by_condition_per_vertex(condselect="abs(z) < 1e-9")
    a = ms.generate_surface_reconstruction_lexicographic_open()
    fa = ms.current_mesh().face_matrix()
    assert a["boundary_loops"] == 1 and a["euler_characteristic"] == 1

    pp = tmp_path / "rim.pp"
    write_pickpoints(pp, rim + 1e-4)  # picked near, snapped onto the cloud
    ms.set_current_mesh(0)
    b = ms.generate_surface_reconstruction_lexicographic_open(boundarysource="pickpoints",
                                                              ppfile=str(pp))
    fb = ms.current_mesh().face_matrix()
    assert b["boundary_loops"] == 1
    assert {tuple(sorted(f)) for f in fa} == {tuple(sorted(f)) for f in fb}

    edges = np.stack([np.arange(rim_n), (np.arange(rim_n) + 1) % rim_n], axis=1)
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=rim, edge_matrix=edges), "rim polyline")
    rim_id = ms.current_mesh_id()
    ms.set_current_mesh(0)
    c = ms.generate_surface_reconstruction_lexicographic_open(boundarysource="edgelayer",
                                                              boundarymesh=rim_id)
    assert c["boundary_loops"] == 1
    assert {tuple(sorted(f)) for f in ms.current_mesh().face_matrix()} == \
        {tuple(sorted(f)) for f in fa}
    assert ms.mesh_number() == 5


# ----------------------------------------------------------------- bad input
def test_unknown_parameter_and_bad_enum():
    ms = _meshset(sphere(500))
    with pytest.raises(FilterScriptError, match="has no parameter 'seeds'"):
        ms.generate_surface_reconstruction_lexicographic_closed(seeds="auto")
    with pytest.raises(FilterScriptError, match="'magic' is not one of"):
        ms.generate_surface_reconstruction_lexicographic_closed(seedsource="magic")
    assert ms.mesh_number() == 1  # nothing added


def test_empty_selection_is_an_error_not_a_blob():
    ms = _meshset(sphere(500))
    with pytest.raises(SeedError, match="has no selected vertex"):
        ms.generate_surface_reconstruction_lexicographic_closed(seedsource="selection")
    with pytest.raises(BoundaryError, match="has no selected vertex"):
        ms.generate_surface_reconstruction_lexicographic_open()
    assert ms.mesh_number() == 1


def test_missing_normals_and_pp(tmp_path):
    ms = _meshset(sphere(500))
    with pytest.raises(SeedError, match="no vertex normals"):
        ms.generate_surface_reconstruction_lexicographic_closed(seedsource="normals")
    with pytest.raises(SeedError, match="give the path of the PickPoints file"):
        ms.generate_surface_reconstruction_lexicographic_closed(seedsource="pickpoints")
    bad = tmp_path / "bad.pp"
    bad.write_text("<PickedPoints><point x='a' y='0' z='0'/></PickedPoints>")
    with pytest.raises(lexfilter.FileFormatError, match="no numeric x, y, z"):
        ms.generate_surface_reconstruction_lexicographic_closed(seedsource="pickpoints",
                                                                ppfile=str(bad))
    off = tmp_path / "off.pp"
    off.write_text('<PickedPoints><point x="0" y="0" z="0" active="0"/></PickedPoints>')
    with pytest.raises(lexfilter.FileFormatError, match="no active point"):
        ms.generate_surface_reconstruction_lexicographic_closed(seedsource="pickpoints",
                                                                ppfile=str(off))


def test_pickpoints_far_from_the_cloud(tmp_path):
    p = sphere(2000)
    ms = _meshset(p)
    pp = tmp_path / "far.pp"
    # too far = more than 1% of the bounding-box diagonal (snapdistance=0, automatic)
    write_pickpoints(pp, [p[0], p[1], [0, 0, 5]])
    with pytest.raises(BoundaryError, match=r"point 2 .* farther than snapdistance"):
        ms.generate_surface_reconstruction_lexicographic_open(boundarysource="pickpoints",
                                                              ppfile=str(pp))
