"""Peak memory per input point of the closed reconstruction, by stage, against qhull alone.

Not a test. Points: a noisy unit-sphere shell (radius 1, Gaussian radial
noise sigma = 0.2 % of the radius, seeded), as in ``bench_delaunay.py``.
Every row runs in a fresh child process:

- ``closed/<backend>``: the engine's pipeline on a :class:`lexfilter.Reconstructor`
  (automatic seeds, the default of the filter and of ``lexfilter batch
  --filter closed``), its stages' peaks read at their progress events:
  Delaunay (on qhull's triangulation also the orientation and the adoption
  as ``dual_graph``), the seeds (the labelling, the dual graph, filtration
  values and the 16 largest voids inside them), the triangle order, the cut,
  the output faces, the topology and the pinch check. At every event the
  child resets its peak resident set (``echo 5 > /proc/self/clear_refs``)
  and gives the peak since the last event to every stage running then, so
  a stage's column is the highest resident set while it ran, all the arrays
  kept by earlier stages inside it (what the stage costs in a real run).
- ``whole/<backend>``: ``lexfilter.reconstruct_closed(points)`` in one call,
  as users run it: the triangle order is computed beside the seeds on a
  second core, so both stages' arrays are alive at once (only the peak).
- ``qhull-alone``: ``scipy.spatial.Delaunay(points)`` and nothing else.

Columns are bytes per input point above the child's resident set just before
the first stage (interpreter, imports and the points themselves excluded;
they are in ``base MB``). ``lexfilter._memory`` holds the model calibrated
from these numbers (``--model`` prints the estimate next to the measurement).

Usage::

    python benchmarks/bench_memory.py                        # 1e5, 1e6 (cgal, qhull)
    python benchmarks/bench_memory.py --sizes 100000 --backends cgal
    python benchmarks/bench_memory.py --largest              # + the largest size that
                                                             #   fits in 20 GB (checks free memory)
"""

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from _clouds import noisy_sphere

ROOT = Path(__file__).resolve().parents[1]
# the engine's stages (reconstruct's progress events; orientation and
# dual_graph on qhull's triangulation only, the labelling, dual graph,
# filtration values and voids inside "seeds")
STAGES = ("delaunay", "orientation", "dual_graph", "labelling", "filtration_values", "voids_16",
          "seeds", "order", "cut", "output", "topology", "pinches")
BUDGET = 20 * 2**30      # "the largest size that fits in 20 GB"
KEEP_FREE = 4 * 2**30    # shared machine: never leave less than this available


def _status_kb(field):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    raise RuntimeError(f"{field} not in /proc/self/status")


def _reset_peak():
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")


class StagePeaks:
    """Peak resident set of each stage of one run, from its progress events.

    Stages nest (the seeds hold the labelling and the voids) or run side by
    side (the order beside the seeds at 1M): at every event the peak since the
    previous event goes to each stage running in that interval, then the peak
    is reset. So a stage's column is the highest resident set while it ran."""

    def __init__(self, base):
        self.base, self.running, self.peaks, self.seconds = base, set(), {}, {}
        _reset_peak()

    def __call__(self, stage, seconds):
        hwm = _status_kb("VmHWM") - self.base
        for s in self.running:
            self.peaks[s] = max(self.peaks.get(s, 0), hwm)
        _reset_peak()
        if seconds is None:
            self.running.add(stage)
            self.peaks.setdefault(stage, 0)
        else:
            self.running.discard(stage)
            self.seconds[stage] = seconds


def child_closed(backend, n, seed):
    """The closed pipeline as the engine runs it (automatic seeds), its stages'
    peaks read at their progress events; print one JSON line."""
    sys.path.insert(0, str(ROOT))
    import lexfilter  # noqa: F401  (same imports as a real run, before the baseline)
    from lexfilter.reconstruction._reconstructor import Reconstructor

    points = noisy_sphere(n, seed)
    base = _status_kb("VmRSS")
    peaks = StagePeaks(base)
    rec = Reconstructor(points, backend=backend, check_memory=False, progress=peaks)
    t0 = time.perf_counter()
    r = rec.engine.reconstruct(seeds="auto", progress=peaks)  # the Delaunay, then the rest
    sec = time.perf_counter() - t0  # every stage has ended: its last event gave it its peak
    stages = {name: {"peak": peaks.peaks[name], "seconds": peaks.seconds.get(name)}
              for name in peaks.peaks}
    topo = r["topology"]
    print(json.dumps({"kind": f"closed/{backend}", "n": n, "base_mb": base / 2**20,
                      "stages": stages, "seconds": sec,
                      "peak": max(v["peak"] for v in stages.values()),
                      "tetrahedra": int(r["n_tetrahedra"]), "faces": int(r["faces"].shape[0]),
                      "watertight": bool(topo["watertight"]), "genus": topo["genus"]}))


def child_whole(backend, n, seed):
    """``lexfilter.reconstruct_closed`` in one call, as users run it (stages side by
    side on two cores: the triangle order beside the seeds); print one JSON line."""
    sys.path.insert(0, str(ROOT))
    import lexfilter

    points = noisy_sphere(n, seed)
    os.environ["LEXFILTER_IGNORE_MEMORY_LIMIT"] = "1"  # measured here, not guarded
    base = _status_kb("VmRSS")
    _reset_peak()
    t0 = time.perf_counter()
    r = lexfilter.reconstruct_closed(points, backend=backend)
    sec = time.perf_counter() - t0
    print(json.dumps({"kind": f"whole/{backend}", "n": n, "base_mb": base / 2**20,
                      "peak": _status_kb("VmHWM") - base, "seconds": sec,
                      "tetrahedra": int(r.info.n_tetrahedra)}))


def child_qhull(n, seed):
    """``scipy.spatial.Delaunay`` alone; print one JSON line."""
    sys.path.insert(0, str(ROOT))
    from scipy.spatial import Delaunay

    import lexfilter  # noqa: F401  (same baseline as the closed rows)
    points = noisy_sphere(n, seed)
    base = _status_kb("VmRSS")
    _reset_peak()
    t0 = time.perf_counter()
    d = Delaunay(points)
    tets = d.simplices.shape[0]
    _ = d.neighbors
    sec = time.perf_counter() - t0
    peak = _status_kb("VmHWM") - base
    print(json.dumps({"kind": "qhull-alone", "n": n, "base_mb": base / 2**20, "peak": peak,
                      "seconds": sec, "tetrahedra": int(tets)}))


WATCHDOG_FLOOR = 2 * 2**30  # kill the child before the machine gets this low (shared machine)


def run_child(args, n, seed):
    """Run a child; kill it if the machine's MemAvailable drops under WATCHDOG_FLOOR."""
    cmd = [sys.executable, os.path.abspath(__file__), "--child", *args, str(n), str(seed)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    low = None
    while True:
        try:
            out, err = proc.communicate(timeout=0.5)
            break
        except subprocess.TimeoutExpired:
            avail = mem_available()
            if avail is not None and avail < WATCHDOG_FLOOR:
                low = avail
                proc.kill()
    if low is not None:
        return {"kind": "/".join(args), "n": n,
                "error": f"killed by the watchdog: MemAvailable {low / 2**30:.1f} GiB"}
    if proc.returncode != 0:
        last = (err.strip().splitlines() or ["?"])[-1]
        return {"kind": "/".join(args), "n": n, "error": f"exit {proc.returncode}: {last}"}
    return json.loads(out.strip().splitlines()[-1])


def mem_available():
    with open("/proc/meminfo") as f:
        for line in f:
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    return None


def largest_size(backend):
    """Largest n (rounded down to 1e5) whose estimate fits the 20 GB budget and keeps
    KEEP_FREE of this machine's available memory free."""
    sys.path.insert(0, str(ROOT))
    from lexfilter._memory import estimate_peak_bytes
    avail = mem_available()
    room = min(BUDGET, avail - KEEP_FREE)
    lo, hi = 10**5, 10**9
    while hi - lo > 10**5:
        mid = (lo + hi) // 2
        if estimate_peak_bytes(mid, backend) + BASE_ALLOWANCE <= room:
            lo = mid
        else:
            hi = mid
    return lo // 10**5 * 10**5, avail, room


BASE_ALLOWANCE = 400 * 2**20  # interpreter + imports of a child (base MB column)


def _fmt_row(r, model=None):
    if "error" in r:
        return f"{r['n']:>9} {r['kind']:<13} ERROR {r['error']}"
    if r["kind"] == "qhull-alone" or r["kind"].startswith("whole/"):
        cells = " ".join(f"{'':>7}" for _ in STAGES)
        line = (f"{r['n']:>9} {r['kind']:<13} {cells} {r['peak'] / r['n']:>7.0f} "
                f"{r['peak'] / 2**20:>8.0f} {r['base_mb']:>7.0f} {r['seconds']:>7.1f}")
        if model is not None:
            line += f"  est {model / r['n']:>5.0f}"
        return line
    cells = " ".join(f"{r['stages'][s]['peak'] / r['n']:>7.0f}" if s in r["stages"] else f"{'-':>7}"
                     for s in STAGES)
    line = (f"{r['n']:>9} {r['kind']:<13} {cells} {r['peak'] / r['n']:>7.0f} "
            f"{r['peak'] / 2**20:>8.0f} {r['base_mb']:>7.0f} {r['seconds']:>7.1f}")
    if model is not None:
        line += f"  est {model / r['n']:>5.0f}"
    return line


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10**5, 10**6])
    ap.add_argument("--backends", nargs="+", choices=("cgal", "qhull"), default=["cgal", "qhull"])
    ap.add_argument("--no-qhull-alone", action="store_true")
    ap.add_argument("--largest", action="store_true",
                    help="also run the largest size that fits in 20 GB (first backend; "
                         "refuses unless 4 GB stay free)")
    ap.add_argument("--model", action="store_true", help="print the model's estimate per row")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="also write the rows to this file")
    ap.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        c = args.child
        if c[0] == "closed":
            return child_closed(c[1], int(c[2]), int(c[3]))
        if c[0] == "whole":
            return child_whole(c[1], int(c[2]), int(c[3]))
        return child_qhull(int(c[1]), int(c[2]))

    sys.path.insert(0, str(ROOT))
    from lexfilter._memory import estimate_peak_bytes
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} cores, "
          f"MemAvailable {mem_available() / 2**30:.1f} GiB; load %.2f %.2f %.2f" % os.getloadavg())
    print("noisy unit sphere shell, sigma 0.2 %, seed", args.seed, "; each row a fresh child")
    print("stage columns and 'peak': bytes per input point above the child's RSS before "
          "Delaunay (base MB)\n")
    head = (f"{'n':>9} {'run':<13} " + " ".join(f"{s[:7]:>7}" for s in STAGES)
            + f" {'peak/pt':>7} {'peak MB':>8} {'base MB':>7} {'time s':>7}")
    print(head)
    print("-" * len(head))
    rows = []
    for n in args.sizes:
        for b in args.backends:
            for kind in ("closed", "whole"):
                r = run_child([kind, b], n, args.seed)
                rows.append(r)
                print(_fmt_row(r, estimate_peak_bytes(n, b) if args.model else None),
                      flush=True)
        if not args.no_qhull_alone:
            r = run_child(["qhull"], n, args.seed)
            rows.append(r)
            print(_fmt_row(r), flush=True)
    if args.largest:
        b = args.backends[0]
        n, avail, room = largest_size(b)
        est = estimate_peak_bytes(n, b)
        print(f"\nlargest: MemAvailable {avail / 2**30:.1f} GiB, room "
              f"min(20 GiB, available - 4 GiB) = {room / 2**30:.1f} GiB -> n = {n:,} "
              f"({b}, estimated peak {est / 2**30:.1f} GiB + {BASE_ALLOWANCE / 2**20:.0f} MiB base)",
              flush=True)
        print("(qhull alone is not run at this size: the largest size is chosen for the "
              "closed pipeline)", flush=True)
        r = run_child(["closed", b], n, args.seed)
        rows.append(r)
        print(_fmt_row(r, est if args.model else None), flush=True)
        if "error" not in r:
            print(f"largest cloud reconstructed: {n:,} points, {r['tetrahedra']:,} tetrahedra, "
                  f"{r['faces']:,} faces, watertight={r['watertight']} genus={r['genus']}, "
                  f"peak {r['peak'] / 2**30:.2f} GiB above base, {r['seconds']:.0f} s")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    sys.exit(main())
