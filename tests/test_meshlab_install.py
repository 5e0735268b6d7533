"""``lexfilter install-meshlab-plugin``: builds the native plugins and installs them.

Run through the real command line (a subprocess). The builds reuse the
checkout's ``build/`` as cache (its layout: ``meshlab-headers/<host>`` and
``plugin-<host>``), so a built tree is only re-checked; the installs go to
temporary folders (``--plugin-dir``, ``--destdir``), never to the system's.
"""

import os
import subprocess
import sys

import pytest

from _clouds import write_ply
from test_meshlab_plugin import (CLOSED, LOAD_CLOUD, MARKER_CONDITION, OPEN,
                                 SELECT_MARKERS, closed_step, marked_torus, meshlab_host,
                                 meshlabserver, mlx_2020, read_mesh, run_pymeshlab)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CACHE = os.path.join(ROOT, "build")
PLUGIN = "libfilter_lexfilter.so"


def install(*args, env=None):
    return subprocess.run([sys.executable, "-m", "lexfilter", "install-meshlab-plugin", *args],
                          capture_output=True, text=True, timeout=1800, cwd=ROOT,
                          env={**os.environ, **(env or {})})


def require_headers(host):
    if not os.path.exists(os.path.join(CACHE, "meshlab-headers", host, ".complete")):
        pytest.skip(f"MeshLab {host}'s headers are not fetched (network): "
                    f"sh meshlab_plugin/fetch_headers.sh {host}")


def test_install_for_pymeshlab_builds_a_loadable_plugin(tmp_path):
    require_headers("2025.07")
    target = tmp_path / "plugins"
    proc = install("--host", "2025.07", "--cache-dir", CACHE, "--plugin-dir", target)
    assert proc.returncode == 0, proc.stderr
    installed = target / PLUGIN
    assert f"installed it for PyMeshLab 2025.7 (import lexfilter loads it): {installed}" \
        in proc.stdout
    built = os.path.join(CACHE, "plugin-2025.07", PLUGIN)
    assert installed.read_bytes() == open(built, "rb").read()
    assert not list(target.glob(".lexfilter-*"))  # no temporary copy left behind
    points, markers = marked_torus(600)
    out = run_pymeshlab(str(installed), LOAD_CLOUD, """
        listed = sorted(n for n in pm.filter_list() if 'lexicographic' in n)
        ms.apply_filter('compute_selection_by_condition_per_vertex', condselect=condition)
        m = ms.apply_filter(closed, seedsource='selection')
        out = dict(listed=listed, genus=m['genus'], watertight=m['is_watertight'])
        """, points=points.tolist(), condition=MARKER_CONDITION, closed=CLOSED)
    assert out == dict(listed=sorted([CLOSED, OPEN]), genus=1, watertight=True)


def test_install_for_debian_meshlab_under_destdir(tmp_path):
    require_headers("2020.09")
    root = tmp_path / "root"
    proc = install("--host", "2020.09", "--cache-dir", CACHE, "--destdir", root)
    assert proc.returncode == 0, proc.stderr
    installed = root / "usr/lib/x86_64-linux-gnu/meshlab/plugins" / PLUGIN
    assert f"installed it for Debian's meshlab and meshlabserver: {installed}" in proc.stdout
    assert [p.name for p in installed.parent.iterdir()] == [PLUGIN]
    # no RUNPATH into the build tree: the host has libmeshlab-common.so loaded
    dynamic = subprocess.run(["readelf", "-d", str(installed)], capture_output=True,
                             text=True, check=True).stdout
    assert "RUNPATH" not in dynamic and "RPATH" not in dynamic
    # the installed file runs in meshlabserver: selection, then ours -> the genus-1 torus
    binary = meshlab_host(tmp_path, str(installed))
    points, _ = marked_torus(600)
    write_ply(tmp_path / "cloud.ply", points, binary=True)
    (tmp_path / "s.mlx").write_text(mlx_2020([SELECT_MARKERS, closed_step(seedsource="selection")]))
    rc, log = meshlabserver(binary, "-i", "cloud.ply", "-o", "out.ply", "-s", "s.mlx",
                            cwd=tmp_path)
    assert rc == 0, log
    assert "topology: watertight, genus 1" in log
    _, faces = read_mesh(tmp_path / "out.ply")
    assert len(faces) > 0


def test_install_names_the_missing_build_tools(tmp_path):
    """Without cmake and a compiler on PATH: one line naming what to apt-get, nothing built."""
    empty = tmp_path / "bin"
    empty.mkdir()
    proc = install("--host", "2025.07", "--cache-dir", tmp_path / "cache",
                   "--plugin-dir", tmp_path / "plugins", env={"PATH": str(empty)})
    assert proc.returncode != 0 and proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "missing cmake, g++" in lines[0] and "apt-get install cmake g++" in lines[0]
    assert not (tmp_path / "plugins").exists()


def test_install_outside_a_source_checkout(tmp_path):
    proc = install("--source", tmp_path, "--cache-dir", tmp_path / "cache",
                   "--plugin-dir", tmp_path / "plugins")
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "is not a lexfilter source checkout" in lines[0], proc.stderr
    assert "meshlab_plugin/CMakeLists.txt" in lines[0]


def test_a_wheel_carries_the_plugin_sources(tmp_path):
    """``pip install .`` (not editable) ships the plugin's sources in
    lexfilter/_plugin_source, where install-meshlab-plugin finds them without --source;
    the copy configures with CMake as the checkout does."""
    lib = tmp_path / "lib"
    proc = subprocess.run([sys.executable, "setup.py", "-q", "build_py", "--build-lib", lib],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    found = subprocess.run(
        [sys.executable, "-c", "from lexfilter.meshlab._install import find_source_tree as f; "
                               "print(f())"],
        capture_output=True, text=True, cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(lib)})
    assert found.returncode == 0, found.stderr
    shipped = lib / "lexfilter" / "_plugin_source"
    assert found.stdout.strip() == str(shipped)
    for name in ("meshlab_plugin/CMakeLists.txt", "meshlab_plugin/filter_lexfilter.cpp",
                 "meshlab_plugin/fetch_headers.sh", "engine/src/selection.cpp",
                 "engine/include/lexfilter/closed.hpp", "plugin_manifest.json"):
        assert (shipped / name).is_file(), name
    require_headers("2025.07")
    configure = subprocess.run(
        ["cmake", "-S", shipped / "meshlab_plugin", "-B", tmp_path / "tree", "-DHOST=2025.07",
         f"-DMESHLAB_HEADERS_CACHE={os.path.join(CACHE, 'meshlab-headers')}",
         f"-DPython3_EXECUTABLE={sys.executable}"], capture_output=True, text=True, timeout=300)
    assert configure.returncode == 0, configure.stdout[-2000:] + configure.stderr[-2000:]
