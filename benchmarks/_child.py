"""Run one measured job in a fresh Python process: wall time and peak memory are its own.

Each job is ``module:function`` with JSON-able keyword arguments; the child
prints one JSON line with the job's own result plus ``peak_mb`` (VmHWM, the
peak resident set of the whole child) and ``base_mb`` (resident set before
the job: interpreter, imports, input points).
"""

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _status_mb(field):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def run_child(func, timeout=3600, **kwargs):
    """Run ``func`` (a ``module:name`` string) in a child process; return its dict."""
    # OMP_WAIT_POLICY=PASSIVE: with OpenMP's default spin-wait, Screened Poisson ran 40x
    # slower here whenever the cores were shared (521 s vs 12.8 s at 1M points)
    env = dict(os.environ, PYTHONPATH=f"{ROOT}{os.pathsep}{ROOT / 'benchmarks'}"
               f"{os.pathsep}{os.environ.get('PYTHONPATH', '')}", OMP_WAIT_POLICY="PASSIVE")
    proc = subprocess.run([sys.executable, "-m", "_child", func, json.dumps(kwargs)],
                          capture_output=True, text=True, timeout=timeout, env=env,
                          cwd=str(ROOT / "benchmarks"))
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
        return {"error": f"exit {proc.returncode}: " + " | ".join(tail)}
    return json.loads(lines[-1])


def keep_fastest(best, run):
    """The faster of two results of one job (a failed run never wins); every time kept."""
    if best is None:
        best = dict(run, all_seconds=[])
    elif "error" not in run and ("error" in best or run["seconds"] < best["seconds"]):
        run = dict(run, all_seconds=best["all_seconds"])
        best = run
    if "error" not in run:
        best["all_seconds"].append(round(run["seconds"], 3))
    return best


def _main():
    import importlib
    import warnings

    warnings.simplefilter("ignore")
    mod, name = sys.argv[1].split(":")
    kwargs = json.loads(sys.argv[2])
    fn = getattr(importlib.import_module(mod), name)
    prepare = getattr(fn, "prepare", None)
    state = prepare(**kwargs) if prepare else kwargs
    base = _status_mb("VmRSS")
    out = fn(**state) if prepare else fn(**kwargs)
    out.update(peak_mb=_status_mb("VmHWM"), base_mb=base)
    print(json.dumps(out))


if __name__ == "__main__":
    _main()
