"""The native MeshLab plugin (meshlab_plugin/) in its two real hosts.

* MeshLab 2020.09: Debian's ``meshlabserver`` under ``xvfb-run``. The tests do
  not touch the system's plugin directory: they run a copy of the binary in a
  temporary prefix whose ``lib/x86_64-linux-gnu/meshlab/plugins`` links
  Debian's plugins and ours (MeshLab looks for plugins next to its binary).
* PyMeshLab 2025.7: ``pymeshlab.load_plugin``, in a subprocess per test so
  that this process's PyMeshLab (and lexfilter's Python registration of the
  same filter names) is left alone.

Each host's plugin is taken from ``build/plugin-<host>/`` (README:
meshlab_plugin/README.md): the real plugin ``libfilter_lexfilter.so`` and,
when built with ``-DLEXFILTER_ENGINE_TEST_DOUBLE=ON``, the test plugin
``libfilter_lexfilter_test_double.so`` whose stand-in engine echoes what the
adapter handed it (meshlab_plugin/tests/engine_test_double.cpp). Tests of the
adapter alone run on the test double; registration, parameters and errors
on every build present; equality with lexfilter.reconstruct_closed on the
real plugin only. Each test is skipped, saying which build is missing, when
its plugin is not built.
"""

import functools
import html
import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
from xml.sax.saxutils import quoteattr

import numpy as np
import pytest

from _clouds import core_circle, torus, write_ply

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOSTS = ("2020.09", "2025.07")
CLOSED = "generate_surface_reconstruction_lexicographic_closed"
OPEN = "generate_surface_reconstruction_lexicographic_open"
CLOSED_DISPLAY = "Lexicographic closed reconstruction"
OPEN_DISPLAY = "Lexicographic open patch"
DEBIAN_MESHLAB = "/usr/lib/x86_64-linux-gnu/meshlab"
# the markers of the fixtures lie on the torus' core circle (radius 1, z = 0),
# where no surface point is (the tube radius is 0.3)
MARKER_CONDITION = "(abs(z) < 0.01) && (abs(sqrt(x*x+y*y) - 1) < 0.01)"


def manifest():
    with open(os.path.join(ROOT, "plugin_manifest.json"), encoding="utf-8") as fh:
        return json.load(fh)


def spec(python_name):
    return next(f for f in manifest()["filters"] if f["python_name"] == python_name)


def plugin_path(host, kind):
    name = {"real": "libfilter_lexfilter.so",
            "double": "libfilter_lexfilter_test_double.so"}[kind]
    return os.path.join(ROOT, "build", f"plugin-{host}", name)


@functools.lru_cache(maxsize=None)
def _build_test_double(host):
    """Build the test-double plugin in the tree `lexfilter install-meshlab-plugin
    --cache-dir build` configured (the install never builds it); None when there is no
    such tree, else the build's output (a failure there is a failure, not a skip)."""
    tree = os.path.join(ROOT, "build", f"plugin-{host}")
    if not os.path.exists(os.path.join(tree, "CMakeCache.txt")):
        return None
    for cmd in (["cmake", "-S", os.path.join(ROOT, "meshlab_plugin"), "-B", tree,
                 "-DLEXFILTER_ENGINE_TEST_DOUBLE=ON"],
                ["cmake", "--build", tree, "--target", "filter_lexfilter_test_double",
                 "-j", str(os.cpu_count() or 1)]):
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1200)
        if proc.returncode != 0:
            pytest.fail(f"{' '.join(cmd)} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}")
    return tree


def require(host, kind):
    path = plugin_path(host, kind)
    if kind == "double":  # (re)built once per session: cmake rebuilds what changed
        _build_test_double(host)
    if not os.path.exists(path):
        how = ("cmake -S meshlab_plugin -B build/plugin-{h} -DHOST={h}" +
               (" -DLEXFILTER_ENGINE_TEST_DOUBLE=ON" if kind == "double" else "") +
               " && cmake --build build/plugin-{h}").format(h=host)
        pytest.skip(f"{kind} plugin for MeshLab {host} not built ({path}); build it with: {how}")
    return path


def builds(host):
    """(host, kind) for every plugin build of `host` (present or not: `require` skips)."""
    return [pytest.param(host, kind, id=f"{host}-{kind}") for kind in ("real", "double")]


def marked_torus(n, seed=3):
    """A torus cloud of `n` points with 4 marker points on its core circle among its rows.

    float32-exact, so that MeshLab 2020.09's float vertices hold the same
    points. The markers sit at rows 0, 2, n // 4 and n + 3 so that vertex
    numbers of the cloud and of the points handed to the engine differ from
    the start.
    """
    at = [0, 2, n // 4, n + 3]
    points = np.empty((n + 4, 3))
    markers = np.zeros(n + 4, dtype=bool)
    markers[at] = True
    points[markers], points[~markers] = core_circle(4), torus(n, seed=seed)
    return points.astype(np.float32).astype(np.float64), markers


@pytest.fixture(scope="module")
def cloud():
    """The 600-point marked torus (rows 0, 2, 150 and 603 are markers)."""
    return marked_torus(600)


# the engine's own thread count (LEXFILTER_THREADS; 2 forces the parallel
# stages, TBB's Delaunay insertion included where linked, even on small clouds)
EQUALITY_CASES = [pytest.param(n, threads, id=f"{n}pts-{threads}threads")
                  for n in (600, 20000) for threads in ("1", "2")]


# ---------------------------------------------------------------- PyMeshLab 2025.7

def run_pymeshlab(plugin, *bodies, with_stdout=False, env_extra=None, **values):
    """Run `bodies` in a fresh Python with `plugin` loaded; return the value it assigns to `out`.

    The code sees ``pymeshlab`` (as ``pm``), ``np`` and the keyword `values`
    (through JSON). With `with_stdout`, also return what the process printed
    (PyMeshLab's print_* functions write from C++, past Python's sys.stdout).
    """
    fd, result = tempfile.mkstemp(suffix=".json")
    os.close(fd)
    # the values go through a file: a large cloud exceeds the command line's limit
    fd, given = tempfile.mkstemp(suffix=".json")
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        json.dump(values, fh)
    code = "\n".join([
        "import json", "import numpy as np", "import pymeshlab as pm",
        f"pm.load_plugin({plugin!r})",
        f"globals().update(json.load(open({given!r}, encoding='utf-8')))",
        *map(textwrap.dedent, bodies),
        f"json.dump(out, open({result!r}, 'w'))"])
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # no lexfilter import
    env.update(env_extra or {})
    try:
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=300, env=env, cwd=ROOT)
        assert proc.returncode == 0, proc.stderr[-3000:]
        with open(result, encoding="utf-8") as fh:
            out = json.load(fh)
    finally:
        os.unlink(result)
        os.unlink(given)
    return (out, proc.stdout) if with_stdout else out


LOAD_CLOUD = """
ms = pm.MeshSet()
ms.add_mesh(pm.Mesh(vertex_matrix=np.array(points, dtype=np.float64)), "cloud")
"""


@pytest.mark.parametrize("host, kind", builds("2025.07"))
def test_pymeshlab_lists_both_filters_with_manifest_parameters(host, kind):
    plugin = require(host, kind)
    out, printed = run_pymeshlab(plugin, """
        listed = [n for n in pm.filter_list() if 'lexicographic' in n]
        pm.print_filter_parameter_list(closed)
        ms = pm.MeshSet()
        ms.add_mesh(pm.Mesh(vertex_matrix=np.eye(4, 3)), "cloud")
        values = {n: ms.filter_parameter_values(n) for n in (closed, open_)}
        out = dict(listed=listed, values=values)
        """, with_stdout=True, closed=CLOSED, open_=OPEN)
    assert sorted(out["listed"]) == [CLOSED, OPEN]
    for name in (CLOSED, OPEN):
        params = spec(name)["parameters"]
        # PyMeshLab's own defaults: enums as indices, numbers, bools, strings
        expected = {p["name"]: (p["values"].index(p["default"]) if p["type"] == "enum"
                                else 0 if p["type"] == "mesh"  # RichMesh: the current layer
                                else p["default"]) for p in params}
        assert list(out["values"][name]) == [p["name"] for p in params]
        assert out["values"][name] == expected
    for p in spec(CLOSED)["parameters"]:
        assert f"\t{p['name']} :" in printed


@pytest.mark.parametrize("host, kind", builds("2025.07"))
def test_pymeshlab_filter_info_is_the_manifest_description(host, kind):
    plugin = require(host, kind)
    _, printed = run_pymeshlab(plugin, """
        pm.print_plugin_filter_list('FilterLexfilter')
        out = None
        """, with_stdout=True)
    assert CLOSED in printed and OPEN in printed


def test_pymeshlab_reads_the_selection_and_adds_a_layer(cloud):
    plugin = require("2025.07", "double")
    points, markers = cloud
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
        selected = int(ms.current_mesh().selected_vertex_number())
        measures = ms.apply_filter(closed, seedsource='selection')
        layer = ms.current_mesh()
        out = dict(selected=selected, measures=measures, n_layers=ms.mesh_number(),
                   label=layer.label(), vertices=layer.vertex_matrix().tolist(),
                   faces=layer.face_matrix().tolist(),
                   cloud_faces=ms.mesh(0).face_number(), cloud_vertices=ms.mesh(0).vertex_number())
        """, points=points.tolist(), condition=MARKER_CONDITION, closed=CLOSED)
    assert out["selected"] == markers.sum() == 4
    m = out["measures"]
    # the test double counts the markers it was given (all inside)
    assert (m["seed_markers"], m["inside_seeds"], m["outside_seeds"]) == (4, 4, 0)
    assert m["vertices_number"] == len(points)
    assert out["n_layers"] == 2 and out["label"] == "cloud lexicographic closed"
    assert (out["cloud_vertices"], out["cloud_faces"]) == (len(points), 0)  # cloud kept
    np.testing.assert_array_equal(out["vertices"], points)  # all vertices, in order
    # the double's tetrahedron on engine points 0..3: the first 4 unselected vertices
    unselected = np.flatnonzero(~markers)[:4]
    faces = np.array(out["faces"])
    np.testing.assert_array_equal(np.unique(faces), unselected)
    assert not np.isin(faces, np.flatnonzero(markers)).any()


def test_pymeshlab_selection_marks_the_outside(cloud):
    plugin = require("2025.07", "double")
    points, _ = cloud
    m = run_pymeshlab(plugin, LOAD_CLOUD, """
        ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
        out = ms.apply_filter(closed, seedsource='selection', selectionside='outside')
        """, points=points.tolist(), condition=MARKER_CONDITION, closed=CLOSED)
    assert (m["seed_markers"], m["inside_seeds"], m["outside_seeds"]) == (4, 0, 4)


def test_pymeshlab_skips_deleted_vertices(cloud):
    """After a native deletion the new layer holds exactly the remaining vertices, in order.

    PyMeshLab compacts the mesh after the deletion; deleted vertices left in
    place are covered by test_meshlabserver_skips_deleted_vertices.
    """
    plugin = require("2025.07", "double")
    points, markers = cloud
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        ms.apply_filter('compute_selection_by_condition_per_vertex', condselect='x > 0.5')
        ms.apply_filter('meshing_remove_selected_vertices')
        m = ms.apply_filter(closed)
        out = dict(m=m, vertices=ms.current_mesh().vertex_matrix().tolist())
        """, points=points.tolist(), closed=CLOSED)
    kept = points[points[:, 0] <= 0.5]
    assert out["m"]["vertices_number"] == len(kept)
    np.testing.assert_array_equal(out["vertices"], kept)


def test_pymeshlab_pickpoints_split_by_name(tmp_path, cloud):
    plugin = require("2025.07", "double")
    points, _ = cloud
    pp = tmp_path / "seeds.pp"
    pp.write_text('<!DOCTYPE PickedPoints>\n<PickedPoints>\n'
                  ' <point x="1" y="0" z="0" name="in1" active="1"/>\n'
                  ' <point x="0" y="1" z="0" name="in2" active="1"/>\n'
                  ' <point x="-1" y="0" z="0" name="in3" active="0"/>\n'
                  ' <point x="0" y="0" z="0" name="OUT_hole" active="1"/>\n'
                  '</PickedPoints>\n')
    m = run_pymeshlab(plugin, LOAD_CLOUD, """
        out = ms.apply_filter(closed, seedsource='pickpoints', ppfile=pp)
        """, points=points.tolist(), closed=CLOSED, pp=str(pp))
    # active="0" is ignored; names starting with "out" (any case) are outside
    assert (m["inside_seeds"], m["outside_seeds"]) == (2, 1)
    assert m["vertices_number"] == len(points)


ERRORS = [
    pytest.param(CLOSED, dict(seedsource="selection"), "no selected vertex", id="no-selection"),
    pytest.param(CLOSED, dict(seedsource="normals"), "has no vertex normals", id="normals"),
    pytest.param(CLOSED, dict(backend="qhull"), "native plugin triangulates with CGAL",
                 id="qhull"),
    pytest.param(CLOSED, dict(seedsource="pickpoints", ppfile="/nonexistent/seeds.pp"),
                 "cannot open the PickPoints file", id="missing-pp"),
    pytest.param(OPEN, {}, "has no selected vertex", id="open"),
]


@pytest.mark.parametrize("kind", ["real", "double"])
@pytest.mark.parametrize("name, params, message", ERRORS)
def test_pymeshlab_errors_are_pymeshlab_exceptions(cloud, kind, name, params, message):
    plugin = require("2025.07", kind)
    points, _ = cloud
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        try:
            ms.apply_filter(name, **params)
            out = None
        except pm.PyMeshLabException as e:
            out = dict(text=str(e), layers=ms.mesh_number())
        """, points=points.tolist(), name=name, params=params)
    assert out is not None, "no PyMeshLabException"
    assert message in out["text"] and spec(name)["display_name"] in out["text"]
    assert out["layers"] == 1  # nothing added


@pytest.mark.parametrize("kind", ["real", "double"])
def test_pymeshlab_engine_errors_are_pymeshlab_exceptions(kind):
    plugin = require("2025.07", kind)
    out = run_pymeshlab(plugin, """
        ms = pm.MeshSet()
        ms.add_mesh(pm.Mesh(vertex_matrix=np.eye(3)), "three")
        try:
            ms.apply_filter(closed)
            out = None
        except pm.PyMeshLabException as e:
            out = str(e)
        """, closed=CLOSED)
    assert out is not None and f"{CLOSED_DISPLAY}: " in out  # the engine's message follows


@pytest.mark.parametrize("kind", ["real", "double"])
def test_pymeshlab_filter_script_round_trip(tmp_path, cloud, kind):
    """save_filter_script records our step; load_filter_script + apply_filter_script replays it."""
    plugin = require("2025.07", kind)
    points, markers = cloud
    script = tmp_path / "recorded.mlx"
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
        first = ms.apply_filter(closed, seedsource='selection', minpersistence=3.5)
        ms.save_filter_script(script)
        faces = ms.current_mesh().face_matrix().tolist()
        again = pm.MeshSet()
        again.add_mesh(pm.Mesh(vertex_matrix=np.array(points, dtype=np.float64)), "cloud")
        again.load_filter_script(script)
        again.apply_filter_script()
        out = dict(faces=faces, replayed=again.current_mesh().face_matrix().tolist(),
                   layers=again.mesh_number(), text=open(script).read())
        """, points=points.tolist(), condition=MARKER_CONDITION, closed=CLOSED,
        script=str(script))
    assert f'<filter name="{CLOSED_DISPLAY}">' in out["text"]
    assert 'name="seedsource"' in out["text"] and 'value="3.5"' in out["text"]
    assert out["layers"] == 2 and len(out["faces"]) > 0
    assert out["replayed"] == out["faces"]
    check_selection_run(out["faces"], points, markers, kind)


@pytest.mark.parametrize("n, threads", EQUALITY_CASES)
def test_pymeshlab_equals_python_api(n, threads):
    """The real plugin's faces equal lexfilter.reconstruct_closed on the same input, face for
    face, whatever the engine's thread count."""
    plugin = require("2025.07", "real")
    import lexfilter

    points, markers = marked_torus(n)
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
        m = ms.apply_filter(closed, seedsource='selection')
        out = dict(m=m, faces=ms.current_mesh().face_matrix().tolist())
        """, points=points.tolist(), condition=MARKER_CONDITION, closed=CLOSED,
        env_extra={"LEXFILTER_THREADS": threads})
    keep = np.flatnonzero(~markers)
    expected = lexfilter.reconstruct_closed(points[keep], inside=points[markers])
    np.testing.assert_array_equal(np.array(out["faces"]), keep[expected.faces])
    m = out["m"]
    assert (m["genus"], m["boundary_edges"], m["is_watertight"]) == (1, 0, True)
    assert m["faces_number"] == len(expected.faces)
    assert m["points_used"] == expected.info.points_used


def automatic_cloud(name):
    """A cloud without markers for the automatic seeds, float32-exact (2020.09 holds floats),
    and the path of the labelling it takes (tests/test_labelling_fallbacks.py)."""
    if name == "torus":
        points = torus(2000, seed=5)
    elif name in ("hemisphere", "sphere"):
        points = np.random.default_rng(1).normal(size=(3000, 3))
        points /= np.linalg.norm(points, axis=1, keepdims=True)
        if name == "hemisphere":  # a third of the surface is a cap: the labelling and a warning
            points[:, 2] = np.abs(points[:, 2])
    else:  # noise thicker than the sampling: the labelling's scale-aware seeds
        from benchmarks import shapes

        points = shapes.make_shape("sphere_noise2_out5").points
    return points.astype(np.float32).astype(np.float64)


# (cloud, seedsource, reconstruct_closed's seeds, the seed source it reports, message start)
AUTOMATIC_CASES = [
    pytest.param("torus", "automatic", "auto", "labelling", "inside/outside labelling: ",
                 id="torus-labelling"),
    # noise wider than the sampling: the scale-aware seeds (engine/src/noise_labels.hpp);
    # the voids fallback behind them is tested in tests/test_labelling_fallbacks.py
    pytest.param("noisy", "automatic", "auto", "labelling", "inside/outside labelling: ",
                 id="noisy-scale-aware-labelling"),
    pytest.param("hemisphere", "automatic", "auto", "labelling", "inside/outside labelling: ",
                 id="hemisphere-cap-warning"),
    pytest.param("sphere", "persistence", "persistence", "persistence", "1 void(s) with ",
                 id="sphere-persistence"),
]


def expected_automatic(name, seeds, source, start):
    import warnings

    import lexfilter

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = lexfilter.reconstruct_closed(automatic_cloud(name), seeds=seeds)
    assert r.seeds.source == source and r.seeds.message.startswith(start)  # the path meant
    return r, [str(w.message) for w in caught if "unsure inside/outside" in str(w.message)]


@pytest.mark.parametrize("name, seedsource, seeds, source, start", AUTOMATIC_CASES)
def test_pymeshlab_automatic_seeds_equal_python_api(name, seedsource, seeds, source, start):
    """seedsource=automatic is the engine's labelling with its fallbacks, persistence the
    voids alone: the real plugin's faces equal lexfilter.reconstruct_closed's, and the cap
    warning is counted in the returned dict (PyMeshLab drops its text; meshlabserver's log
    has it, below)."""
    plugin = require("2025.07", "real")
    expected, warned = expected_automatic(name, seeds, source, start)
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        m = ms.apply_filter(closed, seedsource=seedsource)
        out = dict(m=m, faces=ms.current_mesh().face_matrix().tolist())
        """, points=automatic_cloud(name).tolist(), closed=CLOSED, seedsource=seedsource)
    np.testing.assert_array_equal(np.array(out["faces"]), expected.faces)
    assert out["m"]["points_used"] == expected.info.points_used
    assert out["m"]["seed_warnings"] == len(warned) == len(expected.seeds.warnings)
    assert bool(warned) == (name == "hemisphere")


def test_pymeshlab_automatic_open_scan_points_to_the_open_patch():
    plugin = require("2025.07", "real")
    from _clouds import sample_vertices

    from lexfilter import SeedError

    points, _ = sample_vertices(os.path.join("rangemaps", "face000.ply"))
    import lexfilter

    with pytest.raises(SeedError, match="use the open patch") as want:
        lexfilter.reconstruct_closed(points)
    out = run_pymeshlab(plugin, LOAD_CLOUD, """
        try:
            ms.apply_filter(closed)
            out = None
        except pm.PyMeshLabException as e:
            out = str(e)
        """, points=points.tolist(), closed=CLOSED)
    assert out is not None and str(want.value) in out


# ---------------------------------------------------------------- MeshLab 2020.09

def meshlab_host(tmp_path, plugin):
    """meshlabserver in a private prefix with Debian's plugins and `plugin` (private_meshlab.sh)."""
    if not (shutil.which("meshlabserver") and shutil.which("xvfb-run")
            and os.path.exists(os.path.join(DEBIAN_MESHLAB, "libmeshlab-common.so"))):
        pytest.skip("needs Debian's MeshLab 2020.09 and xvfb-run (apt-get install meshlab xvfb)")
    prefix = tmp_path / "meshlab"
    subprocess.run(["sh", os.path.join(ROOT, "meshlab_plugin", "private_meshlab.sh"), str(prefix),
                    plugin], check=True, capture_output=True)
    return str(prefix / "bin" / "meshlabserver")


def meshlabserver(binary, *args, cwd, env_extra=None):
    proc = subprocess.run(["xvfb-run", "-a", binary, *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, **(env_extra or {})})
    return proc.returncode, proc.stdout + proc.stderr


def mlx_2020(filters):
    """A 2020.09 filter script: [(display name, [(type, name, value, extra attrs)])]."""
    lines = ["<!DOCTYPE FilterScript>", "<FilterScript>"]
    for name, params in filters:
        lines.append(f' <filter name="{name}">')
        for kind, pname, value, extra in params:
            value = quoteattr(str(value))
            lines.append(f'  <Param type="{kind}" name="{pname}" value={value}{extra}/>')
        lines.append(" </filter>")
    lines.append("</FilterScript>")
    return "\n".join(lines) + "\n"


def closed_step(**values):
    """Our closed filter with every manifest parameter (meshlabserver wants them all)."""
    kinds = {"enum": "RichEnum", "string": "RichString", "float": "RichFloat", "bool": "RichBool"}
    params = []
    for p in spec(CLOSED)["parameters"]:
        value = values.get(p["name"], p["default"])
        extra = ""
        if p["type"] == "enum":
            extra = f' enum_cardinality="{len(p["values"])}"' + "".join(
                f' enum_val{i}="{v}"' for i, v in enumerate(p["values"]))
            value = p["values"].index(value)
        elif p["type"] == "bool":
            value = str(value).lower()
        params.append((kinds[p["type"]], p["name"], value, extra))
    return (CLOSED_DISPLAY, params)


SELECT_MARKERS = ("Conditional Vertex Selection",
                  [("RichString", "condSelect", MARKER_CONDITION, "")])


def read_mesh(path):
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(path))
    return ms.current_mesh().vertex_matrix(), ms.current_mesh().face_matrix()


def check_selection_run(faces, points, markers, kind):
    """`faces` of a run seeded by the selected `markers`: the test double's tetrahedron on the
    first 4 unselected vertices, or the real engine's lexfilter.reconstruct_closed faces."""
    faces = np.asarray(faces)
    keep = np.flatnonzero(~markers)
    if kind == "double":
        np.testing.assert_array_equal(np.unique(faces), keep[:4])
    else:
        import lexfilter

        expected = lexfilter.reconstruct_closed(points[keep], inside=points[markers])
        np.testing.assert_array_equal(faces, keep[expected.faces])


@pytest.mark.parametrize("host, kind", builds("2020.09"))
def test_meshlabserver_lists_both_filters(tmp_path, host, kind):
    binary = meshlab_host(tmp_path, require(host, kind))
    rc, log = meshlabserver(binary, "-d", tmp_path / "dump.txt", cwd=tmp_path)
    dump = (tmp_path / "dump.txt").read_text()
    assert rc == 0, log
    assert "Current Plugins Dir is: " + str(tmp_path / "meshlab") in log
    for python_name in (CLOSED, OPEN):
        s = spec(python_name)
        section = dump.split(f" {s['display_name']} \n", 1)[1].split("\\section", 1)[0]
        assert s["description"] in section
        # filter info is rich text: "<layer>" in the manifest arrives escaped, not as a tag
        assert html.escape(s["adds"], quote=False) in section
        for p in s["parameters"]:
            assert f"<TD> {p['label']} </TD> <TD><i> {p['description']}" in section


def test_meshlabserver_script_reads_the_selection(tmp_path, cloud):
    """A native selection filter, then ours, in a script: the markers are the selection."""
    binary = meshlab_host(tmp_path, require("2020.09", "double"))
    points, markers = cloud
    write_ply(tmp_path / "cloud.ply", points, binary=True)
    (tmp_path / "s.mlx").write_text(mlx_2020([SELECT_MARKERS, closed_step(seedsource="selection")]))
    rc, log = meshlabserver(binary, "-i", "cloud.ply", "-o", "out.ply", "-s", "s.mlx",
                            cwd=tmp_path)
    assert rc == 0, log
    assert "seeds (selection): 4 inside, 0 outside" in log
    vertices, faces = read_mesh(tmp_path / "out.ply")  # -o saves the current (new) layer
    np.testing.assert_array_equal(vertices, points)
    np.testing.assert_array_equal(np.unique(faces), np.flatnonzero(~markers)[:4])


def test_meshlabserver_skips_deleted_vertices(tmp_path, cloud):
    """MeshLab's Delete Selected Vertices leaves deleted vertices in place: they are skipped."""
    binary = meshlab_host(tmp_path, require("2020.09", "double"))
    points, _ = cloud
    write_ply(tmp_path / "cloud.ply", points, binary=True)
    select = ("Conditional Vertex Selection", [("RichString", "condSelect", "x > 0.5", "")])
    (tmp_path / "s.mlx").write_text(
        mlx_2020([select, ("Delete Selected Vertices", []), closed_step()]))
    rc, log = meshlabserver(binary, "-i", "cloud.ply", "-o", "out.ply", "-s", "s.mlx",
                            cwd=tmp_path)
    assert rc == 0, log
    vertices, faces = read_mesh(tmp_path / "out.ply")
    np.testing.assert_array_equal(vertices, points[points[:, 0] <= 0.5])
    assert faces.max() < len(vertices)


@pytest.mark.parametrize("kind", ["real", "double"])
def test_one_script_in_both_hosts(tmp_path, cloud, kind):
    """One 2020.09-style script (native selection, then ours) in meshlabserver and PyMeshLab."""
    plugin_2025 = require("2025.07", kind)
    binary = meshlab_host(tmp_path, require("2020.09", kind))
    points, markers = cloud
    write_ply(tmp_path / "cloud.ply", points, binary=True)
    script = tmp_path / "s.mlx"
    script.write_text(mlx_2020([SELECT_MARKERS, closed_step(seedsource="selection")]))
    rc, log = meshlabserver(binary, "-i", "cloud.ply", "-o", "out.ply", "-s", "s.mlx",
                            cwd=tmp_path)
    assert rc == 0, log
    _, faces_2020 = read_mesh(tmp_path / "out.ply")
    out = run_pymeshlab(plugin_2025, LOAD_CLOUD, """
        ms.load_filter_script(script)
        ms.apply_filter_script()
        out = dict(layers=ms.mesh_number(), faces=ms.current_mesh().face_matrix().tolist())
        """, points=points.tolist(), script=str(script))
    assert out["layers"] == 2
    np.testing.assert_array_equal(np.array(out["faces"]), faces_2020)
    check_selection_run(faces_2020, points, markers, kind)


@pytest.mark.parametrize("kind", ["real", "double"])
def test_meshlabserver_runs_a_pymeshlab_script(tmp_path, cloud, kind):
    """An .mlx saved by PyMeshLab 2025.7 (native selection, then ours) runs in meshlabserver."""
    plugin_2025 = require("2025.07", kind)
    binary = meshlab_host(tmp_path, require("2020.09", kind))
    points, markers = cloud
    write_ply(tmp_path / "cloud.ply", points, binary=True)
    run_pymeshlab(plugin_2025, LOAD_CLOUD, """
        ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
        ms.apply_filter(closed, seedsource='selection')
        ms.save_filter_script(script)
        out = None
        """, points=points.tolist(), condition=MARKER_CONDITION, closed=CLOSED,
        script=str(tmp_path / "py.mlx"))
    rc, log = meshlabserver(binary, "-i", "cloud.ply", "-o", "out.ply", "-s", "py.mlx",
                            cwd=tmp_path)
    assert rc == 0, log
    _, faces = read_mesh(tmp_path / "out.ply")
    check_selection_run(faces, points, markers, kind)


@pytest.mark.parametrize("kind", ["real", "double"])
def test_meshlabserver_reports_engine_errors(tmp_path, kind):
    binary = meshlab_host(tmp_path, require("2020.09", kind))
    write_ply(tmp_path / "three.ply", np.eye(3), binary=True)
    (tmp_path / "s.mlx").write_text(mlx_2020([closed_step()]))
    rc, log = meshlabserver(binary, "-i", "three.ply", "-o", "out.ply", "-s", "s.mlx",
                            cwd=tmp_path)
    assert rc != 0 and not (tmp_path / "out.ply").exists()
    assert f"{CLOSED_DISPLAY}: " in log  # the reason is logged, not just "Problem with filter"


@pytest.mark.parametrize("n, threads", EQUALITY_CASES)
def test_meshlabserver_torus_equals_python_api(tmp_path, n, threads):
    """A native selection filter, then ours, in meshlabserver: the watertight genus-1 torus,
    equal to lexfilter.reconstruct_closed face for face, whatever the engine's thread count."""
    binary = meshlab_host(tmp_path, require("2020.09", "real"))
    import lexfilter

    points, markers = marked_torus(n)
    write_ply(tmp_path / "cloud.ply", points, binary=True)
    (tmp_path / "s.mlx").write_text(mlx_2020([SELECT_MARKERS, closed_step(seedsource="selection")]))
    rc, log = meshlabserver(binary, "-i", "cloud.ply", "-o", "out.ply", "-s", "s.mlx",
                            cwd=tmp_path, env_extra={"LEXFILTER_THREADS": threads})
    assert rc == 0, log
    assert "seeds (selection): 4 inside, " in log  # tetrahedra: the markers' 4, all distinct
    assert "topology: watertight, genus 1, 0 non-manifold edges" in log
    vertices, faces = read_mesh(tmp_path / "out.ply")
    np.testing.assert_array_equal(vertices, points)  # the new layer: every cloud vertex
    keep = np.flatnonzero(~markers)
    expected = lexfilter.reconstruct_closed(points[keep], inside=points[markers])
    np.testing.assert_array_equal(faces, keep[expected.faces])


@pytest.mark.parametrize("name, seedsource, seeds, source, start", AUTOMATIC_CASES)
def test_meshlabserver_automatic_seeds_equal_python_api(tmp_path, name, seedsource, seeds,
                                                        source, start):
    """The same automatic seeds in meshlabserver (2020.09): faces equal to
    lexfilter.reconstruct_closed, the seed message and the cap warning in the log."""
    binary = meshlab_host(tmp_path, require("2020.09", "real"))
    expected, warned = expected_automatic(name, seeds, source, start)
    write_ply(tmp_path / "cloud.ply", automatic_cloud(name), binary=True)
    (tmp_path / "s.mlx").write_text(mlx_2020([closed_step(seedsource=seedsource)]))
    rc, log = meshlabserver(binary, "-i", "cloud.ply", "-o", "out.ply", "-s", "s.mlx",
                            cwd=tmp_path)
    assert rc == 0, log
    assert f"seeds ({seedsource}): " in log and expected.seeds.message in log
    assert all(f"warning: {w}" in log for w in warned)
    assert bool(warned) == (name == "hemisphere")
    vertices, faces = read_mesh(tmp_path / "out.ply")
    np.testing.assert_array_equal(vertices, automatic_cloud(name))
    np.testing.assert_array_equal(faces, expected.faces)


def test_meshlabserver_automatic_open_scan_points_to_the_open_patch(tmp_path):
    binary = meshlab_host(tmp_path, require("2020.09", "real"))
    from _clouds import sample_vertices

    points, _ = sample_vertices(os.path.join("rangemaps", "face000.ply"))
    write_ply(tmp_path / "scan.ply", points, binary=True)
    (tmp_path / "s.mlx").write_text(mlx_2020([closed_step()]))
    rc, log = meshlabserver(binary, "-i", "scan.ply", "-o", "out.ply", "-s", "s.mlx",
                            cwd=tmp_path)
    assert rc != 0 and not (tmp_path / "out.ply").exists()
    assert "no enclosed volume found: the inside/outside labelling found" in log
    assert "use the open patch" in log
