"""Filter scripts: reading MeshLab's Rich* params, validation before running, mixed runs, writing."""

import os

import numpy as np
import pytest

pymeshlab = pytest.importorskip("pymeshlab")

import lexfilter  # noqa: E402  (registers the filters)
from lexfilter import FileFormatError, FilterScriptError  # noqa: E402
from lexfilter.io._mlx import (apply_filter_script, convert_param, read_filter_script,  # noqa: E402
                               resolve_native_name, validate_filter_script,
                               write_filter_script)
from _clouds import sphere  # noqa: E402

DATA = os.path.join(os.path.dirname(__file__), "data")
NATIVE_2020 = os.path.join(DATA, "normals_meshlab2020.mlx")
CLOSED = "Lexicographic closed reconstruction"
OPEN = "Lexicographic open patch"


def script(body):
    return f"<!DOCTYPE FilterScript>\n<FilterScript>\n{body}\n</FilterScript>\n"


def meshset(points):
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(points), "cloud")
    return ms


def test_reads_meshlab_2020_script():
    s = read_filter_script(NATIVE_2020)
    (step,) = s.steps
    assert (step.name, step.line, step.is_lexfilter) == ("Compute normals for point sets", 3, False)
    assert step.values() == {"K": 10, "smoothIter": 0, "flipFlag": False,
                             "viewPos": (0.0, 0.0, 0.0)}
    assert [p.line for p in step.params] == [4, 5, 6, 7]
    assert resolve_native_name(step.name) == "compute_normal_for_point_clouds"


@pytest.mark.parametrize("ptype, attrs, expected", [
    ("RichInt", {"value": "7"}, 7),
    ("RichFloat", {"value": "0.25"}, 0.25),
    ("RichDynamicFloat", {"value": "-1.5", "min": "-2", "max": "2"}, -1.5),
    ("RichBool", {"value": "TRUE"}, True),
    ("RichEnum", {"value": "2", "enum_cardinality": "4"}, 2),
    ("RichAbsPerc", {"value": "0.031", "min": "0", "max": "3"}, 0.031),
    ("RichString", {"value": "a b"}, "a b"),
    ("RichMesh", {"value": "1"}, 1),
    ("RichPoint3f", {"x": "1", "y": "2", "z": "-3.5"}, (1.0, 2.0, -3.5)),
    ("RichPosition", {"x": "0", "y": "0", "z": "1"}, (0.0, 0.0, 1.0)),
    ("RichColor", {"r": "255", "g": "0", "b": "10", "a": "255"}, (255, 0, 10, 255)),
    ("RichMatrix44f", {f"val{i}": str(float(i % 5 == 0)) for i in range(16)},
     tuple(float(i % 5 == 0) for i in range(16))),
])
def test_rich_param_conversion(ptype, attrs, expected):
    assert convert_param(ptype, attrs, "here") == expected


@pytest.mark.parametrize("ptype, attrs, match", [
    ("RichInt", {"value": "abc"}, "expected an integer"),
    ("RichFloat", {"value": "nan"}, "NaN"),
    ("RichBool", {"value": "yes"}, "true or false"),
    ("RichEnum", {"value": "4", "enum_cardinality": "4"}, "out of range"),
    ("RichPoint3f", {"x": "1", "y": "2"}, "'z' attribute"),
    ("RichColor", {"r": "256", "g": "0", "b": "0", "a": "0"}, "0..255"),
])
def test_rich_param_bad_values(ptype, attrs, match):
    with pytest.raises(FilterScriptError, match=match):
        convert_param(ptype, attrs, "here")


@pytest.mark.parametrize("body, match", [
    ('<filter name="No Such Filter"/>', r":3: unknown filter 'No Such Filter'"),
    ('<filter name="Compute normals for point sets">\n<Param type="RichInt" name="Kxx" value="3"/>'
     "\n</filter>", r":4: filter 'Compute normals for point sets', parameter 'Kxx': no such"),
    ('<filter name="Compute normals for point sets">\n<Param type="RichInt" name="K" value="x"/>'
     "\n</filter>", r":4: filter 'Compute normals for point sets', parameter 'K': expected an int"),
    (f'<filter name="{CLOSED}">\n<Param type="RichFloat" name="minpersistance" value="3"/>\n'
     "</filter>", rf":4: filter '{CLOSED}', parameter 'minpersistance': no such parameter"),
    (f'<filter name="{CLOSED}">\n<Param type="RichFloat" name="minpersistence" value="3"/>\n'
     '<Param type="RichEnum" name="seedsource" value="9"/>\n</filter>',
     r":5: filter .*'seedsource': 9 is not one of"),
    (f'<filter name="{CLOSED}">\n<Param type="RichBool" name="makemanifold" value="maybe"/>\n'
     "</filter>", r":4: .*'makemanifold': expected a bool"),
    (f'<filter name="{OPEN}">\n<Param type="RichAbsPerc" name="radius" value="wide"/>\n'
     "</filter>", r":4: .*'radius': expected a number"),
    ("<filter/>", r":3: <filter> without a name"),
    ("<Param/>", r":3: unexpected <Param>"),
])
def test_script_errors_name_filter_parameter_and_line(tmp_path, body, match):
    path = tmp_path / "bad.mlx"
    path.write_text(script(body))
    with pytest.raises(FilterScriptError, match=match):
        validate_filter_script(path)


def test_nothing_runs_when_a_later_filter_is_bad(tmp_path):
    path = tmp_path / "late.mlx"
    native = open(NATIVE_2020).read().split("<FilterScript>")[1].split("</FilterScript>")[0]
    path.write_text(script(native + f'<filter name="{CLOSED}">'
                                    '<Param type="RichEnum" name="backend" value="7"/></filter>'))
    ms = meshset(sphere(300, sigma=0.01))
    with pytest.raises(FilterScriptError, match="'backend'"):
        apply_filter_script(ms, path)
    assert ms.mesh_number() == 1
    assert not np.any(ms.current_mesh().vertex_normal_matrix())  # normals were not computed


@pytest.mark.parametrize("text, match", [
    ('<!DOCTYPE x [<!ENTITY a "b">]><FilterScript/>', "entities"),
    ("<FilterScript><filter name='x'>", "not well-formed"),
    ("<PickedPoints/>", "expected <FilterScript>"),
])
def test_unsafe_or_broken_xml(tmp_path, text, match):
    path = tmp_path / "x.mlx"
    path.write_text(text)
    with pytest.raises(FileFormatError, match=match):
        read_filter_script(path)


def test_mixed_script_runs_native_then_ours(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    native = read_filter_script(NATIVE_2020).steps
    write_filter_script("mixed.mlx", list(native) + [(CLOSED, {"seedsource": "automatic"})])
    ms = meshset(sphere(1200, sigma=0.01))
    results = apply_filter_script(ms, "mixed.mlx")
    assert [r["lexfilter"] for r in results] == [False, True]
    assert results[1]["result"]["is_watertight"] is True
    assert ms.mesh_number() == 2
    assert ms.mesh(0).vertex_normal_matrix().any()      # the native filter ran on the cloud
    assert ms.current_mesh().face_number() == results[1]["result"]["faces_number"] > 0


@pytest.mark.parametrize("name, params", [
    (CLOSED, {"seedsource": "pickpoints", "ppfile": "scan_picked_points.pp",
              "minpersistence": 3.5, "makemanifold": True, "backend": "qhull"}),
    ("generate_surface_reconstruction_lexicographic_closed", {"selectionside": 1}),
    (OPEN, {"boundarysource": "edgelayer", "boundarymesh": 1, "snapdistance": 0.02,
            "complex": "cech", "radius": ("absolute", 0.25)}),
])
def test_write_read_round_trip(tmp_path, monkeypatch, name, params):
    from lexfilter.meshlab._manifest import coerce_parameters, filter_spec

    monkeypatch.chdir(tmp_path)
    native = read_filter_script(NATIVE_2020).steps
    write_filter_script("rt.mlx", [native[0], (name, params)])
    text = open("rt.mlx").read()
    assert text.startswith("<!DOCTYPE FilterScript>\n<FilterScript>")
    assert 'tooltip="The number of neighbors used to estimate normals."' in text
    plan = validate_filter_script("rt.mlx")
    assert plan[0][0] == "native" and plan[0][1][0].values() == native[0].values()
    spec = filter_spec(name)
    assert plan[1][1][1] == coerce_parameters(spec, params)
    # and once more: what was read writes back identically
    write_filter_script("rt2.mlx", read_filter_script("rt.mlx").steps)
    assert open("rt2.mlx").read() == text


def test_write_rejects_paths_outside_the_working_folder(tmp_path, monkeypatch):
    (tmp_path / "work").mkdir()
    monkeypatch.chdir(tmp_path / "work")
    with pytest.raises(FilterScriptError, match="outside the working folder"):
        write_filter_script(tmp_path / "elsewhere.mlx", [(CLOSED, {})])
    with pytest.raises(FilterScriptError, match=r"'ppfile': path '\.\./x\.pp' points outside"):
        write_filter_script("a.mlx", [(CLOSED, {"seedsource": "pickpoints", "ppfile": "../x.pp"})])
    with pytest.raises(FilterScriptError, match="points outside"):
        write_filter_script("a.mlx", [(CLOSED, {"ppfile": "/etc/x.pp"})])
    assert not os.path.exists("a.mlx")
    out = write_filter_script(tmp_path / "elsewhere.mlx", [(CLOSED, {"ppfile": "../x.pp"})],
                              allow_outside=True)
    assert read_filter_script(out).steps[0].values()["ppfile"] == "../x.pp"


def test_write_refuses_native_by_python_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FilterScriptError, match="not a lexfilter filter"):
        write_filter_script("n.mlx", [("compute_normal_for_point_clouds", {"k": 5})])


def test_pymeshlab_saved_script_is_accepted(tmp_path):
    """A script PyMeshLab 2025 saves (RichPosition, RichDynamicFloat, enums) validates."""
    ms = pymeshlab.MeshSet()
    ms.create_sphere(subdiv=1)
    ms.compute_matrix_from_translation(axisx=1.0)
    ms.generate_sampling_poisson_disk(samplenum=50)
    ms.compute_normal_for_point_clouds()
    ms.save_filter_script(str(tmp_path / "saved.mlx"))
    plan = validate_filter_script(tmp_path / "saved.mlx")
    assert [len(p[1]) for p in plan] == [4]
