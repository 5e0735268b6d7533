"""The ``lexfilter`` command line: one scan, a filter script, or whole folders of scans.

Subcommands: ``closed``, ``open``, ``script``, ``batch``, ``info``; see
``lexfilter --help`` and ``lexfilter SUBCOMMAND --help``. Defaults of the
filter options come from ``plugin_manifest.json``, like the PyMeshLab filters.
"""

import argparse
import contextlib
import json
import os
import sys
import threading
import traceback
import warnings

from . import __version__
from ._errors import LexfilterError

__all__ = ["main", "build_parser", "EXIT_OK", "EXIT_USAGE", "EXIT_PARTIAL", "EXIT_FAILED",
           "EXIT_PIPE"]

EXIT_OK, EXIT_USAGE, EXIT_PARTIAL, EXIT_FAILED = 0, 1, 2, 3
EXIT_PIPE = 141  # what a shell reports for a program killed by SIGPIPE

EPILOG = """\
exit codes:
  0  success: every file ok (or skipped by --resume)
  1  usage error, found before any work: bad arguments, an invalid filter
     script, no input found, an output that exists (without --overwrite) or
     whose format cannot hold the result; view: polyscope missing, no display;
     nothing was processed
  2  partial failure: some files failed, the others were written (see the
     summary table and --report)
  3  failure: every file that was processed failed (for closed/open/info:
     the one file failed)
  141 stdout was closed early (e.g. piped into head)

errors print one line; add --verbose or --debug for the traceback.
"""

# the filter's seedsource values; "auto" stays accepted (the CLI's name before 2026-12)
_SEEDS = {"automatic": "automatic", "auto": "automatic", "selection": "selection",
          "pickpoints": "pickpoints", "normals": "normals", "persistence": "persistence"}


def _default(filter_kind, name):
    from .meshlab._manifest import filter_spec
    spec = filter_spec(f"generate_surface_reconstruction_lexicographic_{filter_kind}")
    return next(p["default"] for p in spec["parameters"] if p["name"] == name)


class _Formatter(argparse.RawDescriptionHelpFormatter):
    pass


class _Parser(argparse.ArgumentParser):
    """argparse exits with 2 on bad arguments; our documented code for that is 1."""

    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def _common(p):
    g = p.add_argument_group("messages")
    g.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bar, no summary; only errors")
    g.add_argument("-v", "--verbose", action="store_true",
                   help="more detail: all measures, warnings, tracebacks of errors")
    g.add_argument("--debug", action="store_true", help="like --verbose, and let errors raise")


def _backend_option(g):
    g.add_argument("--backend", choices=["auto", "cgal", "qhull"], default=None,
                   help=f"3D Delaunay backend (default: {_default('closed', 'backend')})")


def _closed_options(p, *, backend=True):
    g = p.add_argument_group("closed reconstruction")
    g.add_argument("--seeds", choices=list(_SEEDS), default=None,
                   metavar="{" + ",".join(k for k in _SEEDS if k != "auto") + "}",
                   help="where inside/outside seeds come from (the filter's seedsource): "
                        "automatic (an inside/outside labelling, the most persistent voids "
                        "where it is not trusted; 'auto' is accepted too), "
                        "selection (selected vertices), pickpoints (a .pp file, default "
                        "'<scan>_picked_points.pp' next to the scan), normals (offsets along "
                        "vertex normals), persistence (the most persistent voids alone) "
                        "(default: automatic)")
    g.add_argument("--selection-side", choices=["inside", "outside"], default=None,
                   help="with --seeds selection: the selected vertices mark this side "
                        "(default: inside)")
    g.add_argument("--pp", metavar="FILE", default=None,
                   help="PickPoints file for --seeds pickpoints (implies it)")
    g.add_argument("--min-persistence", type=float, metavar="X", default=None,
                   help="automatic seeds: minimal persistence ratio of a void "
                        f"(default: {_default('closed', 'minpersistence')})")
    g.add_argument("--make-manifold", action="store_true", default=None,
                   help="repair non-manifold edges/vertices of the optimum")
    g.add_argument("--insert-skipped-points", action="store_true", default=None,
                   help="put the points the optimum passes by on the surface, one "
                        "tetrahedron each (topology unchanged)")
    g.add_argument("--min-point-share", type=float, metavar="X", default=None,
                   help="warn when fewer than this share of the points are on the surface "
                        f"(default: {_default('closed', 'minpointshare')})")
    if backend:
        _backend_option(g)
    return g


def _open_options(p, *, required, backend=True):
    g = p.add_argument_group("open patch")
    g.add_argument("--boundary", metavar="selection|pickpoints|FILE", required=required,
                   help="the boundary cycle: selection (selected vertices, ordered into a "
                        "cycle), pickpoints ('<scan>_picked_points.pp'), a .pp FILE (points in "
                        "order), or a mesh FILE whose edges are the polyline"
                        + ("" if required else "; required with --filter open"))
    g.add_argument("--snap-distance", type=float, metavar="D", default=None,
                   help="farthest a boundary point may be from the cloud, absolute; "
                        "0 = automatic, 1%% of the bounding box diagonal (default: 0)")
    g.add_argument("--complex", choices=["delaunay", "cech"], default=None,
                   help="complex of the patch (default: delaunay)")
    g.add_argument("--radius", type=float, metavar="R", default=None,
                   help="Cech radius, absolute; 0 = automatic (default: 0)")
    if backend:
        _backend_option(g)
    return g


def _batch_options(p):
    g = p.add_argument_group("batch")
    g.add_argument("-o", "--output", metavar="OUTDIR", required=True,
                   help="output folder (created if missing)")
    g.add_argument("-j", "--jobs", type=int, default=1, metavar="N",
                   help="worker processes, one file each at a time; a crash fails only its "
                        "file. 0 = in this process, no isolation (default: 1)")
    g.add_argument("--resume", action="store_true",
                   help="skip files whose output is complete: it exists and its record "
                        "OUTDIR/.lexfilter/<output>.json says ok for the same input (size, "
                        "mtime), settings and output checksum; files that failed before with "
                        "the same input and settings are reported, not retried")
    g.add_argument("--retry-failed", action="store_true",
                   help="with --resume, retry files that failed before")
    g.add_argument("--overwrite", action="store_true",
                   help="replace existing outputs (inputs are never overwritten); with "
                        "--resume: replace only outputs that are not complete")
    g.add_argument("--report", metavar="FILE.json",
                   help="write a JSON report: per file input, output, status, error, "
                        "seconds, measures")
    g.add_argument("--project", action="store_true",
                   help="also write OUTDIR/<stem>.mlp, a MeshLab project with the cloud "
                        "and the result as layers")
    g.add_argument("--ext", default="ply", metavar="EXT",
                   help="output format by extension: ply, obj, off, stl, ...; formats that "
                        "hold points only (xyz, e57) are refused for closed/open, and obj "
                        "with --project (MeshLab 2020.09 cannot open OBJ) (default: ply)")
    g.add_argument("--suffix", default="", metavar="S",
                   help="output names are <stem><S>.<EXT> (default: none)")
    g.add_argument("--timeout", type=float, metavar="SECONDS", default=None,
                   help="fail a file (and kill its worker) after this many seconds")
    g.add_argument("--scheduler", metavar="ADDRESS|local:N", default=None,
                   help="run on a Dask cluster instead of -j local workers: a scheduler "
                        "address (tcp://host:8786) or local:N (a LocalCluster of N worker "
                        "processes); needs lexfilter[distributed] and, for a real cluster, "
                        "inputs and OUTDIR at the same paths on every worker (shared "
                        "filesystem, docs/memory.md)")
    g.add_argument("--retries", type=int, default=2, metavar="N",
                   help="with --scheduler: reruns of a file whose worker was lost "
                        "(default: 2)")


def _memory_options(p):
    g = p.add_argument_group("memory")
    g.add_argument("--max-memory", metavar="SIZE", default=None,
                   help="refuse a reconstruction whose estimated peak memory exceeds SIZE "
                        "(e.g. 8G, 512M; default: the available memory, MemAvailable)")
    g.add_argument("--ignore-memory-limit", action="store_true",
                   help="run even when the estimated peak memory exceeds the limit")


def build_parser():
    """The argparse parser of ``lexfilter``."""
    top = _Parser(
        prog="lexfilter", formatter_class=_Formatter, epilog=EPILOG,
        description="Surface reconstruction from point clouds by lexicographic optimal chains "
                    "(Cohen-Steiner, Lieutier, Vuillamy, SoCG 2020), as MeshLab filters, "
                    "filter scripts and batches.")
    top.add_argument("--version", action="version", version=f"lexfilter {__version__}")
    sub = top.add_subparsers(dest="command", metavar="COMMAND")

    def add(name, help_, desc):
        p = sub.add_parser(name, help=help_, description=desc, epilog=EPILOG,
                           formatter_class=_Formatter)
        return p

    p = add("closed", "watertight reconstruction of one scan",
            "Lexicographic closed reconstruction of INPUT (any format PyMeshLab loads) into "
            "OUTPUT (format from its extension).\n\nexample:\n  lexfilter closed scan.ply "
            "-o mesh.ply --seeds pickpoints")
    p.add_argument("input", metavar="INPUT")
    p.add_argument("-o", "--output", metavar="OUTPUT", required=True)
    p.add_argument("--overwrite", action="store_true", help="replace OUTPUT if it exists")
    p.add_argument("--project", action="store_true",
                   help="also write OUTPUT's name with .mlp: a MeshLab project with both layers")
    _closed_options(p)
    _memory_options(p)
    _common(p)

    p = add("open", "patch bounded by a given cycle, for one scan",
            "Lexicographic open patch of INPUT bounded by the --boundary cycle.\n\nexample:\n"
            "  lexfilter open scan.ply -o patch.ply --boundary scan_picked_points.pp")
    p.add_argument("input", metavar="INPUT")
    p.add_argument("-o", "--output", metavar="OUTPUT", required=True)
    p.add_argument("--overwrite", action="store_true", help="replace OUTPUT if it exists")
    p.add_argument("--project", action="store_true",
                   help="also write OUTPUT's name with .mlp: a MeshLab project with both layers")
    _open_options(p, required=True)
    _memory_options(p)
    _common(p)

    # listed for --help only: main() hands 'view ...' to the viewer's own parser
    sub.add_parser("view", help="interactive seeding viewer (needs the lexfilter[viewer] extra)",
                   add_help=False)

    p = add("script", "run a MeshLab filter script (.mlx) on scans",
            "Run SCRIPT.mlx, mixing native MeshLab filters and ours, on every INPUT (files, "
            "folders or globs); the current layer at the end is saved in OUTDIR. The script "
            "is checked completely before any file is touched.\n\nexample:\n"
            "  lexfilter script clean_and_close.mlx scans/*.ply -o meshes -j 4")
    p.add_argument("script", metavar="SCRIPT.mlx")
    p.add_argument("inputs", metavar="INPUT", nargs="+")
    _batch_options(p)
    _memory_options(p)
    _common(p)

    p = add("batch", "run a filter over a folder or glob of scans",
            "Apply --filter to every scan of INPUT_DIR_OR_GLOB: parallel workers, one failing "
            "file does not stop the batch, atomic outputs, a summary table and an optional "
            "JSON report.\n\nexamples:\n  lexfilter batch scans/ -o meshes --filter closed "
            "-j 4 --report report.json\n  lexfilter batch 'scans/**/*.ply' -o meshes --filter "
            "clean.mlx --resume")
    p.add_argument("inputs", metavar="INPUT_DIR_OR_GLOB", nargs="+")
    p.add_argument("--filter", required=True, metavar="closed|open|SCRIPT.mlx",
                   help="our closed reconstruction, our open patch, or a filter script")
    _batch_options(p)
    _closed_options(p, backend=True)
    _open_options(p, required=False, backend=False)
    _memory_options(p)
    _common(p)

    p = add("info", "what a scan holds: size, normals, selection, picked points",
            "Statistics of INPUT and which seed / boundary sources it can use.")
    p.add_argument("input", metavar="INPUT")
    p.add_argument("--pp", metavar="FILE", help="PickPoints file (default: "
                                                "'<scan>_picked_points.pp' when it exists)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    _common(p)

    p = add("install-meshlab-plugin", "build the native MeshLab plugins and install them",
            "Build the native filter plugin (meshlab_plugin/) for Debian's MeshLab 2020.09 and "
            "for PyMeshLab 2025.7, and install it: the 2020.09 build where Debian's meshlab and "
            "meshlabserver load plugins (root), the 2025.07 build into this package, where "
            "'import lexfilter' loads it. MeshLab's headers come from Debian's source "
            "packages; the build trees stay in --cache-dir for incremental rebuilds.\n\n"
            "example:\n  sudo lexfilter install-meshlab-plugin")
    p.add_argument("--host", choices=["2020.09", "2025.07", "both"], default="both",
                   help="which MeshLab to build for")
    p.add_argument("--source", metavar="DIR",
                   help="lexfilter source checkout (default: the one this package is in)")
    p.add_argument("--cache-dir", metavar="DIR",
                   help="headers and build trees (default: ~/.cache/lexfilter/meshlab-plugin)")
    p.add_argument("--destdir", metavar="DIR",
                   help="prefix for the 2020.09 install folder, as make's DESTDIR")
    p.add_argument("--system-dir", metavar="DIR", default=None,
                   help="Debian MeshLab's plugin folder "
                        "(default: /usr/lib/x86_64-linux-gnu/meshlab/plugins)")
    p.add_argument("--plugin-dir", metavar="DIR", default=None,
                   help="folder for the 2025.07 build (default: lexfilter/meshlab/plugins, "
                        "where lexfilter.register() looks)")
    p.add_argument("--tbb", choices=["on", "off"], default=None,
                   help="link the engine with TBB (default: on for 2020.09, off for 2025.07, "
                        "whose wheel bundles an older libtbb)")
    p.add_argument("-j", "--jobs", type=int, default=2, help="parallel compile jobs")
    _common(p)
    return top


# ----------------------------------------------------------------------------- options → tasks

def _closed_params(a):
    out = {}
    if a.pp:
        out.update(seedsource="pickpoints", ppfile=a.pp)
    if a.seeds:
        if a.pp and a.seeds != "pickpoints":
            raise _Usage("--pp goes with --seeds pickpoints")
        out["seedsource"] = _SEEDS[a.seeds]
    for opt, name in (("selection_side", "selectionside"), ("min_persistence", "minpersistence"),
                      ("make_manifold", "makemanifold"),
                      ("insert_skipped_points", "insertskippedpoints"),
                      ("min_point_share", "minpointshare"),
                      ("backend", "backend")):
        v = getattr(a, opt, None)
        if v is not None:
            out[name] = v
    return out


def _open_params(a, *, allow_mesh):
    out, mesh = {}, None
    b = a.boundary
    if b is None:  # batch: required there too, like the open subcommand's
        raise _Usage("--filter open needs --boundary: selection or pickpoints (each scan's "
                     "'<scan>_picked_points.pp')")
    if b == "selection":
        out["boundarysource"] = "selection"
    elif b == "pickpoints":
        out["boundarysource"] = "pickpoints"
    elif b.lower().endswith(".pp"):
        if not os.path.isfile(b):
            raise _Usage(f"--boundary: PickPoints file {b!r} does not exist")
        out.update(boundarysource="pickpoints", ppfile=b)
    elif allow_mesh and os.path.isfile(b):
        mesh = b
    else:
        raise _Usage(f"--boundary must be selection, pickpoints, a .pp file"
                     + (" or a mesh file with edges" if allow_mesh else "") + f"; got {b!r}")
    for opt, name in (("complex", "complex"), ("backend", "backend")):
        v = getattr(a, opt, None)
        if v is not None:
            out[name] = v
    for opt, name in (("snap_distance", "snapdistance"), ("radius", "radius")):
        v = getattr(a, opt, None)
        if v is not None:
            if v < 0:
                raise _Usage(f"--{opt.replace('_', '-')} must be >= 0, got {v}")
            out[name] = ("absolute", float(v))
    return out, mesh


class _Usage(Exception):
    """A usage error found after parsing (exit code 1)."""


def _memory_kwargs(a):
    out = {}
    if a.max_memory is not None:
        from ._memory import parse_size
        try:
            out["max_memory"] = parse_size(a.max_memory)
        except LexfilterError as exc:
            raise _Usage(f"--max-memory: {exc}") from None
    if a.ignore_memory_limit:
        out["check_memory"] = False
    return out


def _say(a, *lines, err=False):
    if not a.quiet:
        print(*lines, sep="\n", file=sys.stderr if err else sys.stdout)


def _describe_measures(m):
    bits = []
    if "faces_number" in m:
        bits.append(f"{m['faces_number']} faces")
    if m.get("is_watertight") is not None:
        bits.append("watertight" if m["is_watertight"] else "not watertight")
    if m.get("genus") is not None:
        bits.append(f"genus {m['genus']}")
    if "boundary_loops" in m and not m.get("is_watertight"):
        bits.append(f"{m['boundary_loops']} boundary loop(s)")
    if m.get("points_inserted"):
        bits.append(f"{m['points_inserted']} skipped points inserted")
    return ", ".join(bits)


# ----------------------------------------------------------------------------- commands

class _StageBar:
    """A tqdm bar over the stages of one reconstruction (``progress(stage, seconds)``).

    The number of stages is a guess until the end (it depends on the seeds):
    the bar's total grows when more come, and reaches it when the file is done.
    """

    # what each stage is called on the bar; "voids_16" is cached per argument
    _LABELS = {"load": "loading", "delaunay": "Delaunay triangulation",
               "dual_graph": "dual graph", "order": "triangle order",
               "filtration_values": "filtration values", "voids": "persistent voids",
               "orientation": "orienting tetrahedra", "faces_outward": "outward faces",
               "order_rank": "triangle ranks", "locator": "seed location", "save": "saving"}

    def __init__(self, expected):
        from tqdm.auto import tqdm
        try:  # a terminal that reports no size (a bare pty) would hide tqdm's bar
            size = os.get_terminal_size(sys.stderr.fileno())
            width, height = size.columns or 80, size.lines or 24
        except OSError:
            width, height = 80, 24
        self.bar = tqdm(total=expected, unit="stage", file=sys.stderr, leave=False, ncols=width,
                        nrows=height,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n}/{total} stages "
                                   "[{elapsed}]")
        self.started = set()
        # the elapsed time keeps moving during a long stage (tqdm redraws only on updates)
        self._stop = threading.Event()
        self._ticker = threading.Thread(target=self._tick, name="lexfilter-bar", daemon=True)
        self._ticker.start()

    def _tick(self):
        while not self._stop.wait(0.5):
            self.bar.refresh()

    def __call__(self, stage, seconds):
        name = "voids" if stage.startswith("voids_") else stage
        if seconds is None:
            self.started.add(stage)
            if len(self.started) > self.bar.total:
                self.bar.total = len(self.started)
            self.bar.set_description_str(self._LABELS.get(name, name.replace("_", " ")))
        else:
            self.bar.update(1)

    def close(self):
        self._stop.set()
        self._ticker.join()
        self.bar.close()


def _stage_bar(a, kind, params):
    """The stage bar when stderr is a terminal and not --quiet, else None."""
    if a.quiet or not sys.stderr.isatty():
        return None
    # load, save and the Reconstructor stages of a typical run of each pipeline
    expected = {"closed": 10 if params.get("seedsource", "automatic") == "automatic" else 9,
                "open": 6}[kind]
    return _StageBar(expected)


def _check_single_paths(a, kind):
    """Usage problems of closed/open, found before any work (exit code 1)."""
    from .batch import check_output_format

    if os.path.isdir(a.input):
        raise _Usage(f"input {a.input!r} is a folder; closed/open take one scan, "
                     f"'lexfilter batch {a.input} -o OUTDIR --filter {kind}' takes a folder")
    if not os.path.isfile(a.input):
        raise _Usage(f"input {a.input!r} does not exist")
    if os.path.isdir(a.output):
        raise _Usage(f"-o {a.output!r} is a folder; give a file name such as "
                     f"{os.path.join(a.output, 'mesh.ply')!r}")
    try:
        check_output_format(a.output, kind, project=a.project)
    except LexfilterError as exc:
        raise _Usage(str(exc)) from None
    if os.path.exists(a.output) and os.path.realpath(a.output) == os.path.realpath(a.input):
        raise _Usage(f"-o {a.output!r} is the input file; write the result under another name")
    if os.path.exists(a.output) and not a.overwrite:
        raise _Usage(f"output {a.output!r} exists; pass --overwrite to replace it")
    out_dir = os.path.dirname(os.path.abspath(a.output))
    if not os.path.isdir(out_dir):
        raise _Usage(f"output folder {out_dir!r} does not exist")


def _cmd_single(a, kind):
    from .batch import Task, process_file

    if kind == "closed":
        task = Task("closed", _closed_params(a))
    else:
        params, mesh = _open_params(a, allow_mesh=True)
        task = Task("open", params, boundary_mesh=mesh)
    _check_single_paths(a, kind)
    key = task.validate()
    mem = _memory_kwargs(a)
    bar = _stage_bar(a, kind, task.params)
    try:
        r = process_file(a.input, a.output, task, key=key, project=a.project,
                         overwrite=a.overwrite, record=False, progress=bar, **mem)
    finally:
        if bar is not None:
            bar.close()
    if a.verbose or a.debug:
        for w in r.warnings:
            print(f"lexfilter: warning: {w}", file=sys.stderr)
    elif not a.quiet and r.warnings:
        print(f"lexfilter: warning: {r.warnings[0]}", file=sys.stderr)
    if r.status != "ok":
        print(f"lexfilter: error: {r.input}: {r.error}", file=sys.stderr)
        if (a.verbose or a.debug) and r.detail:
            print(r.detail, file=sys.stderr)
        return EXIT_FAILED
    _say(a, f"wrote {r.output}: {_describe_measures(r.measures)} ({r.seconds:.1f} s)"
         + (f"; project {r.project}" if r.project else ""))
    if a.verbose:
        _say(a, json.dumps(r.measures, indent=1))
    return EXIT_OK


def _cmd_batch(a, task, specs):
    from .batch import discover_inputs, run_batch, summary_table

    if a.jobs < 0:
        raise _Usage(f"-j must be >= 0, got {a.jobs}")
    if a.retry_failed and not a.resume:
        raise _Usage("--retry-failed goes with --resume")
    if a.retries < 0:
        raise _Usage(f"--retries must be >= 0, got {a.retries}")
    mem = _memory_kwargs(a)
    dask = {}
    if a.scheduler is not None:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise _Usage("--scheduler needs Dask: pip install 'lexfilter[distributed]'") from None
        if a.timeout:
            raise _Usage("--timeout is not supported with --scheduler yet")
        dask = dict(scheduler=a.scheduler, retries=a.retries)
    inputs = discover_inputs(specs)
    if not (a.overwrite or a.resume):  # else every file would fail with "exists", late
        from .batch import plan_outputs
        existing = [o for o in plan_outputs(inputs, a.output, ext=a.ext, suffix=a.suffix)
                    if os.path.exists(o)]
        if existing:
            raise _Usage(f"{len(existing)} of the {len(inputs)} outputs exist already (first: "
                         f"{existing[0]!r}); pass --resume to skip the complete ones or "
                         f"--overwrite to replace them")
    rep = run_batch(inputs, a.output, task, jobs=a.jobs, resume=a.resume,
                    retry_failed=a.retry_failed, overwrite=a.overwrite, project=a.project,
                    ext=a.ext, suffix=a.suffix, progress=not a.quiet, timeout=a.timeout,
                    report=a.report, **dask, **mem)
    if a.quiet:
        for f in rep.files:
            if f.status == "failed":
                print(f"lexfilter: failed: {f.input}: {f.error}", file=sys.stderr)
    else:
        print(summary_table(rep))
        if rep.retried:
            print("retried after a lost worker: " + ", ".join(
                f"{r['input']} ({r['attempts']} attempts)" for r in rep.retried))
        if a.report:
            print(f"report: {a.report}")
        if a.verbose or a.debug:
            for f in rep.files:
                for w in f.warnings:
                    print(f"lexfilter: warning: {f.input}: {w}", file=sys.stderr)
                if f.detail and f.status == "failed":
                    print(f"{f.input}:\n{f.detail}", file=sys.stderr)
    return rep.exit_code


def _cmd_script(a):
    from .batch import Task

    if not os.path.isfile(a.script):
        raise _Usage(f"filter script {a.script!r} does not exist")
    return _cmd_batch(a, Task("script", script=a.script), a.inputs)


def _cmd_batchfilter(a):
    from .batch import Task

    f = a.filter
    if a.pp:
        raise _Usage("batch: --pp names one file for every scan; use --seeds pickpoints, "
                     "which reads each scan's '<scan>_picked_points.pp'")
    if f == "closed":
        task = Task("closed", _closed_params(a))
    elif f == "open":
        params, _ = _open_params(a, allow_mesh=False)
        if params.get("ppfile"):
            raise _Usage("batch --boundary takes selection or pickpoints (each scan's "
                         "'<scan>_picked_points.pp'), not one .pp file for all scans")
        task = Task("open", params)
    elif f.lower().endswith(".mlx"):
        if not os.path.isfile(f):
            raise _Usage(f"filter script {f!r} does not exist")
        task = Task("script", script=f)
    else:
        raise _Usage(f"--filter must be closed, open or a .mlx filter script; got {f!r}")
    return _cmd_batch(a, task, a.inputs)


def scan_info(path, pp=None):
    """What `path` holds and which seed / boundary sources it can use (a dict)."""
    import numpy as np
    import pymeshlab

    from .batch import _load
    from .io._pickpoints import default_pp_path, read_pickpoints, split_seeds

    ms = pymeshlab.MeshSet()
    _load(ms, path)
    m = ms.current_mesh()
    v = np.asarray(m.vertex_matrix(), dtype=np.float64)
    finite = np.isfinite(v).all(axis=1)
    lo, hi = (v[finite].min(axis=0), v[finite].max(axis=0)) if finite.any() else (None, None)
    sel = int(np.count_nonzero(m.vertex_selection_array())) if m.vertex_number() else 0
    try:
        nrm = np.asarray(m.vertex_normal_matrix())
        has_normals = bool(nrm.shape == v.shape and np.any(np.abs(nrm) > 0))
    except Exception:
        has_normals = False
    info = dict(file=os.fspath(path), vertices=int(m.vertex_number()), faces=int(m.face_number()),
                edges=int(m.edge_number()), non_finite_vertices=int((~finite).sum()),
                bbox_min=None if lo is None else lo.tolist(),
                bbox_max=None if hi is None else hi.tolist(),
                bbox_diagonal=None if lo is None else float(np.linalg.norm(hi - lo)),
                vertex_normals=has_normals, vertex_colors=bool(m.has_vertex_color()),
                selected_vertices=sel)
    pp_path = pp or default_pp_path(path)
    info["pickpoints_file"] = pp_path if os.path.isfile(pp_path) else None
    if info["pickpoints_file"]:
        try:
            picked = read_pickpoints(pp_path, require_points=False)
            inside, outside = split_seeds(picked)
            info.update(picked_points=len(picked.names), picked_inside=int(len(inside)),
                        picked_outside=int(len(outside)))
        except LexfilterError as exc:
            info["pickpoints_error"] = str(exc)
    seeds = ["automatic"]
    if sel:
        seeds.append("selection")
    if info.get("picked_inside"):
        seeds.append("pickpoints")
    if has_normals:
        seeds.append("normals")
    boundary = []
    if sel >= 3:
        boundary.append("selection")
    if info.get("picked_points", 0) >= 3:
        boundary.append("pickpoints")
    info["seed_sources"], info["boundary_sources"] = seeds, boundary
    return info


def _cmd_info(a):
    if os.path.isdir(a.input):
        raise _Usage(f"input {a.input!r} is a folder; info takes one scan")
    if not os.path.isfile(a.input):
        raise _Usage(f"input {a.input!r} does not exist")
    if a.pp and not os.path.isfile(a.pp):
        raise _Usage(f"PickPoints file {a.pp!r} does not exist")
    info = scan_info(a.input, a.pp)
    if a.json:
        print(json.dumps(info, indent=1))
        return EXIT_OK
    rows = [("file", info["file"]),
            ("vertices", info["vertices"]), ("faces", info["faces"]), ("edges", info["edges"])]
    if info["non_finite_vertices"]:
        rows.append(("non-finite vertices", info["non_finite_vertices"]))
    if info["bbox_min"] is not None:
        fmt = lambda x: " ".join(f"{c:.6g}" for c in x)  # noqa: E731
        rows += [("bbox min", fmt(info["bbox_min"])), ("bbox max", fmt(info["bbox_max"])),
                 ("bbox diagonal", f"{info['bbox_diagonal']:.6g}")]
    rows += [("vertex normals", "yes" if info["vertex_normals"] else "no"),
             ("vertex colors", "yes" if info["vertex_colors"] else "no"),
             ("selected vertices", info["selected_vertices"]),
             ("picked points", "none" if not info["pickpoints_file"] else
              f"{info.get('picked_points', 0)} ({info.get('picked_inside', 0)} inside, "
              f"{info.get('picked_outside', 0)} outside) in {info['pickpoints_file']}"
              + (f" -- unreadable: {info['pickpoints_error']}" if 'pickpoints_error' in info
                 else "")),
             ("seeds usable (closed)", ", ".join(info["seed_sources"])),
             ("boundary usable (open)", ", ".join(info["boundary_sources"]) or "none")]
    w = max(len(k) for k, _ in rows)
    print("\n".join(f"{k:<{w}}  {v}" for k, v in rows))
    return EXIT_OK


def _cmd_install_plugin(a):
    from .meshlab import _install

    hosts = _install.HOSTS if a.host == "both" else (a.host,)
    if a.jobs < 1:
        raise _Usage(f"--jobs must be at least 1, got {a.jobs}")
    _install.install_plugins(
        hosts, source=a.source, cache_dir=a.cache_dir, destdir=a.destdir,
        system_dir=a.system_dir or _install.SYSTEM_PLUGIN_DIR, plugin_dir=a.plugin_dir,
        jobs=a.jobs, tbb=None if a.tbb is None else a.tbb == "on",
        echo=(lambda line: None) if a.quiet else print)
    return EXIT_OK


_COMMANDS = {"closed": lambda a: _cmd_single(a, "closed"), "open": lambda a: _cmd_single(a, "open"),
             "script": _cmd_script, "batch": _cmd_batchfilter, "info": _cmd_info,
             "install-meshlab-plugin": _cmd_install_plugin}


def _stdout_closed():
    """The reader of our stdout went away (``lexfilter info --json | head``): stop quietly.

    Python would report the error again when it flushes stdout at exit; point
    stdout at /dev/null first (the recipe of Python's signal documentation).
    """
    devnull = os.open(os.devnull, os.O_WRONLY)
    with contextlib.suppress(OSError, ValueError):
        os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    return EXIT_PIPE


def main(argv=None):
    """Entry point of the ``lexfilter`` console script; returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["view"]:  # the viewer has its own parser, --help included
        from .viewer import main as view_main
        return view_main(argv[1:])
    parser = build_parser()
    args = parser.parse_args(argv)  # exits with 1 on a usage error
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    warnings.simplefilter("default")
    try:
        return _COMMANDS[args.command](args)
    except BrokenPipeError:
        return _stdout_closed()
    except _Usage as exc:
        print(f"lexfilter {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except LexfilterError as exc:  # invalid script / settings, found before any file ran
        if args.debug:
            raise
        print(f"lexfilter {args.command}: error: {exc}", file=sys.stderr)
        if args.verbose:
            traceback.print_exc()
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("lexfilter: interrupted", file=sys.stderr)
        return 130
