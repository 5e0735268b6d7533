"""Selection semantics in both real hosts: a MeshLab selection (here MeshLab's own
Conditional Vertex Selection) seeds the plugin's run as it seeds lexfilter's API,
face for face (engine/include/lexfilter/selection.hpp). Skipped, saying which build
is missing, when a plugin is not built (see tests/test_meshlab_plugin.py)."""

import numpy as np
import pytest

from _clouds import torus, write_ply
from test_meshlab_plugin import (CLOSED, LOAD_CLOUD, closed_step, meshlab_host, meshlabserver,
                                 mlx_2020, read_mesh, require, run_pymeshlab)

SLAB = "(x > 0.8) && (x < 1.4)"  # across one side of the torus's tube, through its depth
SELECT_SLAB = ("Conditional Vertex Selection", [("RichString", "condSelect", SLAB, "")])


def slab_torus(n):
    """A torus cloud, float32-exact (MeshLab 2020.09 holds float vertices), and its slab."""
    points = torus(n, seed=4).astype(np.float32).astype(np.float64)
    return points, (points[:, 0] > 0.8) & (points[:, 0] < 1.4)


def expected_faces(points, part, side="inside"):
    import lexfilter
    from lexfilter.reconstruction import selected_part_seed

    seed = selected_part_seed(points, part)[None]
    return lexfilter.reconstruct_closed(points, **{side: seed}).faces


@pytest.mark.parametrize("n", [600, 5000])
def test_meshlabserver_selected_part_equals_python_api(tmp_path, n):
    """meshlabserver: a native selection of a slab of the tube, then ours with
    seedsource=selectedpart: the watertight genus-1 torus through every point, the faces of
    lexfilter.reconstruct_closed seeded by lexfilter's selected_part_seed."""
    binary = meshlab_host(tmp_path, require("2020.09", "real"))
    points, part = slab_torus(n)
    write_ply(tmp_path / "cloud.ply", points, binary=True)
    (tmp_path / "s.mlx").write_text(mlx_2020([SELECT_SLAB, closed_step(seedsource="selectedpart")]))
    rc, log = meshlabserver(binary, "-i", "cloud.ply", "-o", "out.ply", "-s", "s.mlx",
                            cwd=tmp_path)
    assert rc == 0, log
    assert f"selected part: {int(part.sum())} vertices" in log
    assert "topology: watertight, genus 1, 0 non-manifold edges" in log
    vertices, faces = read_mesh(tmp_path / "out.ply")
    np.testing.assert_array_equal(vertices, points)
    np.testing.assert_array_equal(faces, expected_faces(points, part))
    assert np.unique(faces).size == n


@pytest.mark.parametrize("n", [600, 5000])
def test_pymeshlab_selected_part_equals_python_api(n):
    plugin = require("2025.07", "real")
    points, part = slab_torus(n)
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
        selected = ms.current_mesh().vertex_selection_array().tolist()
        m = ms.apply_filter(closed, seedsource='selectedpart')
        out = dict(m=m, selected=selected, faces=ms.current_mesh().face_matrix().tolist())
        """, points=points.tolist(), condition=SLAB, closed=CLOSED)
    np.testing.assert_array_equal(np.array(out["selected"]), part)
    np.testing.assert_array_equal(np.array(out["faces"]), expected_faces(points, part))
    m = out["m"]
    assert (m["genus"], m["is_watertight"], m["seed_markers"]) == (1, True, int(part.sum()))


def test_selected_part_without_selection_is_a_pymeshlab_exception():
    plugin = require("2025.07", "real")
    points, _ = slab_torus(300)
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        try:
            ms.apply_filter(closed, seedsource='selectedpart')
            out = None
        except pm.PyMeshLabException as e:
            out = str(e)
        """, points=points.tolist(), closed=CLOSED)
    assert out is not None and "has no selected vertex; select a part of the object" in out


# keys of PyMeshLab's get_topological_measures our filters return too (plugin_manifest.json)
TOPOLOGY_KEYS = ["faces_number", "edges_number", "vertices_number", "unreferenced_vertices",
                 "boundary_edges", "non_two_manifold_edges", "non_two_manifold_vertices",
                 "connected_components_number", "is_mesh_two_manifold", "genus"]


def test_pymeshlab_native_dict_says_what_get_topological_measures_says():
    """The native filter's dict uses get_topological_measures' key names, and on the new
    layer PyMeshLab's own measures give the same values."""
    plugin = require("2025.07", "real")
    points, _ = slab_torus(600)
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
        m = ms.apply_filter(closed, seedsource='selectedpart')
        out = dict(m=m, topo=ms.get_topological_measures())
        """, points=points.tolist(), condition=SLAB, closed=CLOSED)
    m, topo = out["m"], out["topo"]
    assert set(TOPOLOGY_KEYS) <= set(m) and set(TOPOLOGY_KEYS) <= set(topo)
    assert {k: m[k] for k in TOPOLOGY_KEYS} == {k: topo[k] for k in TOPOLOGY_KEYS}
    assert type(m["faces_number"]) is int and type(m["is_mesh_two_manifold"]) is bool


# ------------------------------------------------------------------ the open patch

OPEN_DISPLAY = "Lexicographic open patch"
CAP = "z > 0.2"  # a cap of the unit sphere: the patch region
SELECT_CAP = ("Conditional Vertex Selection", [("RichString", "condSelect", CAP, "")])


def require_native_open():
    from lexfilter import _engine

    if not hasattr(_engine, "reconstruct_open"):
        pytest.skip("the engine has no reconstruct_open yet (engine/include/lexfilter/open.hpp): "
                    "the plugin's open filter is built with it")


def sphere_cap_cloud(n):
    """A unit-sphere cloud (float32-exact) and its cap z > 0.2."""
    rng = np.random.default_rng(11)
    points = rng.normal(size=(n, 3))
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    points = points.astype(np.float32).astype(np.float64)
    return points, points[:, 2] > 0.2


def open_step(**values):
    """Our open filter with every manifest parameter, in MeshLab 2020.09's script form."""
    from test_meshlab_plugin import spec

    kinds = {"enum": "RichEnum", "string": "RichString", "mesh": "RichMesh",
             "absperc": "RichAbsPerc"}
    params = []
    for p in spec("generate_surface_reconstruction_lexicographic_open")["parameters"]:
        value = values.get(p["name"], p["default"])
        extra = ""
        if p["type"] == "enum":
            extra = f' enum_cardinality="{len(p["values"])}"' + "".join(
                f' enum_val{i}="{v}"' for i, v in enumerate(p["values"]))
            value = p["values"].index(value)
        elif p["type"] == "mesh":
            value = 0
        elif p["type"] == "absperc":
            extra = ' min="0" max="10"'
        params.append((kinds[p["type"]], p["name"], value, extra))
    return (OPEN_DISPLAY, params)


@pytest.mark.parametrize("n", [800, 6000])
def test_meshlabserver_selected_region_equals_python_api(tmp_path, n):
    """meshlabserver: a native selection of a cap, then our open filter with
    boundarysource=selectedregion: the faces of lexfilter.reconstruct_open(points,
    region=...), a disk through the cap's points."""
    require_native_open()
    import lexfilter

    binary = meshlab_host(tmp_path, require("2020.09", "real"))
    points, region = sphere_cap_cloud(n)
    write_ply(tmp_path / "cloud.ply", points, binary=True)
    (tmp_path / "s.mlx").write_text(mlx_2020([SELECT_CAP,
                                              open_step(boundarysource="selectedregion")]))
    rc, log = meshlabserver(binary, "-i", "cloud.ply", "-o", "out.ply", "-s", "s.mlx",
                            cwd=tmp_path)
    assert rc == 0, log
    assert f"selected region: {int(region.sum())} vertices" in log
    _, faces = read_mesh(tmp_path / "out.ply")
    expected = lexfilter.reconstruct_open(points, region=region)
    np.testing.assert_array_equal(faces, expected.faces)
    assert expected.topology.boundary_loops == 1 and expected.topology.euler_characteristic == 1


@pytest.mark.parametrize("n", [800, 6000])
def test_pymeshlab_selected_region_equals_python_api(n):
    require_native_open()
    import lexfilter

    plugin = require("2025.07", "real")
    points, region = sphere_cap_cloud(n)
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
        m = ms.apply_filter(open_, boundarysource='selectedregion')
        out = dict(m=m, faces=ms.current_mesh().face_matrix().tolist(),
                   topo=ms.get_topological_measures())
        """, points=points.tolist(), condition=CAP,
        open_="generate_surface_reconstruction_lexicographic_open")
    expected = lexfilter.reconstruct_open(points, region=region)
    np.testing.assert_array_equal(np.array(out["faces"]), expected.faces)
    m, topo = out["m"], out["topo"]
    assert m["boundary_loops"] == 1 and m["euler_characteristic"] == 1
    shared = [k for k in TOPOLOGY_KEYS if k != "genus"]  # an open patch has no genus key
    assert {k: m[k] for k in shared} == {k: topo[k] for k in shared}


def test_script_saved_by_the_meshlab_2020_gui_runs_in_pymeshlab():
    """tests/data/meshlab2020_gui_saved_selectedpart.mlx was saved by Debian's MeshLab
    2020.09 GUI (Filters > Show current filter script > Save Script) after a run of our
    closed filter seeded by a rectangle selection (screenshots.sh's steps, under Xvfb). In
    PyMeshLab 2025.7, after the same kind of selection, it gives lexfilter's faces."""
    plugin = require("2025.07", "real")
    import os

    script = os.path.join(os.path.dirname(__file__), "data",
                          "meshlab2020_gui_saved_selectedpart.mlx")
    points, part = slab_torus(2000)
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
        ms.load_filter_script(script)
        ms.apply_filter_script()
        out = dict(layers=ms.mesh_number(), faces=ms.current_mesh().face_matrix().tolist())
        """, points=points.tolist(), condition=SLAB, script=script)
    assert out["layers"] == 2
    np.testing.assert_array_equal(np.array(out["faces"]), expected_faces(points, part))


@pytest.mark.parametrize("host", ["2020.09", "2025.07"])
def test_selected_boundary_vertices_equal_python_api(tmp_path, host):
    """boundarysource=selection (the selected vertices are the boundary, ordered by the
    engine): the rim of an open hemisphere scan, selected by a native conditional
    selection, gives reconstruct_open(boundary_vertices=...)'s faces in both hosts."""
    require_native_open()
    import lexfilter
    from _clouds import hemisphere_with_clutter

    points, rim_n, _ = hemisphere_with_clutter(1500)
    points = points.astype(np.float32).astype(np.float64)
    rim = "abs(z) < 0.0001"
    selected = np.abs(points[:, 2]) < 0.0001
    assert selected.sum() == rim_n
    expected = lexfilter.reconstruct_open(points, boundary_vertices=np.flatnonzero(selected))
    if host == "2020.09":
        binary = meshlab_host(tmp_path, require(host, "real"))
        write_ply(tmp_path / "cloud.ply", points, binary=True)
        select = ("Conditional Vertex Selection", [("RichString", "condSelect", rim, "")])
        (tmp_path / "s.mlx").write_text(mlx_2020([select, open_step(boundarysource="selection")]))
        rc, log = meshlabserver(binary, "-i", "cloud.ply", "-o", "out.ply", "-s", "s.mlx",
                                cwd=tmp_path)
        assert rc == 0, log
        _, faces = read_mesh(tmp_path / "out.ply")
    else:
        out = run_pymeshlab(require(host, "real"), LOAD_CLOUD, """
            ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
            ms.apply_filter(open_, boundarysource='selection')
            out = ms.current_mesh().face_matrix().tolist()
            """, points=points.tolist(), condition=rim,
            open_="generate_surface_reconstruction_lexicographic_open")
        faces = np.array(out)
    np.testing.assert_array_equal(faces, expected.faces)


@pytest.mark.parametrize("host", ["2020.09", "2025.07"])
def test_cleanups_natively_equal_python_api(tmp_path, host):
    """makemanifold and insertskippedpoints run in the engine's closed pipeline: a noisy
    torus seeded by a selected part, with both clean-ups, gives lexfilter's faces (here 93
    skipped points inserted: every point on the surface) in both hosts."""
    from lexfilter.meshlab import native_missing

    if "makemanifold" in native_missing(CLOSED):
        pytest.skip("the engine has no clean-ups yet")
    import lexfilter
    from lexfilter.reconstruction import selected_part_seed

    points = torus(3000, sigma=0.02, seed=4).astype(np.float32).astype(np.float64)
    part = (points[:, 0] > 0.8) & (points[:, 0] < 1.4)
    expected = lexfilter.reconstruct_closed(points, inside=selected_part_seed(points, part)[None],
                                            make_manifold=True, insert_skipped_points=True)
    if host == "2020.09":
        binary = meshlab_host(tmp_path, require(host, "real"))
        write_ply(tmp_path / "cloud.ply", points, binary=True)
        (tmp_path / "s.mlx").write_text(mlx_2020([SELECT_SLAB, closed_step(
            seedsource="selectedpart", makemanifold=True, insertskippedpoints=True)]))
        rc, log = meshlabserver(binary, "-i", "cloud.ply", "-o", "out.ply", "-s", "s.mlx",
                                cwd=tmp_path)
        assert rc == 0, log
        _, faces = read_mesh(tmp_path / "out.ply")
    else:
        out = run_pymeshlab(require(host, "real"), LOAD_CLOUD, """
            ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
            ms.apply_filter(closed, seedsource='selectedpart', makemanifold=True,
                            insertskippedpoints=True)
            out = ms.current_mesh().face_matrix().tolist()
            """, points=points.tolist(), condition=SLAB, closed=CLOSED)
        faces = np.array(out)
    np.testing.assert_array_equal(faces, expected.faces)
    assert np.unique(faces).size == len(points)
