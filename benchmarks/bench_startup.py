"""Start-up cost: ``import lexfilter``, ``lexfilter --help`` and the first reconstruction.

Not a test. Every measurement is one fresh Python process, timed from the
parent (interpreter start-up included, as a user waits for it), repeated;
min and median are printed against issue 17's targets:

- ``python -c "import lexfilter"``                     <= 0.3 s
- ``python -m lexfilter --help`` and the console script <= 0.5 s
- import + first ``reconstruct_closed`` of 10k points  <= 0.6 s. Nothing is
  compiled or cached at run time any more (the engine is C++), so a fresh
  process after an install is the "as installed" line (the byte code pip
  writes at install time present). The "no byte code" line is stricter than a
  fresh install: ``PYTHONPYCACHEPREFIX`` a new empty directory and
  ``PYTHONDONTWRITEBYTECODE=1``, so every module, the standard library
  included, is compiled from source in every repeat.

For the first reconstruction the child also reports its own split: imports
(NumPy + lexfilter), the ``reconstruct_closed`` call, and its stage timings
(``info.timings``) of the median run. The cloud: 10k points of a noisy unit
sphere (benchmarks/_clouds.py), seeded.

Usage::

    python benchmarks/bench_startup.py                  # 5 repeats, 3 for the empty cache
    python benchmarks/bench_startup.py --repeat 3 --cold-repeat 1
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

FIRST_RUN = """
import json, time
t0 = time.perf_counter()
import numpy as np
import lexfilter
t1 = time.perf_counter()
reconstruct_closed = lexfilter.reconstruct_closed  # the lazy import: the pipeline
t2 = time.perf_counter()
from _clouds import noisy_sphere
points = noisy_sphere(10_000, seed=0)
t3 = time.perf_counter()
result = reconstruct_closed(points)
t4 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "pipeline_import": t2 - t1, "reconstruct": t4 - t3,
                  "faces": len(result.faces), "timings": result.info.timings}))
"""


def _env(**extra):
    path = os.pathsep.join(p for p in (str(ROOT), str(ROOT / "benchmarks"),
                                       os.environ.get("PYTHONPATH", "")) if p)
    return dict(os.environ, PYTHONPATH=path, **extra)


def _timed(cmd, env):
    """Wall seconds of one fresh process, and its stdout; raises if it failed."""
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=str(ROOT))
    seconds = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"{cmd!r} exited {proc.returncode}: {proc.stderr.strip()[-400:]}")
    return seconds, proc.stdout


def _console_script():
    """The installed ``lexfilter`` entry point of this interpreter (not a pyenv shim)."""
    script = Path(sysconfig.get_path("scripts")) / "lexfilter"
    return [str(script)] if script.exists() else None


def _line(name, seconds, target):
    lo, med = min(seconds), statistics.median(seconds)
    verdict = "meets" if med <= target else f"{med / target:.1f}x over"
    print(f"{name:<46} min {lo:7.3f} s  median {med:7.3f} s  target <= {target:.1f} s  "
          f"({verdict}; n={len(seconds)})", flush=True)


def _first_runs(repeat, cache_dir_for_repeat):
    walls, reports = [], []
    for i in range(repeat):
        prefix = cache_dir_for_repeat(i)
        env = _env() if prefix is None else _env(PYTHONPYCACHEPREFIX=prefix,
                                                   PYTHONDONTWRITEBYTECODE="1")
        seconds, out = _timed([sys.executable, "-c", FIRST_RUN], env)
        walls.append(seconds)
        reports.append(json.loads(out.strip().splitlines()[-1]))
    return walls, reports


def _breakdown(walls, reports):
    median_run = sorted(range(len(walls)), key=walls.__getitem__)[len(walls) // 2]
    r, wall = reports[median_run], walls[median_run]
    stages = ", ".join(f"{k} {v:.3f}" for k, v in sorted(r["timings"].items(),
                                                         key=lambda kv: -kv[1]) if v >= 0.005)
    rest = wall - r["import"] - r["pipeline_import"] - r["reconstruct"]
    print(f"    median run {wall:.3f} s = interpreter start-up, cloud and exit {rest:.3f} "
          f"+ import numpy, lexfilter {r['import']:.3f} + first use of "
          f"lexfilter.reconstruct_closed (imports the pipeline) "
          f"{r['pipeline_import']:.3f} + reconstruct_closed {r['reconstruct']:.3f} "
          f"({r['faces']} faces)\n    its stages (s, >= 5 ms): {stages}", flush=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5, help="fresh processes per measurement")
    ap.add_argument("--cold-repeat", type=int, default=3,
                    help="repeats of the first run without any byte code")
    args = ap.parse_args(argv)

    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.2f}", flush=True)
    env = _env()
    bare = [_timed([sys.executable, "-c", "pass"], env)[0] for _ in range(args.repeat)]
    print(f"{'(reference) python -c pass':<46} min {min(bare):7.3f} s  median "
          f"{statistics.median(bare):7.3f} s", flush=True)
    _line('python -c "import lexfilter"',
          [_timed([sys.executable, "-c", "import lexfilter"], env)[0]
           for _ in range(args.repeat)], 0.3)
    _line("python -m lexfilter --help",
          [_timed([sys.executable, "-m", "lexfilter", "--help"], env)[0]
           for _ in range(args.repeat)], 0.5)
    script = _console_script()
    if script is None:
        print("lexfilter --help (console script)              not installed: skipped")
    else:
        _line("lexfilter --help (console script)",
              [_timed(script + ["--help"], env)[0] for _ in range(args.repeat)], 0.5)

    scratch = Path(tempfile.mkdtemp(prefix="lexfilter-bench-startup-"))
    try:
        walls, reports = _first_runs(args.cold_repeat,
                                     lambda i: str(scratch / f"empty-{i}"))
        _line("first reconstruct_closed 10k, no byte code", walls, 0.6)
        _breakdown(walls, reports)

        walls, reports = _first_runs(args.repeat, lambda i: None)
        _line("first reconstruct_closed 10k, as installed", walls, 0.6)
        _breakdown(walls, reports)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    main()
