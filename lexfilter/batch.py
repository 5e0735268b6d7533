"""Run a filter (ours, or a ``.mlx`` script) over many scans, the way unattended batches need.

Semantics
---------
- **Isolation.** Files are processed by worker processes (``spawn``), one
  file at a time per worker; a worker that dies (segfault in native code,
  out-of-memory kill, ``--timeout``) fails exactly the file it was holding
  and is replaced. ``jobs=0`` runs in this process (no isolation; debugging).
- **Atomic outputs.** A result is saved to ``.<name>.tmp-<pid><ext>`` in the
  output folder (PyMeshLab picks the format from the extension) and renamed
  onto ``<name><ext>`` with :func:`os.replace`; a killed batch leaves at
  most such a temp file, which the next batch on that folder removes
  (when its pid is no longer alive). Workers die with the batch
  (``PR_SET_PDEATHSIG`` on Linux).
- **Never overwrite** an input (any input of the batch), nor an existing
  output unless ``overwrite=True``.
- **Complete** (what ``resume`` skips): the output exists *and* its record
  ``<outdir>/.lexfilter/<output name>.json`` says ``ok`` for the same input
  (size and mtime), the same filter settings and an output whose SHA-256 is
  the recorded one. The record is written before the rename, so an output
  that was renamed is always recorded and a record whose output never
  appeared does not match. A file whose record says ``failed`` with the same
  input and settings is not retried by ``resume`` (it is reported as failed
  again, without work) unless ``retry_failed=True``.
- **Distributed.** ``scheduler="tcp://host:8786"`` or ``"local:N"`` runs the
  same :func:`process_file` on a Dask cluster instead of the local pool
  (:mod:`lexfilter.distributed`; shared filesystem assumed, docs/memory.md).
- **Memory guard.** ``max_memory`` / ``check_memory`` set the budget of every
  reconstruction of the batch (:mod:`lexfilter._memory`); a file whose
  estimate does not fit fails at once with :class:`MemoryBudgetError`.
"""

import collections
import contextlib
import dataclasses
import glob
import hashlib
import json
import os
import re
import shutil
import signal
import sys
import time
import traceback
import warnings

from ._errors import FileFormatError, FilterScriptError, LexfilterError

__all__ = ["Task", "FileResult", "BatchReport", "MESH_EXTENSIONS", "FACE_FORMATS",
           "POINT_FORMATS", "check_output_format", "discover_inputs",
           "plan_outputs", "process_file", "run_batch", "write_report", "clean_stale_temps",
           "check_report_path"]

#: Extensions taken from a folder (PyMeshLab loads more; name files explicitly or by glob).
MESH_EXTENSIONS = ("ply", "obj", "off", "stl", "xyz", "pts", "ptx", "e57", "asc", "3ds", "dae",
                   "gts", "tri", "vmi", "wrl", "x3d", "x3dv", "ctm", "apts", "nxs", "nxz", "npy")

#: Output formats PyMeshLab writes with the faces (each checked by a save and a reload,
#: dxf by its 3DFACE records: PyMeshLab cannot read it back).
FACE_FORMATS = ("ply", "obj", "off", "stl", "wrl", "x3d", "dae", "3ds", "ctm", "3mf", "dxf")
#: Output formats PyMeshLab writes with the points only: fine for a script that keeps a
#: cloud, never for our reconstructions.
POINT_FORMATS = ("xyz", "e57")

RECORD_DIR = ".lexfilter"
_TEMP_RE = re.compile(r"^\..+\.tmp-(\d+)(\.[^.]+)?$")
_RECORD_TEMP_RE = re.compile(r"^.+\.json\.tmp(\d+)$")


# ----------------------------------------------------------------------------- jobs

@dataclasses.dataclass(frozen=True)
class Task:
    """What to do with each file.

    Attributes
    ----------
    kind : {"closed", "open", "script"}
    params : dict
        Parameters of our filter (manifest names, not yet coerced); for
        ``"script"`` unused.
    script : str or None
        Path of the ``.mlx`` for ``kind="script"``.
    boundary_mesh : str or None
        ``kind="open"``: a mesh file whose edges are the boundary polyline;
        loaded as a second layer (``boundarysource="edgelayer"``).
    """

    kind: str
    params: dict = dataclasses.field(default_factory=dict)
    script: "str | None" = None
    boundary_mesh: "str | None" = None

    def python_name(self):
        return f"generate_surface_reconstruction_lexicographic_{self.kind}"

    def validate(self):
        """Check parameters or script before any file is touched; return a settings key."""
        if self.kind == "script":
            from .io._mlx import validate_filter_script
            validate_filter_script(self.script)
            with open(self.script, "rb") as fh:
                digest = hashlib.sha256(fh.read()).hexdigest()
            return f"script:{digest}"
        if self.kind not in ("closed", "open"):
            raise FilterScriptError(f"unknown filter {self.kind!r}; use closed, open or a .mlx")
        from .meshlab._manifest import coerce_parameters, filter_spec
        params = coerce_parameters(filter_spec(self.python_name()), self.params)
        return f"{self.kind}:" + json.dumps(params, sort_keys=True, default=str)

    def describe(self):
        return self.script if self.kind == "script" else self.kind


@dataclasses.dataclass
class FileResult:
    """One file of a batch (a row of the report)."""

    input: str
    output: str
    status: str = "pending"          # ok | failed | skipped
    error: "str | None" = None
    seconds: float = 0.0
    measures: dict = dataclasses.field(default_factory=dict)
    warnings: list = dataclasses.field(default_factory=list)
    project: "str | None" = None
    detail: "str | None" = None      # traceback of unexpected errors, or why skipped

    def as_dict(self):
        return dataclasses.asdict(self)


@dataclasses.dataclass
class BatchReport:
    """All rows and the counts; ``exit_code`` is the command line's."""

    files: list
    seconds: float
    task: str
    scheduler: "str | None" = None   # Dask scheduler of a distributed batch
    retried: "list | None" = None    # distributed: files rerun after a lost worker

    @property
    def counts(self):
        c = collections.Counter(f.status for f in self.files)
        return {k: c.get(k, 0) for k in ("ok", "failed", "skipped")}

    @property
    def exit_code(self):
        """0 nothing failed, 2 some failed, 3 every attempted file failed."""
        c = self.counts
        if c["failed"] == 0:
            return 0
        return 3 if c["ok"] == 0 and c["skipped"] == 0 else 2

    def as_dict(self):
        d = {"lexfilter_report": 1, "task": self.task, "seconds": self.seconds,
             "counts": self.counts, "exit_code": self.exit_code,
             "files": [f.as_dict() for f in self.files]}
        if self.scheduler is not None:
            d.update(scheduler=self.scheduler, retried=list(self.retried or []))
        return d


def _jsonable(x):
    import numpy as np
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and x != x:
        return None
    if x is None or isinstance(x, (bool, int, float, str)):
        return x
    return str(x)


def _atomic_json(path, data):
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(_jsonable(data), fh, indent=1, sort_keys=False)
            fh.write("\n")
        os.replace(tmp, path)
    except OSError as exc:  # e.g. a full disk: leave no partial temp file behind
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise FileFormatError(f"cannot write {os.fspath(path)!r}: {exc.strerror}") from None


def _is_report(path):
    """True when `path` holds a JSON report written by lexfilter (safe to replace)."""
    from .io._xml import read_bounded
    try:
        data = json.loads(read_bounded(path, what="report", limit=256 << 20))
    except (LexfilterError, ValueError):
        return False
    return isinstance(data, dict) and "lexfilter_report" in data


def check_report_path(report, inputs, outputs, *, project=False):
    """Refuse a report path that would replace an input, an output or any other file.

    An existing file is replaced only when it is an earlier lexfilter report.
    Raises FileFormatError before any file is processed.
    """
    real = os.path.realpath(report)
    mine = {os.path.realpath(f): "an input" for f in inputs}
    for o in outputs:
        mine[os.path.realpath(o)] = "an output"
        if project:
            mine[os.path.realpath(os.path.splitext(o)[0] + ".mlp")] = "a project file"
    if real in mine:
        raise FileFormatError(f"--report {os.fspath(report)!r} is {mine[real]} of this batch; "
                              f"refusing to replace it with the report")
    if os.path.lexists(report) and not _is_report(report):
        mesh = os.path.splitext(os.fspath(report))[1].lstrip(".").lower() in MESH_EXTENSIONS
        raise FileFormatError(f"--report {os.fspath(report)!r} exists and is not a lexfilter "
                              f"report; refusing to replace it (remove it or name another file"
                              + ("; a shell glob right after --report?" if mesh else "") + ")")


def write_report(report, path):
    """The JSON report (atomically)."""
    _atomic_json(os.fspath(path), report.as_dict())


# ----------------------------------------------------------------------------- inputs/outputs

def discover_inputs(specs):
    """Files named by `specs`: files, folders (mesh extensions, not recursive) or globs.

    Raises FileFormatError when a spec matches nothing. Order: sorted per
    spec, duplicates removed.
    """
    out, seen = [], set()
    for spec in ([specs] if isinstance(specs, (str, os.PathLike)) else specs):
        spec = os.fspath(spec)
        if os.path.isdir(spec):
            found = sorted(os.path.join(spec, f) for f in os.listdir(spec)
                           if not f.startswith(".") and os.path.isfile(os.path.join(spec, f))
                           and f.rsplit(".", 1)[-1].lower() in MESH_EXTENSIONS and "." in f)
        elif os.path.isfile(spec):
            found = [spec]
        elif glob.has_magic(spec):
            found = sorted(f for f in glob.glob(spec, recursive=True) if os.path.isfile(f))
        else:
            raise FileFormatError(f"input {spec!r} does not exist")
        if not found:
            raise FileFormatError(f"input {spec!r} matches no mesh file "
                                  f"(extensions: {', '.join(MESH_EXTENSIONS)})")
        for f in found:
            key = os.path.realpath(f)
            if key not in seen:
                seen.add(key)
                out.append(f)
    return out


def plan_outputs(inputs, outdir, *, ext="ply", suffix=""):
    """Output path of every input: ``<outdir>/<stem><suffix>.<ext>``.

    Raises FileFormatError when two inputs would write the same output, or when
    `suffix` or `ext` holds a path separator (the output would leave `outdir`).
    """
    ext = ext.lstrip(".")
    for what, value in (("--suffix", suffix), ("--ext", ext)):
        bad = [c for c in (os.sep, os.altsep, "\0") if c and c in value]
        if bad:
            raise FileFormatError(f"{what} {value!r} holds {bad[0]!r}: output names must stay "
                                  f"inside the output folder")
    if not ext:
        raise FileFormatError(f"--ext {ext!r} is not a file extension; give e.g. ply, obj, off")
    outs, taken = [], {}
    for f in inputs:
        stem = os.path.splitext(os.path.basename(f))[0]
        o = os.path.join(outdir, f"{stem}{suffix}.{ext}")
        if o in taken:
            raise FileFormatError(f"inputs {taken[o]!r} and {f!r} would both write {o!r}; "
                                  f"rename one or batch them separately")
        taken[o] = f
        outs.append(o)
    return outs


def check_output_format(output, kind, *, project=False):
    """Refuse, before any work, an output format that PyMeshLab cannot write or that
    would lose the faces of a reconstruction (`kind` ``"closed"`` / ``"open"``).

    Raises FileFormatError naming the extension and the formats that work.
    """
    ext = os.path.splitext(os.fspath(output))[1].lower().lstrip(".")
    faces = ", ".join(FACE_FORMATS)
    if kind in ("closed", "open") and ext in POINT_FORMATS:
        raise FileFormatError(
            f"output {os.fspath(output)!r}: .{ext} holds points only, the faces of the {kind} "
            f"reconstruction would be lost; use one of {faces}")
    if ext not in FACE_FORMATS + POINT_FORMATS:
        raise FileFormatError(
            f"output {os.fspath(output)!r}: "
            + (f"unknown output format '.{ext}'" if ext else "no extension to choose a format")
            + f"; use one of {faces}" + ("" if kind in ("closed", "open") else
                                         f" (points only: {', '.join(POINT_FORMATS)})"))
    if project and ext == "obj":
        raise FileFormatError(
            "--project with an .obj output: MeshLab 2020.09 (meshlabserver and the GUI's "
            "importer) aborts on every OBJ file with faces, its own included, so the project "
            "would not open there; write .ply (or drop --project)")


def _pid_alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale_temps(outdir, *, output=None):
    """Remove temp files of killed runs whose pid is no longer alive; return their names.

    These are ``.<name>.tmp-<pid>.<ext>`` outputs in `outdir` and
    ``<name>.json.tmp<pid>`` records in ``outdir/.lexfilter/``. With `output`
    (a path in `outdir`) only that output's temp file and record are looked at
    (what the one-file commands do in a folder that is not theirs alone).
    """
    removed = []
    if output is not None:
        stem, ext = os.path.splitext(os.path.basename(output))
        # the temp file, or the folder of a save under the final name (.d)
        mine = re.compile(rf"^\.{re.escape(stem)}\.tmp-(\d+)({re.escape(ext)}|\.d)$")
        mine_rec = re.compile(rf"^{re.escape(os.path.basename(output))}\.json\.tmp(\d+)$")
    for folder, pattern in ((outdir, mine if output is not None else _TEMP_RE),
                            (os.path.join(outdir, RECORD_DIR),
                             mine_rec if output is not None else _RECORD_TEMP_RE)):
        with contextlib.suppress(OSError):
            for f in os.listdir(folder):
                m = pattern.match(f)
                if m and not _pid_alive(int(m.group(1))):
                    with contextlib.suppress(OSError):
                        p = os.path.join(folder, f)
                        if os.path.isdir(p):  # the folder of a save under the final name
                            shutil.rmtree(p)
                        else:
                            os.remove(p)
                        removed.append(f)
    return removed


def _temp_path(output):
    d, name = os.path.split(output)
    stem, ext = os.path.splitext(name)
    return os.path.join(d, f".{stem}.tmp-{os.getpid()}{ext}")


def _record_path(output):
    d, name = os.path.split(output)
    return os.path.join(d, RECORD_DIR, name + ".json")


def _fingerprint(path):
    st = os.stat(path)
    return {"size": st.st_size, "mtime_ns": st.st_mtime_ns}


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_record(output):
    """The record of a previous run for `output`, or None."""
    try:
        with open(_record_path(output), encoding="utf-8") as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def previous_outcome(input, output, key):
    """``"ok"`` if `output` is complete (see module docstring), ``"failed"`` if it failed
    before with the same input and settings, else None; plus the record."""
    rec = read_record(output)
    if not rec or rec.get("settings") != key:
        return None, rec
    try:
        if rec.get("input_fingerprint") != _fingerprint(input):
            return None, rec
    except OSError:
        return None, rec
    if rec.get("status") == "ok":
        try:
            if os.path.isfile(output) and _sha256(output) == rec.get("output_sha256"):
                return "ok", rec
        except OSError:
            pass
        return None, rec
    if rec.get("status") == "failed":
        return "failed", rec
    return None, rec


# ----------------------------------------------------------------------------- one file

_TEXT_POINT_FORMATS = (".xyz", ".asc", ".pts", ".txt", ".obj", ".off", ".apts")
_NONFINITE = re.compile(rb"(?<![A-Za-z_])[+-]?(nan|inf)(inity)?(?![A-Za-z_])", re.I)


def _check_nothing_dropped(ms, path, counts):
    """PyMeshLab silently drops vertices with NaN/inf coordinates; refuse such files."""
    ext = os.path.splitext(path)[1].lower()
    n = ms.current_mesh().vertex_number()
    if ext == ".ply":
        declared = (counts or {}).get("vertex")
        if declared is not None and declared != n:
            raise FileFormatError(
                f"{path!r} declares {declared} vertices but {n} were loaded: PyMeshLab drops "
                f"vertices with NaN or infinite coordinates; fix or remove them first")
    elif ext in _TEXT_POINT_FORMATS:
        with open(path, "rb") as fh:
            for lineno, line in enumerate(fh, 1):
                if _NONFINITE.search(line):
                    raise FileFormatError(
                        f"{path!r} line {lineno}: non-finite coordinate "
                        f"({line.strip()[:60].decode('utf-8', 'replace')!r}); PyMeshLab would "
                        f"drop the vertex silently; fix or remove it first")


def _one_line(text):
    return " ".join(str(text).split())


def _ply_vertex_properties(path):
    """Property names of a PLY's vertex element (None if not a readable PLY header)."""
    with open(path, "rb") as fh:
        head = fh.read(64 * 1024)
    if not head.startswith(b"ply"):
        return None
    names, in_vertex = [], False
    for line in head.split(b"end_header")[0].splitlines():
        words = line.split()
        if words[:1] == [b"element"]:
            in_vertex = words[1:2] == [b"vertex"]
        elif in_vertex and words[:1] == [b"property"] and len(words) >= 3:
            names.append(words[-1].decode("ascii", "replace"))
    return names


def _why_no_points(path):
    """Why PyMeshLab read no 3D vertex from `path`, when the file says it (else None)."""
    ext = os.path.splitext(path)[1].lower()
    try:
        if ext == ".ply":
            props = _ply_vertex_properties(path)
            if props is not None and not {"x", "y", "z"} <= set(props):
                return (f"its PLY vertices have properties ({', '.join(props) or 'none'}) "
                        f"without all of x, y, z: lexfilter needs 3D points")
        elif ext in _TEXT_POINT_FORMATS and ext not in (".obj", ".off"):
            with open(path, "rb") as fh:
                for line in fh:
                    cols = line.split()
                    if cols and not cols[0].startswith(b"#"):
                        if len(cols) < 3:
                            return (f"its first row has {len(cols)} column(s); PyMeshLab reads "
                                    f"{ext} files as 'x y z [nx ny nz]' per line: lexfilter "
                                    f"needs 3D points")
                        break
    except OSError:
        pass
    return None


def _load_npy(ms, path):
    """An ``(n, 3)`` array saved by ``np.save`` as a new layer (what the viewer reads)."""
    import numpy as np
    import pymeshlab

    from ._memory import check_load_memory
    try:  # mapped first: the shape is checked against the memory guard before any copy
        points = np.load(path, mmap_mode="r", allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise FileFormatError(f"cannot load {path!r}: {_one_line(exc)}") from None
    check_load_memory(path, points.shape[0] if points.ndim else 0, 0)
    points = np.array(points)
    if points.ndim != 2 or points.shape[1] != 3 or points.dtype.kind not in "fiu":
        raise FileFormatError(f"{path!r} holds a {points.dtype} array of shape {points.shape}; "
                              f"expected (n, 3) coordinates")
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if bad.size:
        raise FileFormatError(f"{path!r} row {int(bad[0])}: non-finite coordinate "
                              f"({points[bad[0]].tolist()}); fix or remove it first")
    if points.shape[0] == 0:
        raise FileFormatError(f"{path!r} has no point")
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=np.ascontiguousarray(points, dtype=np.float64)),
                os.path.basename(path))


def _load(ms, path):
    """Load `path` as a new current layer; PyMeshLab's messages silenced, cwd kept.

    Also reads ``.npy`` arrays of shape ``(n, 3)``.
    """
    from ._memory import check_load_memory
    from .io._header import declared_counts
    from .io._mlx import captured_native_stdout
    path = os.path.abspath(os.fspath(path))
    if os.path.isdir(path):
        raise FileFormatError(f"{path!r} is a folder, not a scan (batch takes folders)")
    if not os.path.exists(path):
        raise FileFormatError(f"{path!r} does not exist")
    if path.lower().endswith(".npy"):
        _load_npy(ms, path)
        return
    try:  # the header's counts, checked before PyMeshLab allocates them
        counts = declared_counts(path)
    except OSError as exc:
        raise FileFormatError(f"cannot read {path!r}: {exc.strerror}") from None
    if counts:
        check_load_memory(path, counts.get("vertex", 0), counts.get("face", 0))
    cwd = os.getcwd()
    try:
        with captured_native_stdout():
            ms.load_new_mesh(path)
    except Exception as exc:  # PyMeshLabException
        why = _why_no_points(path)
        raise FileFormatError(f"cannot load {path!r}: "
                              + (why if why else _one_line(exc))) from None
    finally:
        if os.getcwd() != cwd:   # MeshLab's loaders change directory (and not back on errors)
            os.chdir(cwd)
    if ms.current_mesh().vertex_number() == 0:
        why = _why_no_points(path)
        raise FileFormatError(f"{path!r} has no vertex" + (f": {why}" if why else ""))
    _check_nothing_dropped(ms, path, counts)


def _disk_full(folder):
    """True when the file system holding `folder` has (almost) no space left for us."""
    try:
        st = os.statvfs(folder)
    except OSError:
        return False
    return st.f_bavail * st.f_frsize < (1 << 20)


def _save(ms, path, name=None):
    """Save the current layer to `path`. Writers that put the file name in the file (the
    OBJ header's ``# Object``) see `name`: the mesh is written as `name` in a private
    folder next to `path`, then moved onto it."""
    from .io._mlx import captured_native_stdout
    path = os.fspath(path)
    cwd = os.getcwd()
    folder = None
    target = path
    if name:
        folder = os.path.splitext(path)[0] + ".d"  # .<stem>.tmp-<pid>.d: clean_stale_temps
        os.makedirs(folder, exist_ok=True)
        target = os.path.join(folder, name)
    try:
        with captured_native_stdout():
            ms.save_current_mesh(target)
        if folder:
            os.replace(target, path)
    except Exception as exc:
        where = os.path.dirname(os.path.abspath(path))
        if _disk_full(where):  # PyMeshLab only says "Output Stream Error"
            raise FileFormatError(f"cannot save {name or path!r}: the disk is full (no space "
                                  f"left in {where!r})") from None
        raise FileFormatError(f"cannot save {name or path!r}: {_one_line(exc)}") from None
    finally:
        if os.getcwd() != cwd:
            os.chdir(cwd)
        if folder:
            shutil.rmtree(folder, ignore_errors=True)


def _staged(progress, stage, fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` reported to `progress` as one stage."""
    if progress is None:
        return fn(*args, **kwargs)
    progress(stage, None)
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    progress(stage, time.perf_counter() - t0)
    return out


def process_file(input, output, task, *, key=None, project=False, overwrite=False,
                 forbidden=(), record=True, max_memory=None, check_memory=None, commit=None,
                 progress=None):
    """Load `input`, apply `task`, save `output` atomically; return a FileResult.

    Never raises for a problem with the file: it is reported in the result.
    With `record`, the outcome is kept in ``<outdir>/.lexfilter/`` for resume.
    `max_memory` / `check_memory`: memory budget of the reconstruction
    (:func:`lexfilter._memory.memory_budget`). `commit(result)`, if given, is
    called once the temp file is complete, before the record and the rename;
    when it returns False the output is left to another attempt of the same
    file (distributed batches): nothing is renamed or recorded and the result
    says ``detail="superseded"``. `progress(stage, seconds)`, if given, is called before
    (``seconds=None``) and after each stage: ``"load"``, the reconstruction's stages
    (:class:`~lexfilter.Reconstructor`), ``"save"``.
    """
    import pymeshlab

    import lexfilter  # noqa: F401  (registers our filters)
    from .meshlab._filters import FILTERS
    from .meshlab._manifest import coerce_parameters, filter_spec

    res = FileResult(os.fspath(input), os.fspath(output))
    input, output = os.path.abspath(input), os.path.abspath(output)
    t0 = time.perf_counter()
    tmp = _temp_path(output)
    keep = record
    record = dict(input=os.path.abspath(input), output=os.path.abspath(output), settings=key)
    try:
        check_output_format(output, task.kind, project=project)
        real_out = os.path.realpath(output)
        if real_out == os.path.realpath(input) or real_out in forbidden:
            raise FileFormatError(f"refusing to write {output!r}: it is an input of this batch")
        if os.path.isdir(output):
            raise FileFormatError(f"output {output!r} is a folder; give a file name with the "
                                  f"format's extension, e.g. {os.path.join(output, 'mesh.ply')!r}")
        if not os.path.splitext(output)[1]:
            raise FileFormatError(f"output {output!r} has no extension; it names the format "
                                  f"(.ply, .obj, .off, .stl, ...)")
        if os.path.exists(output) and not overwrite:
            raise FileFormatError(f"output {output!r} exists; pass --overwrite to replace it "
                                  f"(or --resume to skip complete outputs)")
        mlp = os.path.splitext(output)[0] + ".mlp" if project else None
        if mlp is not None:
            real_mlp = os.path.realpath(mlp)
            if real_mlp == os.path.realpath(input) or real_mlp in forbidden:
                raise FileFormatError(f"refusing to write the project {mlp!r}: it is an input "
                                      f"of this batch")
            if os.path.lexists(mlp) and not overwrite:
                raise FileFormatError(f"project {mlp!r} exists; pass --overwrite to replace it")
        clean_stale_temps(os.path.dirname(output), output=output)  # of killed earlier runs
        record["input_fingerprint"] = _fingerprint(input)
        ms = pymeshlab.MeshSet()
        from ._memory import memory_budget
        with warnings.catch_warnings(record=True) as caught, \
                memory_budget(max_memory, check=check_memory):
            warnings.simplefilter("always")
            _staged(progress, "load", _load, ms, input)
            if task.kind == "script":
                from .io._mlx import apply_filter_script
                steps = apply_filter_script(ms, task.script, loaded_from=input)
                measures = {}
                for i, s in enumerate(steps):
                    if s["result"]:
                        measures.update({f"{k}" if len(steps) == 1 else f"step{i}_{k}": v
                                         for k, v in s["result"].items()})
            else:
                spec = filter_spec(task.python_name())
                kw = dict(task.params)
                if task.boundary_mesh:
                    cloud_id = ms.current_mesh_id()
                    _load(ms, task.boundary_mesh)
                    kw.update(boundarysource="edgelayer", boundarymesh=ms.current_mesh_id())
                    ms.set_current_mesh(cloud_id)
                params = coerce_parameters(spec, kw)
                measures = FILTERS[spec["python_name"]](ms, params, loaded_from=input,
                                                        progress=progress)
        res.warnings = [str(w.message) for w in caught]
        res.measures = _jsonable(measures)
        os.makedirs(os.path.dirname(os.path.abspath(output)), exist_ok=True)
        _staged(progress, "save", _save, ms, tmp, name=os.path.basename(output))
        if commit is not None and not commit(res):
            res.status, res.detail = "ok", "superseded"
            return res
        record.update(status="ok", output_sha256=_sha256(tmp), measures=res.measures,
                      warnings=res.warnings)
        if keep:
            os.makedirs(os.path.dirname(_record_path(output)), exist_ok=True)
            _atomic_json(_record_path(output), record)
        os.replace(tmp, output)
        if project:
            from .io._project import write_project
            res.project = write_project(
                mlp, [(os.path.basename(input), input),
                                (os.path.basename(output), output)])
        res.status = "ok"
    except Exception as exc:  # reported per file; the batch goes on
        res.status = "failed"
        res.error = _one_line(exc) if isinstance(exc, LexfilterError) else \
            f"{type(exc).__name__}: {_one_line(exc)}"
        if not isinstance(exc, LexfilterError):
            res.detail = traceback.format_exc()
        if keep and "input_fingerprint" in record:
            record.update(status="failed", error=res.error)
            with contextlib.suppress(OSError):
                os.makedirs(os.path.dirname(_record_path(output)), exist_ok=True)
                _atomic_json(_record_path(output), record)
    finally:
        with contextlib.suppress(OSError):
            os.remove(tmp)
        res.seconds = time.perf_counter() - t0
    return res


# ----------------------------------------------------------------------------- workers

def _die_with_parent():
    """Ask Linux to SIGKILL this worker when the batch process dies."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    except Exception:
        pass


def _worker_main(conn, parent_pid):
    _die_with_parent()
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    import lexfilter  # noqa: F401  (import cost paid once per worker)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg is None:
            return
        idx, args, kwargs = msg
        conn.send((idx, process_file(*args, **kwargs)))


class _Worker:
    def __init__(self, ctx):
        parent, child = ctx.Pipe()
        self.conn = parent
        self.proc = ctx.Process(target=_worker_main, args=(child, os.getpid()), daemon=True)
        self.proc.start()
        child.close()
        self.idx = None
        self.started = 0.0

    def stop(self, kill=False):
        with contextlib.suppress(Exception):
            if kill:
                self.proc.kill()
            else:
                self.conn.send(None)
        self.proc.join(timeout=5)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join()
        with contextlib.suppress(Exception):
            self.conn.close()


def _crash_message(exitcode, timeout):
    if timeout:
        return f"timed out after {timeout:g} s (worker killed)"
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"worker process died with {name} while processing this file (native crash or " \
               f"out of memory)"
    return f"worker process exited with code {exitcode} while processing this file"


@contextlib.contextmanager
def _threads_split(jobs):
    """Split the cores between `jobs` worker processes, which inherit the environment
    (unless the user set LEXFILTER_THREADS)."""
    from .core._kernels import thread_count

    if "LEXFILTER_THREADS" in os.environ:
        yield
        return
    os.environ["LEXFILTER_THREADS"] = str(max(1, thread_count() // max(1, jobs)))
    try:
        yield
    finally:
        os.environ.pop("LEXFILTER_THREADS", None)


def _run_pool(todo, jobs, kwargs_of, results, on_done, timeout=None):
    """Dispatch `todo` (indices) to `jobs` spawn workers; fill `results` in place."""
    with _threads_split(jobs):
        _run_workers(todo, jobs, kwargs_of, results, on_done, timeout)


def _run_workers(todo, jobs, kwargs_of, results, on_done, timeout):
    import multiprocessing
    from multiprocessing.connection import wait

    ctx = multiprocessing.get_context("spawn")
    pending = collections.deque(todo)
    workers = [_Worker(ctx) for _ in range(min(jobs, len(pending)))]
    try:
        while pending or any(w.idx is not None for w in workers):
            for w in workers:
                if w.idx is None and pending:
                    i = pending.popleft()
                    args, kw = kwargs_of(i)
                    w.conn.send((i, args, kw))
                    w.idx, w.started = i, time.monotonic()
            busy = [w for w in workers if w.idx is not None]
            wait([w.conn for w in busy] + [w.proc.sentinel for w in busy],
                 timeout=1.0 if timeout else None)
            for k, w in enumerate(workers):
                if w.idx is None:
                    continue
                got = None
                try:
                    if w.conn.poll():
                        got = w.conn.recv()
                except (EOFError, OSError):
                    got = None
                if got is not None:
                    results[got[0]] = got[1]
                    w.idx = None
                    on_done(got[1])
                    continue
                late = timeout and time.monotonic() - w.started > timeout
                if w.proc.is_alive() and not late:
                    continue
                w.stop(kill=True)
                r = results[w.idx]
                r.status, r.error = "failed", _crash_message(w.proc.exitcode, timeout if late else None)
                r.seconds = time.monotonic() - w.started
                with contextlib.suppress(OSError):  # the dead worker's temp file
                    d = os.path.dirname(os.path.abspath(r.output)) or "."
                    clean_stale_temps(d)
                on_done(r)
                workers[k] = _Worker(ctx) if pending else w
                if not pending:
                    w.idx = None
    finally:
        for w in workers:
            w.stop(kill=w.idx is not None)


# ----------------------------------------------------------------------------- the batch

def run_batch(inputs, outdir, task, *, jobs=1, resume=False, retry_failed=False,
              overwrite=False, project=False, ext="ply", suffix="", progress=True,
              timeout=None, report=None, scheduler=None, retries=2, max_memory=None,
              check_memory=None):
    """Apply `task` to every input; never raises for a per-file problem.

    Parameters
    ----------
    inputs : list of path
        Already discovered (see :func:`discover_inputs`).
    outdir : path
        Created if missing.
    task : Task
    jobs : int
        Worker processes; 0 runs in this process.
    resume, retry_failed, overwrite, project : bool
        See the module docstring.
    ext, suffix : str
        Output names are ``<stem><suffix>.<ext>``.
    progress : bool
        tqdm bar over files (also needs a TTY on stderr).
    timeout : float, optional
        Seconds per file; a worker over it is killed and the file failed.
    report : path, optional
        Where to write the JSON report.
    scheduler : str or distributed.Client, optional
        Run on Dask instead of `jobs` local workers: a scheduler address
        (``"tcp://host:8786"``), ``"local:N"`` (a LocalCluster of N worker
        processes) or a Client; see :mod:`lexfilter.distributed`.
    retries : int
        Distributed only: reruns of a file whose worker was lost.
    max_memory : int or str, optional
        Memory limit of each reconstruction (default: ``MemAvailable``).
    check_memory : bool, optional
        False disables the memory guard.

    Returns
    -------
    BatchReport

    Raises
    ------
    FilterScriptError, FileFormatError
        Bad task settings or script, or two inputs mapping to one output —
        before any file is processed.
    """
    t0 = time.perf_counter()
    key = task.validate()
    check_output_format(f"<name>{suffix}.{ext.lstrip('.')}", task.kind, project=project)
    outputs = plan_outputs(inputs, outdir, ext=ext, suffix=suffix)
    forbidden = frozenset(os.path.realpath(f) for f in inputs)
    if report:
        check_report_path(report, inputs, outputs, project=project)
    os.makedirs(outdir, exist_ok=True)  # only once the plan holds: no empty folder left
    clean_stale_temps(outdir)
    results = [FileResult(os.fspath(i), o) for i, o in zip(inputs, outputs)]
    todo = []
    for i, (inp, out) in enumerate(zip(inputs, outputs)):
        if resume:
            state, rec = previous_outcome(inp, out, key)
            if state == "ok":
                results[i].status, results[i].detail = "skipped", "complete (resume)"
                results[i].measures = rec.get("measures", {})
                continue
            if state == "failed" and not retry_failed:
                results[i].status = "failed"
                results[i].error = rec.get("error")
                results[i].detail = "failed in a previous run with the same input and " \
                                    "settings; not retried (--retry-failed)"
                continue
        todo.append(i)

    from tqdm.auto import tqdm
    bar = tqdm(total=len(inputs), initial=len(inputs) - len(todo), unit="file",
               disable=not (progress and sys.stderr.isatty()), file=sys.stderr)

    def on_done(r):
        bar.update(1)
        bar.set_postfix_str(f"{os.path.basename(r.input)}: {r.status}", refresh=False)

    def kwargs_of(i):
        kw = dict(key=key, project=project, overwrite=overwrite, forbidden=forbidden)
        if max_memory is not None or check_memory is not None:
            kw.update(max_memory=max_memory, check_memory=check_memory)
        return (inputs[i], outputs[i], task), kw

    dask_info = {}
    try:
        if scheduler is not None:
            from .distributed import run_on_dask
            if todo:
                run_on_dask(todo, kwargs_of, results, on_done, scheduler=scheduler,
                            outdir=outdir, retries=retries, timeout=timeout, info=dask_info)
            dask_info.setdefault("scheduler", str(scheduler))
            dask_info.setdefault("retried", [])
        elif jobs <= 0:
            for i in todo:
                args, kw = kwargs_of(i)
                results[i] = process_file(*args, **kw)
                on_done(results[i])
        elif todo:
            _run_pool(todo, jobs, kwargs_of, results, on_done, timeout=timeout)
    except KeyboardInterrupt:
        for r in results:
            if r.status == "pending":
                r.status, r.error = "failed", "interrupted"
        raise
    finally:
        bar.close()
        rep = BatchReport(results, time.perf_counter() - t0, task.describe(),
                          scheduler=dask_info.get("scheduler"),
                          retried=dask_info.get("retried"))
        if report:
            write_report(rep, report)
    return rep


def _printable(text):
    """`text` with control characters escaped (a newline in a file name stays on its row)."""
    return re.sub(r"[\x00-\x1f\x7f]", lambda m: repr(m.group())[1:-1], str(text))


def summary_table(report, *, width=None):
    """The end-of-batch table, as text."""
    rows = [("status", "seconds", "input", "output / error")]
    for f in report.files:
        what = f.error if f.status == "failed" else (f.output if f.status == "ok"
                                                      else f"{f.output} ({f.detail})")
        rows.append((f.status, f"{f.seconds:.2f}", _printable(f.input), _printable(what or "")))
    w = [max(len(r[k]) for r in rows) for k in range(3)]
    lines = [f"{r[0]:<{w[0]}}  {r[1]:>{w[1]}}  {r[2]:<{w[2]}}  {r[3]}" for r in rows]
    c = report.counts
    lines.append(f"{c['ok']} ok, {c['failed']} failed, {c['skipped']} skipped "
                 f"in {report.seconds:.1f} s")
    return "\n".join(lines)
