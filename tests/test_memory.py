"""Memory model and guard: estimates, limits, a too-large cloud refused in under a second with the
estimate in the message, the override, the command line and batch flags."""

import os
import subprocess
import sys
import time

import pytest

from lexfilter import MemoryBudgetError, Reconstructor, reconstruct_closed
from lexfilter._errors import InvalidInputError
from lexfilter._memory import (MODEL, available_memory_bytes, check_memory, estimate_peak_bytes,
                               format_size, memory_budget, parse_size)
from _clouds import sphere, write_ply  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.parametrize("backend", ["cgal", "qhull"])
def test_model_reproduces_its_measurements(backend):
    m = MODEL[backend]
    for n, per_point in m["measured"].items():
        fit = m["fixed"] + m["per_point"] * n
        assert fit == pytest.approx(per_point * n, rel=0.01)
        assert estimate_peak_bytes(n, backend) == int(MODEL["margin"] * fit + MODEL["cold_cache"])


def test_estimate_is_linear_and_auto_is_a_backend():
    e = [estimate_peak_bytes(n, "qhull") for n in (0, 10**6, 2 * 10**6)]
    assert e[0] < e[1] < e[2] and e[2] - e[1] == pytest.approx(e[1] - e[0], rel=1e-6)
    assert estimate_peak_bytes(10**6, "auto") in (estimate_peak_bytes(10**6, "cgal"),
                                                  estimate_peak_bytes(10**6, "qhull"))
    with pytest.raises(InvalidInputError, match="`backend`"):
        estimate_peak_bytes(10, "delaunator")
    with pytest.raises(InvalidInputError, match="n_points"):
        estimate_peak_bytes(-1)


@pytest.mark.parametrize("text,value", [("8G", 8 * 2**30), ("512M", 512 * 2**20), ("1.5GiB", 3 * 2**29),
                                        ("2GB", 2 * 10**9), ("1e9", 10**9), (4096, 4096)])
def test_parse_size(text, value):
    assert parse_size(text) == value


@pytest.mark.parametrize("bad", ["lots", "-1G", "0", "8 parsecs"])
def test_parse_size_errors(bad):
    with pytest.raises(InvalidInputError, match="memory size"):
        parse_size(bad)


def test_available_memory_is_known_on_linux():
    if not os.path.exists("/proc/meminfo"):
        pytest.skip("no /proc/meminfo")
    assert available_memory_bytes() > 0


def test_refused_in_under_a_second_with_the_estimate():
    pts = sphere(200_000)
    limit = 64 * 2**20
    est = estimate_peak_bytes(pts.shape[0], "qhull")
    assert est > limit
    rec = Reconstructor(pts, backend="qhull", max_memory=limit)
    t0 = time.perf_counter()
    with pytest.raises(MemoryBudgetError) as info:
        rec.tetrahedralization
    assert time.perf_counter() - t0 < 1.0
    msg = str(info.value)
    assert format_size(est) in msg and format_size(limit) in msg
    assert "200,000 points" in msg and "--ignore-memory-limit" in msg and "check_memory=False" in msg
    assert "delaunay" not in rec.timings  # nothing was triangulated


def test_default_limit_is_memavailable():
    with pytest.raises(MemoryBudgetError, match=r"\(MemAvailable\)"):
        check_memory(10**12, "cgal")


def test_process_setting_environment_and_override(monkeypatch):
    pts = sphere(2000)
    with memory_budget("1M"):  # what the filters and batch workers see
        t0 = time.perf_counter()
        with pytest.raises(MemoryBudgetError, match="limit 1.00 MiB"):
            reconstruct_closed(pts, inside=[[0, 0, 0]])
        assert time.perf_counter() - t0 < 1.0
        with memory_budget(check=False):
            assert reconstruct_closed(pts, inside=[[0, 0, 0]]).topology.watertight
        r = Reconstructor(pts, check_memory=False).closed(inside=[[0, 0, 0]])
        assert r.topology.watertight
    monkeypatch.setenv("LEXFILTER_MAX_MEMORY", "1M")
    with pytest.raises(MemoryBudgetError, match="LEXFILTER_MAX_MEMORY"):
        Reconstructor(pts).tetrahedralization
    monkeypatch.setenv("LEXFILTER_IGNORE_MEMORY_LIMIT", "1")
    assert Reconstructor(pts).tetrahedralization.tetrahedra.shape[0] > 0


def cli(*args):
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "lexfilter", *map(str, args)], env=env,
                          capture_output=True, text=True)


def test_cli_flags(tmp_path):
    pytest.importorskip("pymeshlab")
    scan = tmp_path / "s.ply"
    write_ply(scan, sphere(3000), binary=True)
    p = cli("closed", scan, "-o", tmp_path / "m.ply", "--max-memory", "2M")
    assert p.returncode == 3 and "estimated" in p.stderr and "--ignore-memory-limit" in p.stderr
    assert not (tmp_path / "m.ply").exists()
    p = cli("closed", scan, "-o", tmp_path / "m.ply", "--max-memory", "2M",
            "--ignore-memory-limit")
    assert p.returncode == 0, p.stderr
    p = cli("closed", scan, "-o", tmp_path / "x.ply", "--max-memory", "lots")
    assert p.returncode == 1 and "--max-memory" in p.stderr


def test_batch_fails_only_the_file_that_does_not_fit(tmp_path):
    pytest.importorskip("pymeshlab")
    from lexfilter.batch import Task, run_batch
    d = tmp_path / "in"
    d.mkdir()
    write_ply(d / "big.ply", sphere(200_000), binary=True)
    write_ply(d / "small.ply", sphere(1000, seed=1), binary=True)
    # an explicit limit bounds the whole worker: ~210-250 MiB held (interpreter, PyMeshLab,
    # the cloud) plus the estimate; the two files' totals are ~390 MB apart
    limit = 250 * 2**20 + (estimate_peak_bytes(1000) + estimate_peak_bytes(200_000)) // 2
    rep = run_batch([str(d / "big.ply"), str(d / "small.ply")], str(tmp_path / "o"),
                    Task("closed"), jobs=1, progress=False, max_memory=limit)
    big, small = rep.files
    assert (big.status, small.status) == ("failed", "ok")
    assert "MemoryBudget" not in big.error and "estimated" in big.error and big.seconds < 5
