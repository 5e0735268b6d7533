"""Reconstructor stages across threads: prefetch beside the seeds, kernel warm-up during Delaunay."""

import threading
import time

import numpy as np
import pytest

from lexfilter.reconstruction._reconstructor import Reconstructor

from _clouds import sphere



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
