"""numba is no dependency of lexfilter: no module imports it, and a reconstruction never loads it.

Strict on purpose (issue 17: one production implementation per algorithm,
the engine). Each test lists the offending modules, so that while the last
kernels move to the engine the failure says where they are.
"""

import ast
import pathlib
import subprocess
import sys
import textwrap

import lexfilter

PACKAGE = pathlib.Path(lexfilter.__file__).parent


def _imports_numba(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "numba"
                                                for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                and node.module.split(".")[0] == "numba":
            return True
    return False


def test_the_scan_sees_an_import_of_numba(tmp_path):
    # the check itself can fail: both spellings are caught, a mere mention is not
    for text, want in [("import numba\n", True), ("from numba import njit\n", True),
                       ("def f():\n    import numba.core\n", True),
                       ("# numba\nx = 'numba'\n", False), ("from .numba import x\n", False)]:
        f = tmp_path / "m.py"
        f.write_text(text)
        assert _imports_numba(f) is want, text


def test_no_module_of_the_package_imports_numba():
    offending = sorted(str(p.relative_to(PACKAGE.parent)) for p in PACKAGE.rglob("*.py")
                       if _imports_numba(p))
    assert offending == [], f"modules importing numba: {offending}"


def test_a_closed_and_an_open_reconstruction_never_load_numba():
    code = textwrap.dedent("""
        import sys
        import numpy as np
        import lexfilter
        rng = np.random.default_rng(0)
        p = rng.normal(size=(2000, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        lexfilter.reconstruct_closed(p)
        lexfilter.reconstruct_closed(p, inside=[[0, 0, 0]], backend="qhull")
        t = np.linspace(0, 2 * np.pi, 40, endpoint=False)
        ring = np.c_[np.cos(t), np.sin(t), np.zeros(40)]
        cap = p[p[:, 2] > 0.1]
        q = np.r_[ring, cap]
        lexfilter.reconstruct_open(q, np.r_[np.arange(40), 0])
        loaded = sorted(m for m in sys.modules if m.split(".")[0] == "numba")
        users = sorted(m for m, mod in list(sys.modules.items())
                       if m.startswith("lexfilter") and "numba" in vars(mod))
        print(len(loaded), *users)
    """)
    n_loaded, *users = subprocess.run([sys.executable, "-c", code], capture_output=True,
                                      text=True, check=True).stdout.split()
    assert n_loaded == "0", f"numba loaded; lexfilter modules holding it: {users}"
