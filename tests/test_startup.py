"""Start-up: ``import lexfilter`` is lazy, yet the API and the PyMeshLab filters are all there.

Each import check runs in a fresh interpreter, since this test process has
long imported everything. Correctness only; the times are in
benchmarks/bench_startup.py.
"""

import json
import os
import pickle
import subprocess
import sys

import numpy as np
import pytest

import lexfilter

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEAVY = ("numba", "scipy", "pymeshlab")
CLOSED = "generate_surface_reconstruction_lexicographic_closed"
OPEN = "generate_surface_reconstruction_lexicographic_open"


def _fresh(code):
    """Run `code` in a new interpreter that imports this checkout; its stdout, parsed as JSON."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (ROOT, os.environ.get("PYTHONPATH", "")) if p))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""  # nothing printed by the import or the registration
    return json.loads(proc.stdout)


def test_import_lexfilter_imports_no_heavy_module():
    loaded = _fresh("import sys, json, lexfilter\n"
                    f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))")
    assert loaded == []


def test_cli_help_imports_no_heavy_module():
    code = ("import contextlib, io, json, sys\n"
            "from lexfilter.cli import main\n"
            "out = io.StringIO()\n"
            "with contextlib.redirect_stdout(out):\n"
            "    try:\n"
            "        main(['--help'])\n"
            "    except SystemExit as stop:\n"
            "        code = stop.code\n"
            f"print(json.dumps({{'code': code, 'usage': out.getvalue().startswith('usage:'), "
            f"'loaded': [m for m in {HEAVY!r} if m in sys.modules]}}))")
    assert _fresh(code) == {"code": 0, "usage": True, "loaded": []}


_CHECK_FILTERS = (
    "import json, sys\n"
    "import pymeshlab\n"
    "ms = pymeshlab.MeshSet()\n"
    # bound: ours (Python) or PyMeshLab's own binding of the native plugin, with our docstring
    f"bound = ['SoCG 2020' in (getattr(getattr(ms, n, None), '__doc__', '') or '') "
    f"for n in ({CLOSED!r}, {OPEN!r})]\n"
    "waiting = [type(f).__name__ for f in sys.meta_path if type(f).__module__.startswith('lexfilter')]\n"
    "print(json.dumps({'bound': bound, 'waiting': waiting}))\n")


@pytest.mark.parametrize("first", ["import pymeshlab\nimport lexfilter\n",
                                   "import lexfilter\nimport pymeshlab\n",
                                   "import lexfilter\nimport pymeshlab.pmeshlab\n"],
                         ids=["pymeshlab-first", "lexfilter-first", "lexfilter-then-submodule"])
def test_filters_registered_in_either_import_order(first):
    pytest.importorskip("pymeshlab")
    got = _fresh(first + _CHECK_FILTERS)
    assert got == {"bound": [True, True], "waiting": []}  # and the one-shot finder is gone


def test_import_hook_installed_once_and_pymeshlab_untouched_until_imported():
    code = ("import importlib, json, sys\n"
            "import lexfilter\n"
            "importlib.reload(lexfilter)\n"
            "waiting = [f for f in sys.meta_path if type(f).__module__.startswith('lexfilter')]\n"
            "print(json.dumps({'finders': len(waiting), 'pymeshlab': 'pymeshlab' in sys.modules}))")
    assert _fresh(code) == {"finders": 1, "pymeshlab": False}


def test_import_lexfilter_works_when_pymeshlab_cannot_be_imported():
    code = ("import json, sys\n"
            "sys.modules['pymeshlab'] = None  # what an uninstalled or blocked package gives\n"
            "import lexfilter\n"
            "print(json.dumps(lexfilter.__version__))")
    assert _fresh(code) == lexfilter.__version__


@pytest.mark.parametrize("package", ["lexfilter", "lexfilter.core", "lexfilter.geometry",
                                     "lexfilter.reconstruction", "lexfilter.io"])
def test_every_public_name_resolves_and_is_listed(package):
    module = __import__(package, fromlist=["_"])
    for name in module.__all__:
        value = getattr(module, name)
        assert name in dir(module)
        if not isinstance(value, str) and hasattr(value, "__module__"):
            # the very object of the defining module, not a copy or a wrapper
            assert getattr(sys.modules[value.__module__], name) is value
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        getattr(module, "no_such_name")


def test_star_import_and_subpackages_as_attributes():
    namespace = {}
    exec("from lexfilter import *", namespace)  # noqa: S102 - the public star import
    assert set(lexfilter.__all__) <= set(namespace)
    assert lexfilter.core.lexicographic_min_cut is lexfilter.core._lexmincut.lexicographic_min_cut
    assert lexfilter.geometry.triangle_order is lexfilter.geometry._order.triangle_order
    assert issubclass(lexfilter.SeedError, lexfilter.LexfilterError)


def test_results_and_reconstructor_pickle_after_lazy_import():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(300, 3))
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    result = lexfilter.reconstruct_closed(points, inside=[[0.0, 0.0, 0.0]])
    again = pickle.loads(pickle.dumps(result))
    assert type(again) is lexfilter.ClosedReconstruction
    np.testing.assert_array_equal(again.faces, result.faces)
    rec = pickle.loads(pickle.dumps(lexfilter.Reconstructor(points)))
    np.testing.assert_array_equal(rec.closed(inside=[[0.0, 0.0, 0.0]]).faces, result.faces)
