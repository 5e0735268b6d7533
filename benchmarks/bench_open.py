"""Open patch end to end against its floor (scipy's Delaunay), and the Čech variant for contrast.

Not a test. Cloud: a noisy upper unit hemisphere with its rim circle (the
boundary, 256 vertices in order) and 10 % clutter below, seeded. Each job
runs in a fresh child process, one after the other in the same run:

- ``qhull``: ``scipy.spatial.Delaunay`` alone;
- ``engine-dt``: the engine's Delaunay alone (``lexfilter._engine.delaunay_3d`` on the
  centred points, the call reconstruct_open's engine makes);
- ``open/qhull``, ``open/cgal``: ``lexfilter.reconstruct_open`` (Delaunay
  complex, co-tree filling), everything included;
- ``open/cech``: the paper's Čech variant (Alg. 4 + 3 on the Čech complex),
  at a small size only: it is the matrix route;
- ``open/again`` (with ``--again``): ``Reconstructor.open`` twice on one cloud,
  boundaries of every 4th rim vertex (routed segments, as a sparse polyline of
  picked points gives), the second patch timed alone: what each further patch
  costs on the kept triangulation (its tetrahedra handed back and checked, its
  triangle order reused).

With ``--repeat N`` (default 2) the jobs run N times, interleaved, and the
fastest run of each is used; every time is printed.

Printed ratios: open/qhull time / qhull time (issue 4 target <= 1.35); open/cgal
(the engine's open pipeline) time / the engine's Delaunay alone (issue 17 target <= 1.2);
with --again, a further patch / the first one on the same Reconstructor.

Usage::

    python benchmarks/bench_open.py                  # 200k and 1M, Čech at 3k
    python benchmarks/bench_open.py --sizes 20000 --cech-size 2000
    python benchmarks/bench_open.py --sizes 1000000 --repeat 1 --skip-qhull --cech-size 0
    python benchmarks/bench_open.py --sizes 1000000 --repeat 1 --skip-qhull --cech-size 0 --again
"""

import argparse
import os
import time

import numpy as np

from _child import keep_fastest, run_child

RIM = 256


def cloud(n, seed=0, sigma=0.002):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 2 * np.pi, RIM, endpoint=False)
    rim = np.stack([np.cos(t), np.sin(t), np.zeros(RIM)], axis=1)
    n_cap = int(n / 1.1) - RIM
    v = rng.standard_normal((3 * n_cap, 3))
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    cap = v[v[:, 2] > 0.02][:n_cap]
    cap *= 1.0 + sigma * rng.standard_normal((cap.shape[0], 1))
    clutter = rng.uniform([-1, -1, -0.7], [1, 1, -0.1], size=(n - RIM - cap.shape[0], 3))
    return np.vstack([rim, cap, clutter])


def _prepare(n, seed, **kw):
    import lexfilter  # noqa: F401 - same imports in every child before the baseline
    return dict(points=cloud(n, seed), **kw)


def job_qhull(points):
    from scipy.spatial import Delaunay

    t0 = time.perf_counter()
    Delaunay(points, qhull_options="Qbb Qc Qz Q12")
    return {"seconds": time.perf_counter() - t0}


def job_engine_delaunay(points):
    from lexfilter import _engine

    t0 = time.perf_counter()
    local = points - points.mean(axis=0)
    tets = _engine.delaunay_3d(local)[0]
    return {"seconds": time.perf_counter() - t0, "tetrahedra": int(tets.shape[0])}


def job_open(points, backend, complex="delaunay", radius=None):
    import lexfilter

    loop = np.r_[np.arange(RIM), 0]
    t0 = time.perf_counter()
    r = lexfilter.reconstruct_open(points, loop, backend=backend, complex=complex, radius=radius)
    return {"seconds": time.perf_counter() - t0, "faces": int(r.faces.shape[0]),
            "loops": r.topology.boundary_loops, "euler": r.topology.euler_characteristic,
            "nonmanifold_edges": r.topology.nonmanifold_edges, "stages": r.info.timings}


def job_open_again(points):
    import lexfilter

    rec = lexfilter.Reconstructor(points, backend="cgal")
    t0 = time.perf_counter()
    rec.open(np.r_[np.arange(0, RIM, 4), 0])
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = rec.open(np.r_[np.arange(1, RIM, 4), 1])
    return {"seconds": time.perf_counter() - t0, "first_seconds": first,
            "faces": int(r.faces.shape[0]), "loops": r.topology.boundary_loops,
            "euler": r.topology.euler_characteristic, "routed": len(r.routed_segments),
            "nonmanifold_edges": r.topology.nonmanifold_edges, "stages": r.info.timings}


job_open_again.prepare = _prepare
job_qhull.prepare = _prepare
job_engine_delaunay.prepare = _prepare
job_open.prepare = _prepare


def _row(n, name, r):
    if "error" in r:
        print(f"{n:>9} {name:<11} failed: {r['error']}")
        return
    note = ""
    if "faces" in r:
        st = ", ".join(f"{k} {v:.2f}" for k, v in r["stages"].items())
        note = (f"{r['faces']} faces, {r['loops']} loop(s), chi={r['euler']}, "
                f"nm edges={r['nonmanifold_edges']} [{st}]")
    runs = f" (runs: {r['all_seconds']} s)" if "all_seconds" in r else ""
    print(f"{n:>9} {name:<11} {r['seconds']:>8.2f} {r['peak_mb']:>8.0f}  {note}{runs}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[200_000, 1_000_000])
    ap.add_argument("--cech-size", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=2, help="runs per job, the fastest is kept")
    ap.add_argument("--skip-qhull", action="store_true",
                    help="only the engine's jobs (no qhull, no open/qhull)")
    ap.add_argument("--again", action="store_true",
                    help="also a further patch on a kept Reconstructor (open/again)")
    args = ap.parse_args(argv)
    backends = ("cgal",) if args.skip_qhull else ("qhull", "cgal")
    print(f"load average at start: {os.getloadavg()}")
    print(f"{'n':>9} {'job':<11} {'time s':>8} {'peak MB':>8}  notes")
    for n in args.sizes:
        q, dt, rows = None, None, {}
        for _ in range(args.repeat):  # interleaved, so a busy spell hits every job alike
            if not args.skip_qhull:
                q = keep_fastest(q, run_child("bench_open:job_qhull", n=n, seed=args.seed))
            dt = keep_fastest(dt, run_child("bench_open:job_engine_delaunay", n=n,
                                            seed=args.seed))
            for backend in backends:
                rows[backend] = keep_fastest(rows.get(backend), run_child(
                    "bench_open:job_open", n=n, seed=args.seed, backend=backend))
            if args.again:
                rows["again"] = keep_fastest(rows.get("again"), run_child(
                    "bench_open:job_open_again", n=n, seed=args.seed))
        if q is not None:
            _row(n, "qhull", q)
        _row(n, "engine-dt", dt)
        for backend in backends:
            _row(n, f"open/{backend}", rows[backend])
        again = rows.get("again")
        if again is not None:
            _row(n, "open/again", again)
            if "error" not in again:
                print(f"{'':>9} ratio: a further patch ({again['routed']} segment(s) routed) / "
                      f"the first on the same Reconstructor {again['seconds']:.2f} / "
                      f"{again['first_seconds']:.2f} s = "
                      f"{again['seconds'] / again['first_seconds']:.3f}")
        if "error" not in dt and "error" not in rows["cgal"]:
            inner = rows["cgal"]["stages"].get("delaunay", float("nan"))
            print(f"{'':>9} ratio: open/cgal total / the engine's Delaunay alone "
                  f"{rows['cgal']['seconds'] / dt['seconds']:.3f} (target <= 1.2); "
                  f"its own delaunay stage {inner:.2f} s, total / that stage "
                  f"{rows['cgal']['seconds'] / inner:.3f}")
        if q is not None and "error" not in q and "error" not in rows["qhull"]:
            print(f"{'':>9} ratio: open/qhull time / qhull alone "
                  f"{rows['qhull']['seconds'] / q['seconds']:.3f} (target <= 1.35); "
                  f"open/cgal / qhull alone {rows['cgal']['seconds'] / q['seconds']:.3f}")
    n = args.cech_size
    if n <= 0:
        print(f"load average at end: {os.getloadavg()}")
        return
    radius = 2.5 * np.sqrt(2 * np.pi / n)  # a few point spacings
    d = run_child("bench_open:job_open", n=n, seed=args.seed, backend="qhull")
    c = run_child("bench_open:job_open", n=n, seed=args.seed, backend="qhull", complex="cech",
                  radius=radius)
    _row(n, "open/qhull", d)
    _row(n, "open/cech", c)
    if "error" not in c and "error" not in d:
        print(f"{'':>9} Cech variant (radius {radius:.3f}) / Delaunay variant at {n} points: "
              f"{c['seconds'] / d['seconds']:.1f}x")
    print(f"load average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
