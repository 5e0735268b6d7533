"""Batch semantics: broken files reported, resume, atomic outputs, no overwrite, crash isolation,
a killed batch leaves no partial output."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pymeshlab = pytest.importorskip("pymeshlab")

from lexfilter import FileFormatError  # noqa: E402
from lexfilter.batch import (Task, clean_stale_temps, discover_inputs, plan_outputs,  # noqa: E402
                             previous_outcome, run_batch)
from _clouds import sphere, write_ply  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def make_scans(folder, n_good=20, seed=0):
    folder.mkdir(exist_ok=True)
    rng = np.random.default_rng(seed)
    for i in range(n_good):
        write_ply(folder / f"scan{i:02d}.ply", sphere(int(rng.integers(1000, 1600)), sigma=0.01, seed=i))
    text = (folder / "scan00.ply").read_text()
    (folder / "broken_truncated.ply").write_text(text[: len(text) // 3])
    bad = sphere(500, sigma=0.01, seed=99)
    bad[17] = np.nan
    write_ply(folder / "broken_nans.ply", bad)
    (folder / "broken_two.xyz").write_text("0 0 0\n1 1 1\n")
    return folder


def cli(*args, **kw):
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "-m", "lexfilter", *map(str, args)], env=env,
                          capture_output=True, text=True, **kw)


@pytest.fixture(scope="module")
def batch_run(tmp_path_factory):
    """20 good scans + 3 broken ones, run once through the CLI with -j 2."""
    tmp = tmp_path_factory.mktemp("batch")
    scans = make_scans(tmp / "scans")
    out, report = tmp / "out", tmp / "report.json"
    p = cli("batch", scans, "-o", out, "--filter", "closed", "-j", "2", "--report", report)
    return p, scans, out, report


def test_batch_good_files_written_broken_ones_reported(batch_run):
    p, scans, out, report = batch_run
    assert p.returncode == 2, p.stderr              # partial failure
    rep = json.loads(report.read_text())
    by_name = {os.path.basename(f["input"]): f for f in rep["files"]}
    assert rep["counts"] == {"ok": 20, "failed": 3, "skipped": 0}
    assert rep["exit_code"] == 2
    for name in ("broken_truncated.ply", "broken_nans.ply", "broken_two.xyz"):
        assert by_name[name]["status"] == "failed"
        assert name in p.stdout                      # listed in the summary table
    # found from the header before loading (issue 21); was PyMeshLab's "Unexpected EOF"
    assert "fewer than declared: the file is truncated" in by_name["broken_truncated.ply"]["error"]
    assert "NaN" in by_name["broken_nans.ply"]["error"]
    assert "at least 4 points" in by_name["broken_two.xyz"]["error"]
    outputs = sorted(f for f in os.listdir(out) if not f.startswith("."))
    assert outputs == [f"scan{i:02d}.ply" for i in range(20)]
    for f in rep["files"]:
        if f["status"] == "ok":
            assert f["measures"]["is_watertight"] is True and f["seconds"] > 0
            ms = pymeshlab.MeshSet()
            ms.load_new_mesh(f["output"])
            assert ms.current_mesh().face_number() == f["measures"]["faces_number"]
    assert "20 ok, 3 failed, 0 skipped" in p.stdout
    assert "Traceback" not in p.stderr


def test_resume_does_no_work(batch_run, tmp_path):
    p, scans, out, report = batch_run
    before = {f: os.stat(out / f).st_mtime_ns for f in os.listdir(out) if f.endswith(".ply")}
    t0 = time.time()
    again = cli("batch", scans, "-o", out, "--filter", "closed", "-j", "2", "--resume",
                "--report", tmp_path / "r2.json")
    assert again.returncode == 2                    # the broken files still are broken
    rep = json.loads((tmp_path / "r2.json").read_text())
    assert rep["counts"] == {"ok": 0, "failed": 3, "skipped": 20}
    assert all(f["seconds"] == 0 for f in rep["files"])
    assert all("previous run" in f["detail"] for f in rep["files"] if f["status"] == "failed")
    after = {f: os.stat(out / f).st_mtime_ns for f in os.listdir(out) if f.endswith(".ply")}
    assert after == before
    assert time.time() - t0 < 15


def test_resume_redoes_a_changed_or_corrupted_output(tmp_path):
    scans = tmp_path / "s"
    scans.mkdir()
    write_ply(scans / "a.ply", sphere(800, sigma=0.01, seed=1))
    write_ply(scans / "b.ply", sphere(800, sigma=0.01, seed=2))
    out = tmp_path / "out"
    task = Task("closed")
    inputs = discover_inputs(scans)
    assert run_batch(inputs, out, task, jobs=0).counts["ok"] == 2
    with open(out / "a.ply", "ab") as fh:            # corrupt one output
        fh.write(b"junk")
    rep = run_batch(inputs, out, task, jobs=0, resume=True)   # not complete, yet not ours to replace
    assert [f.status for f in rep.files] == ["failed", "skipped"]
    assert "exists; pass --overwrite" in rep.files[0].error
    rep = run_batch(inputs, out, task, jobs=0, resume=True, overwrite=True)
    assert [f.status for f in rep.files] == ["ok", "skipped"]
    # other settings: not complete, and the existing output is not overwritten
    rep = run_batch(inputs, out, Task("closed", {"minpersistence": 3.0}), jobs=0, resume=True)
    assert [f.status for f in rep.files] == ["failed", "failed"]
    assert "exists; pass --overwrite" in rep.files[0].error and rep.exit_code == 3


def test_never_overwrites_outputs_or_inputs(tmp_path):
    write_ply(tmp_path / "a.ply", sphere(600, sigma=0.01, seed=3))
    original = (tmp_path / "a.ply").read_bytes()
    rep = run_batch([str(tmp_path / "a.ply")], tmp_path, Task("closed"), jobs=0, overwrite=True)
    assert rep.files[0].status == "failed" and "it is an input" in rep.files[0].error
    assert (tmp_path / "a.ply").read_bytes() == original
    out = tmp_path / "out"
    out.mkdir()
    (out / "a.ply").write_text("precious")
    rep = run_batch([str(tmp_path / "a.ply")], out, Task("closed"), jobs=0)
    assert "exists; pass --overwrite" in rep.files[0].error
    assert (out / "a.ply").read_text() == "precious"
    rep = run_batch([str(tmp_path / "a.ply")], out, Task("closed"), jobs=0, overwrite=True,
                    project=True)
    assert rep.files[0].status == "ok" and (out / "a.ply").read_text(errors="ignore") != "precious"
    assert os.path.isfile(out / "a.mlp")
    assert not [f for f in os.listdir(out) if ".tmp" in f]


def test_output_name_collisions_are_refused_up_front(tmp_path):
    with pytest.raises(FileFormatError, match="would both write"):
        plan_outputs(["x/a.ply", "y/a.obj"], str(tmp_path))
    with pytest.raises(FileFormatError, match="matches no mesh file"):
        discover_inputs(str(tmp_path / "*.ply"))


def _path_or_segfault(text):
    """Unpickled in a worker: segfault for crash*, else the plain path."""
    import multiprocessing
    if os.path.basename(text).startswith("crash") and multiprocessing.parent_process():
        os.kill(os.getpid(), signal.SIGSEGV)
    return text


class SegfaultPath(str):
    """A path that kills (SIGSEGV) the worker process it is sent to, like a native crash."""

    def __reduce__(self):
        return (_path_or_segfault, (str(self),))


def test_a_segfault_fails_only_its_file(tmp_path):
    """A worker killed by SIGSEGV fails exactly the file it held; the batch goes on."""
    scans = tmp_path / "s"
    scans.mkdir()
    for name in ("a.ply", "crash.ply", "c.ply"):
        write_ply(scans / name, sphere(700, sigma=0.01, seed=len(name)))
    inputs = [str(scans / "a.ply"), SegfaultPath(scans / "crash.ply"), str(scans / "c.ply")]
    rep = run_batch(inputs, tmp_path / "out", Task("closed"), jobs=1)
    assert [f.status for f in rep.files] == ["ok", "failed", "ok"]
    assert "SIGSEGV" in rep.files[1].error
    assert rep.exit_code == 2
    assert sorted(os.listdir(tmp_path / "out")) == [".lexfilter", "a.ply", "c.ply"]


def _children(pid):
    kids = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as fh:
                    if int(fh.read().rsplit(")", 1)[1].split()[1]) == pid:
                        kids.append(int(d))
            except (OSError, IndexError, ValueError):
                pass
    return kids


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc and PDEATHSIG")
def test_killing_a_batch_leaves_no_partial_output(tmp_path):
    scans = tmp_path / "s"
    scans.mkdir()
    write_ply(scans / "a_small.ply", sphere(800, sigma=0.01, seed=5))
    # big enough to be still running when killed (~2 s even on CGAL)
    write_ply(scans / "b_big.ply", sphere(150_000, sigma=0.01, seed=6))
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=ROOT)
    proc = subprocess.Popen([sys.executable, "-m", "lexfilter", "batch", str(scans), "-o",
                             str(out), "--filter", "closed", "-j", "1", "-q"], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 60
    while not (out / "a_small.ply").exists():       # the worker now works on b_big
        assert proc.poll() is None and time.time() < deadline
        time.sleep(0.05)
    time.sleep(0.3)
    workers = _children(proc.pid)
    assert workers and proc.poll() is None
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    for _ in range(100):                              # workers die with the batch
        if not any(os.path.exists(f"/proc/{w}") and "Z" not in open(f"/proc/{w}/stat").read()
                   .rsplit(")", 1)[1].split()[0] for w in workers if os.path.exists(f"/proc/{w}")):
            break
        time.sleep(0.05)
    else:
        pytest.fail("worker outlived the killed batch")
    names = os.listdir(out)
    assert "b_big.ply" not in names                   # no partial output under the real name
    assert [n for n in names if not n.startswith(".")] == ["a_small.ply"]
    assert previous_outcome(str(scans / "a_small.ply"), str(out / "a_small.ply"),
                            Task("closed").validate())[0] == "ok"
    # a temp file of a dead process (what a kill during saving leaves) goes on the next run;
    # one of a live process (another batch) stays
    (out / ".b_big.tmp-999999999.ply").write_text("partial")
    (out / f".x.tmp-{os.getpid()}.ply").write_text("someone else's")
    assert clean_stale_temps(str(out)) == [".b_big.tmp-999999999.ply"]
    rep = run_batch([str(scans / "a_small.ply")], out, Task("closed"), jobs=0, resume=True)
    assert rep.files[0].status == "skipped"
    assert not (out / ".b_big.tmp-999999999.ply").exists()


def test_worker_processes_share_the_cores(monkeypatch):
    import os

    from lexfilter.batch import _threads_split
    from lexfilter.core._kernels import thread_count

    monkeypatch.delenv("LEXFILTER_THREADS", raising=False)
    cores = thread_count()
    with _threads_split(2):
        assert os.environ["LEXFILTER_THREADS"] == str(max(1, cores // 2))
    assert "LEXFILTER_THREADS" not in os.environ
    monkeypatch.setenv("LEXFILTER_THREADS", "3")  # the user's choice wins
    with _threads_split(2):
        assert os.environ["LEXFILTER_THREADS"] == "3"
    assert os.environ["LEXFILTER_THREADS"] == "3"


def test_stale_save_folders_are_cleaned_too(tmp_path):
    """A save goes through ``.<stem>.tmp-<pid>.d/<name>`` (so the file is written under its
    own name); a killed save leaves that folder, which the next batch removes."""
    stale = tmp_path / ".k.tmp-999999999.d"
    stale.mkdir()
    (stale / "k.obj").write_text("partial")
    live = tmp_path / f".x.tmp-{os.getpid()}.d"
    live.mkdir()
    assert clean_stale_temps(str(tmp_path)) == [".k.tmp-999999999.d"]
    assert not stale.exists() and live.is_dir()
