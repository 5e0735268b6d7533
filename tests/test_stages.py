"""Reconstructor stages across threads: prefetch beside the seeds, kernel warm-up during Delaunay."""

import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from lexfilter.reconstruction import _warmup
from lexfilter.reconstruction._reconstructor import Reconstructor

from _clouds import sphere

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def ball():
    return sphere(6000, seed=3)


def test_prefetched_result_equals_the_single_thread_one(ball, monkeypatch):
    monkeypatch.setenv("LEXFILTER_THREADS", "2")
    two = Reconstructor(ball, backend="qhull", reuse=False).closed()
    monkeypatch.setenv("LEXFILTER_THREADS", "1")
    one = Reconstructor(ball, backend="qhull", reuse=False).closed()
    assert two.seeds.source == one.seeds.source == "labelling"  # seeds="auto" (issue 19)
    np.testing.assert_array_equal(two.faces, one.faces)
    np.testing.assert_array_equal(two.tet_labels, one.tet_labels)
    assert two.topology.watertight and two.topology.genus == 0


def test_open_patch_with_the_order_prefetched_equals_the_single_thread_one(ball, monkeypatch):
    ring = np.flatnonzero(np.abs(ball[:, 2]) < 0.02)
    ring = ring[np.argsort(np.arctan2(ball[ring, 1], ball[ring, 0]))][::6]
    boundary = np.r_[ring, ring[:1]]
    out = {}
    for threads in ("2", "1"):
        monkeypatch.setenv("LEXFILTER_THREADS", threads)
        rec = Reconstructor(ball, backend="qhull", reuse=False)
        out[threads] = rec.open(boundary)
        # the engine computes the order beside the routing when it has 2 threads
        assert "order" in out[threads].info.timings
        assert out[threads].info.timings["boundary"] >= 0
    np.testing.assert_array_equal(out["2"].faces, out["1"].faces)
    assert out["2"].routed_segments == out["1"].routed_segments
    assert out["2"].topology.boundary_loops == 1


def test_each_stage_computed_once_and_progress_calls_never_overlap(ball, monkeypatch):
    monkeypatch.setenv("LEXFILTER_THREADS", "2")
    started, busy, overlaps = [], threading.Lock(), []

    def progress(stage, seconds):
        if not busy.acquire(blocking=False):
            overlaps.append(stage)
            return
        try:
            if seconds is None:
                started.append(stage)
            time.sleep(0.002)  # widen the window a second caller would hit
        finally:
            busy.release()

    for reuse in (False, True):
        started.clear()
        rec = Reconstructor(ball, backend="qhull", progress=progress, reuse=reuse)
        r = rec.closed(seeds="persistence")  # all of the engine's kept stages
        assert len(started) == len(set(started)), started
        # the engine's kept stages report through the same callback
        assert {"delaunay", "orientation", "dual_graph", "order", "filtration_values",
                "voids_16"} <= set(started)
        assert ("forest" in started) == reuse
        assert set(started) == set(rec.timings)
        rec.closed(seeds="persistence")  # everything cached: nothing starts again
        assert len(started) == len(set(started))
        assert r.info.seconds > 0
        assert r.measures()["total_seconds"] == r.info.seconds
    assert overlaps == []


def test_an_error_in_the_progress_callback_stops_the_engine(ball):
    """The engine calls progress between its stages; a callback that raises ends the
    call with that error, and the Reconstructor stays usable."""
    def progress(stage, seconds):
        if stage == "order" and seconds is None:
            raise RuntimeError("stopped by the user")

    rec = Reconstructor(ball, backend="qhull", reuse=False, progress=progress)
    with pytest.raises(RuntimeError, match="stopped by the user"):
        rec.closed()
    rec.progress = None
    assert rec.closed().topology.watertight


def test_a_reconstructor_survives_pickling_with_its_stages(ball):
    import pickle

    rec = Reconstructor(ball, backend="qhull")
    first = rec.closed()
    again = pickle.loads(pickle.dumps(rec))
    assert set(again.timings) == set(rec.timings)  # the kept stages came along
    second = again.closed()
    np.testing.assert_array_equal(second.faces, first.faces)
    np.testing.assert_array_equal(second.tet_labels, first.tet_labels)
    # the triangulation came along; the engine's own stages (order, voids) are redone
    assert not {"delaunay", "orientation"} & set(second.info.timings)


def test_no_prefetch_thread_with_one_thread(ball, monkeypatch):
    monkeypatch.setenv("LEXFILTER_THREADS", "1")
    rec = Reconstructor(ball, backend="qhull")
    assert rec.prefetch(["order"]) is None
    assert "order" not in rec.timings


def test_warm_up_starts_only_when_it_can_hide_behind_delaunay(monkeypatch):
    monkeypatch.setattr(_warmup, "_done", set())
    monkeypatch.setenv("LEXFILTER_THREADS", "1")
    assert _warmup.start_warm_up("closed", 10 ** 6) is None  # no second core to use
    monkeypatch.setenv("LEXFILTER_THREADS", "2")
    assert _warmup.start_warm_up("closed", _warmup.WARM_UP_MIN_POINTS - 1) is None
    assert _warmup.start_warm_up("nonsense", 10 ** 6) is None
    th = _warmup.start_warm_up("closed", 10 ** 6)
    assert th is not None
    th.join()
    assert _warmup.start_warm_up("closed", 10 ** 6) is None  # once per process


_SIGNATURES = r"""
import json, sys, types
import numba, numpy as np
import lexfilter
from lexfilter.reconstruction import _warmup

def dispatchers():
    out = {}
    for name, mod in list(sys.modules.items()):
        if name.startswith("lexfilter") and isinstance(mod, types.ModuleType):
            for attr, obj in vars(mod).items():
                if isinstance(obj, numba.core.registry.CPUDispatcher):
                    out[f"{name}.{attr}"] = len(obj.signatures)
    return out

kind, backend, reuse = sys.argv[1], sys.argv[2], sys.argv[3] == "reuse"
_warmup.start_warm_up(kind, 10 ** 6, reuse=reuse).join()
before = dispatchers()
rng = np.random.default_rng(0)
p = rng.normal(size=(3000, 3))
p /= np.linalg.norm(p, axis=1, keepdims=True)
if kind == "closed" and reuse:
    lexfilter.Reconstructor(p, backend=backend).closed()
elif kind == "closed":
    lexfilter.reconstruct_closed(p, backend=backend)
else:
    ring = np.flatnonzero(np.abs(p[:, 2]) < 0.03)
    ring = ring[np.argsort(np.arctan2(p[ring, 1], p[ring, 0]))][::5]
    r = lexfilter.reconstruct_open(p, boundary=np.r_[ring, ring[:1]], backend=backend)
    assert r.routed_segments  # the routing kernels ran too
after = dispatchers()
print(json.dumps({k: after[k] - before.get(k, 0) for k in after if after[k] != before.get(k, 0)}))
"""


@pytest.mark.parametrize("kind,reuse", [("closed", "once"), ("closed", "reuse"),
                                        ("open", "once")])
@pytest.mark.parametrize("backend", ["qhull", "cgal"])
def test_warm_up_loads_every_kernel_the_pipeline_needs(kind, reuse, backend):
    from lexfilter.geometry._delaunay import _cgal_built

    if backend == "cgal" and not _cgal_built():
        pytest.skip("CGAL extension not built")
    env = dict(os.environ, LEXFILTER_THREADS="2", PYTHONPATH=REPO)
    out = subprocess.run([sys.executable, "-c", _SIGNATURES, kind, backend, reuse], env=env,
                         capture_output=True, text=True, timeout=300, check=True)
    # a kernel typed differently on the real cloud would show up here
    assert json.loads(out.stdout.strip().splitlines()[-1]) == {}
