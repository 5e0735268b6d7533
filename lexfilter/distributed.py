"""Batches on a Dask distributed cluster, with the semantics of local batches.

:func:`lexfilter.batch.run_batch` (``scheduler=``) and ``lexfilter batch
--scheduler ADDRESS|local:N`` hand the files to :func:`run_on_dask`: one Dask
task per file, each running the very :func:`lexfilter.batch.process_file`
of local batches, so outputs, records (``--resume``), errors and the JSON
report are the same. What the cluster adds:

- **Lost workers.** A worker that dies (segfault, OOM kill, lost machine)
  loses its file; the scheduler reruns it elsewhere, at most ``retries``
  times (``distributed.scheduler.allowed-failures``, which we set for a
  ``local:N`` cluster; an external scheduler keeps its own setting, default
  3). A file that kills more workers fails alone with a crash message, like
  a crash in a local worker. Task exceptions (an unreachable shared folder)
  are retried with Dask's ``retries=``.
- **Exactly one write per output.** Every attempt writes its own temp file
  (``.<name>.tmp-<pid><ext>``); before renaming it onto the output it must
  create the claim ``<outdir>/.lexfilter/dask-<batch>/<i>.done`` with
  ``O_EXCL``. An attempt that finds the claim taken (an earlier attempt got
  to the rename, then its worker died before reporting) discards its temp
  file and returns the winner's result; an attempt that finds a claim whose
  output is complete does no work at all. Each attempt appends a line
  (host, pid, worker) to ``<i>.attempts``: the report lists in
  ``"retried"`` every file that needed more than one attempt, and temp
  files of lost attempts are removed at the end.
- **Memory.** Each worker also respects its own Dask ``memory_limit``: the
  memory guard's limit is the smallest of ``max_memory``, the worker's limit
  minus what it holds, and ``MemAvailable``.
- **No per-file timeout** yet on Dask (``timeout`` raises): use the
  cluster's own limits (worker ``memory_limit``, job walltime).

Assumption: **a shared filesystem.** Workers open inputs and write outputs
and records by path (absolute paths of the submitting machine), so the
input and output folders must be mounted at the same paths on every worker
(NFS, Lustre, CephFS, SMB ...) with atomic ``rename`` and ``O_EXCL`` create
in one folder (true of NFSv3+). lexfilter and its dependencies must be
installed on every worker. See docs/memory.md ("Distributed batches").
"""

import contextlib
import dataclasses
import json
import os
import socket
import time
import uuid

__all__ = ["run_on_dask", "connect"]

_HINT = ("distributed batches need Dask: pip install 'lexfilter[distributed]' "
         "(or pip install 'dask[distributed]')")


def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        from ._errors import BackendUnavailableError
        raise BackendUnavailableError(f"{_HINT} ({exc})") from None
    return distributed


@contextlib.contextmanager
def connect(scheduler, *, retries=2):
    """A Dask Client for `scheduler`: an address, ``"local:N"`` or a Client (kept open).

    ``local:N`` starts a LocalCluster of N single-threaded worker processes
    (with nannies, so a killed worker is replaced) and closes it afterwards.
    """
    distributed = _import_distributed()
    if isinstance(scheduler, distributed.Client):
        yield scheduler
        return
    s = str(scheduler)
    if s.startswith("local:") or s == "local":
        from ._errors import InvalidInputError
        try:
            n = int(s.split(":", 1)[1]) if ":" in s else (os.cpu_count() or 1)
        except ValueError:
            n = 0
        if n < 1:
            raise InvalidInputError(f"scheduler {s!r}: write local:N with N >= 1 workers")
        import dask
        with dask.config.set({"distributed.scheduler.allowed-failures": int(retries),
                              "distributed.worker.daemon": False,
                              "distributed.logging.distributed": "error"}):
            with distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                          dashboard_address=":0",
                                          silence_logs=40) as cluster, \
                    distributed.Client(cluster) as client:
                yield client
        return
    with distributed.Client(s, timeout="30s") as client:
        yield client


# ----------------------------------------------------------------------------- on the worker

def _claim_path(scratch, i):
    return os.path.join(scratch, f"{i}.done")


def _write_claim(path, result):
    """Create the claim with O_EXCL; False when it already exists."""
    try:
        fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
    except FileExistsError:
        return False
    from .batch import _jsonable
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        json.dump(_jsonable(result.as_dict()), fh)
        fh.flush()
        os.fsync(fh.fileno())
    return True


def _read_claim(path):
    from .batch import FileResult
    for _ in range(50):  # the writer may be between create and write
        try:
            with open(path, encoding="utf-8") as fh:
                return FileResult(**json.load(fh))
        except FileNotFoundError:
            return None
        except ValueError:
            time.sleep(0.05)
    return None


def _worker_budget(max_memory):
    """The memory limit on this Dask worker: user limit, worker room, MemAvailable."""
    from ._memory import available_memory_bytes, parse_size
    limits = []
    if max_memory is not None:
        limits.append((parse_size(max_memory), "max_memory"))
    with contextlib.suppress(Exception):
        from distributed import get_worker
        w = get_worker()
        lim = getattr(getattr(w, "memory_manager", None), "memory_limit", None) or \
            getattr(w, "memory_limit", None)
        if lim:
            import psutil
            room = int(0.95 * lim) - psutil.Process().memory_info().rss
            limits.append((max(room, 0), f"Dask worker memory_limit {lim / 2**30:.1f} GiB "
                                         f"minus what the worker holds"))
    avail = available_memory_bytes()
    if avail is not None:
        limits.append((avail, "MemAvailable"))
    return min(limits) if limits else (None, None)


def _run_one(i, args, kwargs, scratch):
    """One attempt at file `i` on a Dask worker; returns (i, FileResult, attempts)."""
    from ._memory import memory_budget
    from .batch import FileResult, previous_outcome, process_file

    os.makedirs(scratch, exist_ok=True)
    worker = ""
    with contextlib.suppress(Exception):
        from distributed import get_worker
        worker = get_worker().address
    with open(os.path.join(scratch, f"{i}.attempts"), "a", encoding="utf-8") as fh:
        fh.write(json.dumps({"host": socket.gethostname(), "pid": os.getpid(),
                             "worker": worker, "time": time.time()}) + "\n")
    claim = _claim_path(scratch, i)
    inp, out, task = args
    prev = _read_claim(claim)
    if prev is not None:
        done = prev.status != "ok" or \
            previous_outcome(inp, out, kwargs.get("key"))[0] == "ok"
        if done:  # an earlier attempt committed, then its worker was lost
            if prev.status == "ok" and kwargs.get("project") and prev.project is None:
                from .io._project import write_project
                prev.project = write_project(
                    os.path.splitext(os.path.abspath(out))[0] + ".mlp",
                    [(os.path.basename(inp), os.path.abspath(inp)),
                     (os.path.basename(out), os.path.abspath(out))])
            return i, prev, _attempts(scratch, i)
        # claimed but never renamed: the committer died in between; take over
        with contextlib.suppress(FileNotFoundError):
            os.remove(claim)
    kw = dict(kwargs)
    user_limit = kw.pop("max_memory", None)
    check = kw.pop("check_memory", None)
    limit, source = _worker_budget(user_limit)
    with memory_budget(limit, check=check, source=source or "max_memory"):
        res = process_file(*args, commit=lambda r: _write_claim(
            claim, dataclasses.replace(r, status="ok")), **kw)
    if res.status == "ok" and res.detail == "superseded":
        won = _read_claim(claim)
        res = won if won is not None else res
    elif res.status == "failed":
        # the outcome of this file, so that a rerun does not redo it
        if not _write_claim(claim, res):
            res = _read_claim(claim) or res
    return i, res, _attempts(scratch, i)


def _attempts(scratch, i):
    try:
        with open(os.path.join(scratch, f"{i}.attempts"), encoding="utf-8") as fh:
            return [json.loads(line) for line in fh if line.strip()]
    except (OSError, ValueError):
        return []


# ----------------------------------------------------------------------------- on the client

def _lost_message(exc):
    return (f"lost its Dask worker on every attempt ({type(exc).__name__}: "
            f"{' '.join(str(exc).split())[:300]}); the file probably crashes or exhausts the "
            f"memory of a worker")


def _remove_lost_temps(scratch, i, output):
    """Temp files of the attempts at file `i` whose worker is gone (this host only)."""
    from .batch import _pid_alive
    host = socket.gethostname()
    d, name = os.path.split(os.path.abspath(output))
    stem, ext = os.path.splitext(name)
    for a in _attempts(scratch, i):
        if a.get("host") == host and not _pid_alive(int(a.get("pid", 0))):
            with contextlib.suppress(OSError):
                os.remove(os.path.join(d, f".{stem}.tmp-{a['pid']}{ext}"))


def run_on_dask(todo, kwargs_of, results, on_done, *, scheduler, outdir, retries=2,
                timeout=None, info=None):
    """Process the files `todo` (indices) on Dask; fill `results` in place.

    The dispatcher behind :func:`lexfilter.batch.run_batch` with
    ``scheduler=``: `kwargs_of(i)` gives the arguments of
    :func:`~lexfilter.batch.process_file` for file ``i``; `on_done(result)`
    is called once per file. `info` (a dict) receives ``scheduler`` (its
    address) and ``retried``: one entry per file that needed more than one
    attempt (input, attempts, the workers that were lost).
    """
    if timeout:
        from ._errors import InvalidInputError
        raise InvalidInputError("a per-file timeout is not supported with a Dask scheduler yet; "
                                "drop --timeout (or run without --scheduler)")
    distributed = _import_distributed()
    info = {} if info is None else info
    batch_id = f"{time.strftime('%Y%m%dT%H%M%S')}-{uuid.uuid4().hex[:8]}"
    scratch = os.path.join(os.path.abspath(outdir), ".lexfilter", f"dask-{batch_id}")
    os.makedirs(scratch, exist_ok=True)
    retried = []
    with connect(scheduler, retries=retries) as client:
        info["scheduler"] = getattr(client.scheduler, "address", None) or str(scheduler)
        futures, index_of = [], {}
        for i in todo:
            args, kw = kwargs_of(i)
            args = (os.path.abspath(args[0]), os.path.abspath(args[1]), args[2])
            f = client.submit(_run_one, i, args, kw, scratch, retries=retries, pure=False,
                              key=f"lexfilter-{os.path.basename(args[0])}-{i}-{batch_id}")
            futures.append(f)
            index_of[f.key] = i
        pending = set(futures)
        try:
            while pending:
                done, pending = distributed.wait(pending, return_when="FIRST_COMPLETED")
                for f in done:
                    i = index_of[f.key]
                    try:
                        _, res, attempts = f.result()
                    except Exception as exc:  # KilledWorker, or the task kept raising
                        res = results[i]
                        res.status, res.error = "failed", _lost_message(exc)
                        attempts = _attempts(scratch, i)
                        claimed = _read_claim(_claim_path(scratch, i))
                        if claimed is not None and claimed.status == "ok":
                            res = claimed  # committed before its worker was lost
                    results[i] = res
                    if len(attempts) > 1:
                        retried.append({"input": res.input, "attempts": len(attempts),
                                        "lost_workers": [a.get("worker") for a in attempts[:-1]]})
                    _remove_lost_temps(scratch, i, res.output)
                    on_done(res)
        except KeyboardInterrupt:
            client.cancel(list(pending))
            raise
        finally:
            info["retried"] = sorted(retried, key=lambda r: r["input"])
            if not pending:
                import shutil
                shutil.rmtree(scratch, ignore_errors=True)
    return results
