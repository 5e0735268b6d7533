"""Benchmark the 3D Delaunay backends: scipy's qhull vs CGAL (sequential, parallel).

Not a test. Points: a noisy unit-sphere shell (radius 1, Gaussian radial noise
sigma = 0.2 % of the radius, seeded). Every (backend, size) runs in a fresh
child process, so each peak memory is its own: the child reports its wall
time for the triangulation call (CGAL: build + export to int64 arrays; qhull:
``scipy.spatial.Delaunay(points)``, which computes simplices and neighbours),
its peak resident set (VmHWM) and the part of that peak above its resident
set just before the call (the points themselves and the interpreter are
outside it).

Usage::

    python benchmarks/bench_delaunay.py                 # 1e5, 1e6, 3e6
    python benchmarks/bench_delaunay.py --quick         # 1e4, 1e5
    python benchmarks/bench_delaunay.py --sizes 200000 1000000 --backends qhull cgal-par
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
BACKENDS = ("qhull", "cgal-seq", "cgal-par")


def _status_kb(field):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    raise RuntimeError(f"{field} not in /proc/self/status")


def child(backend, n, seed):
    """Run one triangulation in this (fresh) process; print one JSON line."""
    sys.path.insert(0, str(ROOT))
    # the same imports in every child, before the baseline, so that the
    # total peaks compare too (``import lexfilter`` is ~170 MB by itself)
    from scipy.spatial import Delaunay

    from lexfilter.geometry._cgal import cgal_delaunay
    points = noisy_sphere(n, seed)
    if backend == "qhull":
        def run():
            d = Delaunay(points)
            return d.simplices, d.neighbors
    else:
        def run():
            return cgal_delaunay(points, parallel=backend == "cgal-par")[:2]
    base = _status_kb("VmRSS")
    c0 = time.process_time()
    t0 = time.perf_counter()
    tets, nbrs = run()
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    peak = _status_kb("VmHWM")
    print(json.dumps({"backend": backend, "n": n, "time_s": wall, "cpu_s": cpu,
                      "peak_mb": peak / 1024, "peak_above_input_mb": (peak - base) / 1024,
                      "tetrahedra": int(tets.shape[0]),
                      "hull_faces": int((nbrs == -1).sum())}))


def run_child(backend, n, seed):
    cmd = [sys.executable, os.path.abspath(__file__), "--child", backend, str(n), str(seed)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["?"])[-1]
        return {"backend": backend, "n": n, "error": last}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[10**5, 10**6, 3 * 10**6])
    ap.add_argument("--quick", action="store_true", help="sizes 1e4 and 1e5")
    ap.add_argument("--backends", nargs="+", choices=BACKENDS, default=list(BACKENDS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="also write the rows to this file")
    ap.add_argument("--child", nargs=3, metavar=("BACKEND", "N", "SEED"),
                    help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        return child(args.child[0], int(args.child[1]), int(args.child[2]))
    sizes = [10**4, 10**5] if args.quick else args.sizes

    sys.path.insert(0, str(ROOT))
    from lexfilter.geometry._cgal import cgal_info
    info = cgal_info()
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} cores; "
          f"CGAL backend: {info if info else 'not built'}")
    print("noisy unit sphere shell, sigma = 0.2 % radius, seed", args.seed,
          "; load average at start: %.2f %.2f %.2f" % os.getloadavg())
    print("each row: a fresh child process; time = wall time of the triangulation "
          "call, cpu = its CPU time (all threads); peak = child's VmHWM "
          "(above = minus RSS before the call)\n")
    head = f"{'n':>9} {'backend':<9} {'time s':>8} {'cpu s':>7} {'peak MB':>8} {'above MB':>9} " \
           f"{'tetrahedra':>11} {'hull':>6}"
    print(head)
    print("-" * len(head))
    rows = []
    for n in sizes:
        by = {}
        for b in args.backends:
            if b != "qhull" and not info:
                continue
            r = run_child(b, n, args.seed)
            rows.append(r)
            by[b] = r
            if "error" in r:
                print(f"{n:>9} {b:<9} failed: {r['error']}", flush=True)
                continue
            print(f"{n:>9} {b:<9} {r['time_s']:>8.2f} {r['cpu_s']:>7.2f} {r['peak_mb']:>8.0f} "
                  f"{r['peak_above_input_mb']:>9.0f} {r['tetrahedra']:>11,} "
                  f"{r['hull_faces']:>6}", flush=True)
        q = by.get("qhull")
        if q and "error" not in q:
            for b in ("cgal-seq", "cgal-par"):
                r = by.get(b)
                if r and "error" not in r:
                    same = "same" if r["tetrahedra"] == q["tetrahedra"] else "DIFFERENT"
                    print(f"{'':>9} {b}/qhull: time {r['time_s'] / q['time_s']:.3f}, "
                          f"peak {r['peak_mb'] / q['peak_mb']:.3f} "
                          f"(above input {r['peak_above_input_mb'] / q['peak_above_input_mb']:.3f})"
                          f", {same} tetrahedron count")
        print(flush=True)
    print("load average at end: %.2f %.2f %.2f" % os.getloadavg())
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
