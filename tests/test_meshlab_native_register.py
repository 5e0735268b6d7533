"""``import lexfilter`` with the native plugin installed (``lexfilter install-meshlab-plugin``).

Each test runs a fresh Python whose ``LEXFILTER_MESHLAB_PLUGIN_DIR`` points at
a temporary folder holding (or not) the PyMeshLab 2025.7 build from
``build/plugin-2025.07/``, so neither this process nor the package folder is
touched.
"""

import json
import os
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from test_meshlab_plugin import CLOSED, MARKER_CONDITION, OPEN, marked_torus

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILT = os.path.join(ROOT, "build", "plugin-2025.07", "libfilter_lexfilter.so")


def run(codes, plugin_dir, tmp_path, **values):
    """Run the `codes` after ``import lexfilter`` in a fresh Python; return its `out`."""
    (tmp_path / "values.json").write_text(json.dumps(values))
    result = tmp_path / "out.json"
    program = "\n".join([
        "import json, numpy as np, pymeshlab as pm, lexfilter",
        f"globals().update(json.load(open({str(tmp_path / 'values.json')!r})))",
        *map(textwrap.dedent, codes),
        f"json.dump(out, open({str(result)!r}, 'w'))"])
    env = {**os.environ, "PYTHONPATH": ROOT, "LEXFILTER_MESHLAB_PLUGIN_DIR": str(plugin_dir)}
    proc = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True,
                          timeout=300, env=env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(result.read_text())


@pytest.fixture
def installed(tmp_path):
    if not os.path.exists(BUILT):
        pytest.skip("the PyMeshLab 2025.7 plugin is not built: "
                    "lexfilter install-meshlab-plugin --host 2025.07 --cache-dir build")
    folder = tmp_path / "plugins"
    folder.mkdir()
    shutil.copy(BUILT, folder / "libfilter_lexfilter.so")
    return folder


LOAD = """
points = np.array(points)
def cloud():
    ms = pm.MeshSet()
    ms.add_mesh(pm.Mesh(vertex_matrix=points), "cloud")
    ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
    return ms
"""


def test_import_loads_the_installed_plugin_next_to_the_python_methods(installed, tmp_path):
    """Native apply_filter, the MeshSet method (native now: the closed filter misses
    nothing) and the Python implementation of the manifest give the same faces."""
    points, _ = marked_torus(600)
    out = run([LOAD, """
        from lexfilter.meshlab._filters import make_method
        native = cloud()
        native.apply_filter(closed, seedsource='selection')
        method = cloud()
        method_measures = getattr(method, closed)(seedsource='selection')
        python = cloud()
        python_measures = make_method(closed)(python, seedsource='selection')
        native.save_filter_script('recorded.mlx')
        automatic = cloud()  # automatic: the engine's labelling, as the Python filter
        automatic.apply_filter(closed)
        persistence = cloud()  # the voids alone: none stands out on this torus
        try:
            persistence.apply_filter(closed, seedsource='persistence')
            persistence_error = None
        except pm.PyMeshLabException as e:
            persistence_error = str(e)
        faces = lambda ms: ms.current_mesh().face_matrix().tolist()
        out = dict(listed=sorted(n for n in pm.filter_list() if 'lexicographic' in n),
                   python_method=getattr(getattr(pm.MeshSet, closed), '_lexfilter', False),
                   same=faces(native) == faces(python) == faces(method),
                   faces=int(native.current_mesh().face_number()),
                   genus=python_measures['genus'], method_genus=method_measures['genus'],
                   script=open('recorded.mlx').read(), persistence_error=persistence_error,
                   automatic=faces(automatic))
        """], installed, tmp_path, points=points.tolist(), condition=MARKER_CONDITION,
        closed=CLOSED)
    assert out["listed"] == sorted([CLOSED, OPEN])
    assert out["python_method"] is False  # PyMeshLab's own method: one registration
    assert out["same"] and out["faces"] == 1200 and out["genus"] == out["method_genus"] == 1
    assert '<filter name="Lexicographic closed reconstruction">' in out["script"]
    from lexfilter import SeedError, _engine  # the plugin hands every vertex to the engine
    with pytest.raises(SeedError) as want:
        _engine.reconstruct_closed(points, None, seeds="persistence")
    assert out["persistence_error"] is not None and str(want.value) in out["persistence_error"]
    np.testing.assert_array_equal(np.array(out["automatic"]),
                                  _engine.reconstruct_closed(points, None)["faces"])


def test_methods_are_bound_natively_once_nothing_is_missing(installed, tmp_path):
    """With NATIVE_MISSING emptied, register() binds PyMeshLab's own method (recorded in
    scripts), with our docstring."""
    points, _ = marked_torus(600)
    out = run([LOAD, """
        lexfilter.meshlab.NATIVE_MISSING.clear()
        lexfilter.register()
        method = getattr(pm.MeshSet, closed)
        ms = cloud()
        measures = getattr(ms, closed)(seedsource='selection')
        ms.save_filter_script('recorded.mlx')
        out = dict(python_method=getattr(method, '_lexfilter', False), doc=method.__doc__,
                   measures=measures, script=open('recorded.mlx').read())
        """], installed, tmp_path, points=points.tolist(), condition=MARKER_CONDITION,
        closed=CLOSED)
    assert out["python_method"] is False
    assert out["doc"].startswith("Lexicographic closed reconstruction\n")
    assert out["measures"]["genus"] == 1 and out["measures"]["is_watertight"] is True
    # the Python method is never recorded by save_filter_script; PyMeshLab's is
    assert '<filter name="Lexicographic closed reconstruction">' in out["script"]


def test_without_the_plugin_the_filters_stay_python(tmp_path):
    empty = tmp_path / "plugins"
    empty.mkdir()
    out = run(["""
        out = dict(listed=[n for n in pm.filter_list() if 'lexicographic' in n],
                   python_method=getattr(getattr(pm.MeshSet, closed), '_lexfilter', False),
                   loaded=lexfilter.meshlab.load_native_plugin())
        """], empty, tmp_path, closed=CLOSED)
    assert out == dict(listed=[], python_method=True, loaded=None)


def test_a_refused_plugin_warns_and_the_filters_stay_python(tmp_path):
    """A file PyMeshLab refuses (e.g. built for another PyMeshLab): a warning, no crash."""
    folder = tmp_path / "plugins"
    folder.mkdir()
    (folder / "libfilter_lexfilter.so").write_bytes(b"not a shared object")
    out = run(["""
        import warnings
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter('always')
            lexfilter.meshlab._native.clear()
            loaded = lexfilter.meshlab.load_native_plugin()
        out = dict(loaded=loaded, warnings=[str(w.message) for w in caught],
                   python_method=getattr(getattr(pm.MeshSet, closed), '_lexfilter', False))
        """], folder, tmp_path, closed=CLOSED)
    assert out["loaded"] is None and out["python_method"] is True
    assert len(out["warnings"]) == 1 and "rebuild it: lexfilter install-meshlab-plugin" \
        in out["warnings"][0]


@pytest.mark.parametrize("features, closed_missing, open_missing", [
    (dict(seeds=False, cleanups=False, open=False), 6, 1),  # persistence: its own seedsource
    (dict(seeds=True, cleanups=False, open=True), 2, 0),
    (dict(seeds=True, cleanups=True, open=True), 0, 0),  # this engine: nothing missing
])
def test_native_missing_follows_the_engine_features(monkeypatch, features, closed_missing,
                                                    open_missing):
    import lexfilter.meshlab as adapter

    monkeypatch.setattr(adapter, "_engine_features", lambda: features)
    assert len(adapter.native_missing(CLOSED)) == closed_missing
    assert len(adapter.native_missing(OPEN)) == open_missing
    if open_missing == 1:
        assert adapter.native_missing(OPEN) == ["the whole filter (the engine has no "
                                                "reconstruct_open)"]
