"""Distributed batches on Dask: a worker killed mid-file, every file processed once, outputs
identical to a local -j 1 batch, the report names the retried file; resume; exactly-once commit."""

import json
import os
import signal
import threading
import time

import pytest

pymeshlab = pytest.importorskip("pymeshlab")
distributed = pytest.importorskip(
    "distributed", reason="dask.distributed not installed (pip install 'lexfilter[distributed]')")

from lexfilter.batch import Task, discover_inputs, run_batch  # noqa: E402
from lexfilter.distributed import _run_one  # noqa: E402
from _clouds import sphere, write_ply  # noqa: E402

BIG = 80_000  # the file whose worker is killed: wide enough a window on a loaded machine


@pytest.fixture(scope="module")
def scans(tmp_path_factory):
    d = tmp_path_factory.mktemp("dscans")
    write_ply(d / "a_big.ply", sphere(BIG, sigma=0.01, seed=0), binary=True)
    for i in range(5):
        write_ply(d / f"scan{i}.ply", sphere(1000 + 100 * i, sigma=0.01, seed=i + 1), binary=True)
    (d / "broken.ply").write_text("ply\nformat ascii 1.0\nelement vertex 9\n")
    return discover_inputs([str(d)])


@pytest.fixture(scope="module")
def reference(scans, tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    rep = run_batch(scans, str(out), Task("closed"), jobs=1, progress=False)
    assert rep.counts == {"ok": 6, "failed": 1, "skipped": 0}
    return out


@pytest.fixture(scope="module")
def cluster():
    import dask
    with dask.config.set({"distributed.scheduler.allowed-failures": 2,
                          "distributed.logging.distributed": "error"}):
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      dashboard_address=":0", silence_logs=40) as c:
            yield c


def _attempts_of(outdir, i):
    root = os.path.join(outdir, ".lexfilter")
    for d in os.listdir(root) if os.path.isdir(root) else ():
        f = os.path.join(root, d, f"{i}.attempts")
        if d.startswith("dask-") and os.path.isfile(f):
            with open(f) as fh:
                return [json.loads(x) for x in fh if x.strip()]
    return []


def test_worker_killed_mid_batch(scans, reference, cluster, tmp_path):
    out = tmp_path / "out"
    report = tmp_path / "report.json"
    client = distributed.Client(cluster)
    box = {}

    def run():
        box["rep"] = run_batch(scans, str(out), Task("closed"), scheduler=cluster.scheduler_address,
                               retries=2, progress=False, report=str(report))

    t = threading.Thread(target=run)
    t0 = time.monotonic()
    t.start()
    big = scans.index(next(s for s in scans if s.endswith("a_big.ply")))
    killed = None
    while t.is_alive() and time.monotonic() - t0 < 40:
        att = _attempts_of(str(out), big)
        if att:  # the big file is being processed: kill the worker holding it
            time.sleep(0.3)
            addr = att[0]["worker"]
            assert addr in client.scheduler_info()["workers"]
            pid = client.run(os.getpid, workers=[addr])[addr]
            assert pid == att[0]["pid"]
            assert not (out / "a_big.ply").exists(), "window missed: output already written"
            os.kill(pid, signal.SIGKILL)
            killed = addr
            break
        time.sleep(0.05)
    t.join(60)
    client.close()
    assert killed is not None, "the big file never started"
    rep = box["rep"]
    assert rep.counts == {"ok": 6, "failed": 1, "skipped": 0}
    assert [r["input"] for r in rep.retried] == [scans[big]]
    assert rep.retried[0]["attempts"] == 2 and rep.retried[0]["lost_workers"] == [killed]
    data = json.loads(report.read_text())
    assert data["retried"] == rep.retried and data["scheduler"] == cluster.scheduler_address
    assert [f["status"] for f in data["files"]] == [f.status for f in rep.files]
    # every output once, byte-identical to the local -j 1 batch; nothing else left behind
    assert sorted(os.listdir(out)) == sorted(os.listdir(reference))  # no temp file left
    for f in os.listdir(reference):
        if f.endswith(".ply"):
            assert (out / f).read_bytes() == (reference / f).read_bytes(), f
    assert sorted(os.listdir(out / ".lexfilter")) == sorted(os.listdir(reference / ".lexfilter"))
    # resume on the cluster: nothing to do, same report shape
    rep2 = run_batch(scans, str(out), Task("closed"), scheduler=cluster.scheduler_address,
                     resume=True, progress=False)
    assert rep2.counts == {"ok": 0, "failed": 1, "skipped": 6} and rep2.retried == []
    assert time.monotonic() - t0 < 60


def test_second_attempt_after_commit_does_not_rewrite(scans, tmp_path):
    """An attempt whose worker died after the rename: the rerun returns its result, no write."""
    small = next(s for s in scans if s.endswith("scan0.ply"))
    out = str(tmp_path / "scan0.ply")
    scratch = str(tmp_path / ".lexfilter" / "dask-test")
    kw = dict(key=Task("closed").validate(), project=False, overwrite=False, forbidden=())
    _, first, att1 = _run_one(0, (small, out, Task("closed")), kw, scratch)
    st = os.stat(out)
    time.sleep(0.01)
    _, again, att2 = _run_one(0, (small, out, Task("closed")), kw, scratch)
    assert first.status == again.status == "ok" and len(att1) == 1 and len(att2) == 2
    assert again.measures == first.measures
    assert os.stat(out).st_mtime_ns == st.st_mtime_ns and os.stat(out).st_ino == st.st_ino
    assert not [f for f in os.listdir(tmp_path) if ".tmp-" in f]


def test_cli_local_cluster(scans, reference, tmp_path):
    from lexfilter.cli import main
    out = tmp_path / "o"
    small = [s for s in scans if os.path.basename(s).startswith("scan")][:2]
    code = main(["batch", *small, "-o", str(out), "--filter", "closed", "--scheduler", "local:1",
                 "--report", str(tmp_path / "r.json"), "-q"])
    assert code == 0
    data = json.loads((tmp_path / "r.json").read_text())
    assert data["retried"] == [] and data["counts"]["ok"] == 2
    for s in small:
        name = os.path.basename(s)
        assert (out / name).read_bytes() == (reference / name).read_bytes()


def test_timeout_with_scheduler_is_a_usage_error(scans, tmp_path, capsys):
    from lexfilter.cli import main
    code = main(["batch", scans[0], "-o", str(tmp_path / "o"), "--filter", "closed",
                 "--scheduler", "local:1", "--timeout", "5"])
    assert code == 1 and "--timeout is not supported with --scheduler" in capsys.readouterr().err
