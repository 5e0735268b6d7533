"""Closed reconstruction end to end against its floor (Delaunay) and MeshLab's Screened Poisson.

Not a test. For each size (noisy unit sphere, sigma = 0.2 % of the radius,
seeded), every job runs in a fresh child process so that time and peak
memory are its own, one after the other in the same run:

- ``engine``: the C++ engine's closed pipeline,
  ``lexfilter._engine.reconstruct_closed(points, inside=centre)``
  (engine/src/closed.cpp: Delaunay, seeds, order, cut, faces, topology),
  timed around the call, with the engine's own stage seconds;
- ``qhull``: ``scipy.spatial.Delaunay`` alone (the floor of the qhull path);
- ``closed/qhull`` and ``closed/cgal``: ``lexfilter.reconstruct_closed``
  with automatic seeds (``seeds="auto"``, persistence), everything included;
- ``poisson``: PyMeshLab ``compute_normal_for_point_clouds`` then
  ``generate_surface_reconstruction_screened_poisson`` with default
  parameters (Poisson time reported alone and with the normals).

``--jobs`` picks them (default: engine and poisson, the issue-17 figures).
Printed for the engine (issue 17 targets): closed / the engine's own
Delaunay stage in the same process (<= 1.2); closed / Screened Poisson,
normals not counted (<= 0.25); peak resident set per point (VmHWM of the
whole child: interpreter, NumPy, the points and the job; <= 1.0 KB at 1M
and 3M), also without what the child held before the job.

With ``--repeat N`` (default 2) the jobs run N times, interleaved, and the
fastest run of each is used (the machine is shared: the minimum is the least
disturbed measurement); every time is printed.

Printed ratios (issue 3 targets): closed/qhull time / qhull time (<= 1.25),
closed peak memory / qhull peak memory (<= 1.3), closed time / Poisson time
(<= 1.0). Also closed/qhull time / the qhull stage of that same run: the
floor measured in the same process, so the spread of qhull from one process
to the next (up to 20 % on this shared machine) does not enter it.

Usage::

    python benchmarks/bench_closed.py --sizes 1000000 --repeat 1   # issue 17, one run
    python benchmarks/bench_closed.py --sizes 1000000 3000000 --repeat 1
    python benchmarks/bench_closed.py --sizes 10000000 --skip-poisson --repeat 1
                                          # 10M: about 10 GB peak, the engine only
    python benchmarks/bench_closed.py --jobs qhull closed/qhull closed/cgal poisson
                                          # issue 3's ratios (the Python pipelines)
    python benchmarks/bench_closed.py --sizes 20000    # quick look
"""

import argparse
import time


from _child import keep_fastest, run_child
from _clouds import noisy_sphere


def _points(n, seed):
    # every child imports the same modules before its baseline, so peaks compare
    import lexfilter  # noqa: F401 (imports pymeshlab, numba, scipy)
    return {"points": noisy_sphere(n, seed)}


def job_qhull(points):
    from scipy.spatial import Delaunay

    t0 = time.perf_counter()
    d = Delaunay(points, qhull_options="Qbb Qc Qz Q12")
    return {"seconds": time.perf_counter() - t0, "tetrahedra": int(d.simplices.shape[0])}


def job_closed(points, backend):
    import lexfilter

    t0 = time.perf_counter()
    r = lexfilter.reconstruct_closed(points, backend=backend)
    return {"seconds": time.perf_counter() - t0, "faces": int(r.faces.shape[0]),
            "watertight": r.topology.watertight, "genus": r.topology.genus,
            "nonmanifold_edges": r.topology.nonmanifold_edges,
            "point_share": r.info.point_share, "stages": r.info.timings,
            "backend": r.info.backend}


def job_engine(points):
    from lexfilter import _engine

    t0 = time.perf_counter()
    r = _engine.reconstruct_closed(points, [0.0, 0.0, 0.0])
    seconds = time.perf_counter() - t0
    topo = r["topology"]
    return {"seconds": seconds, "stages": r["timings"], "faces": int(r["faces"].shape[0]),
            "watertight": topo["watertight"], "genus": topo["genus"],
            "nonmanifold_edges": topo["nonmanifold_edges"],
            "point_share": r["points_used"] / points.shape[0], "tetrahedra": r["n_tetrahedra"]}


def job_poisson(points):
    import pymeshlab

    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=points))
    t0 = time.perf_counter()
    ms.compute_normal_for_point_clouds()
    t1 = time.perf_counter()
    ms.generate_surface_reconstruction_screened_poisson()
    t2 = time.perf_counter()
    return {"seconds": t2 - t1, "normals_seconds": t1 - t0,
            "faces": int(ms.current_mesh().face_number())}


for _job in (job_qhull, job_poisson, job_engine):
    _job.prepare = lambda n, seed, **kw: dict(_points(n, seed), **kw)
job_closed.prepare = lambda n, seed, backend: dict(_points(n, seed), backend=backend)


JOBS = {"engine": ("bench_closed:job_engine", {}),
        "qhull": ("bench_closed:job_qhull", {}),
        "closed/qhull": ("bench_closed:job_closed", {"backend": "qhull"}),
        "closed/cgal": ("bench_closed:job_closed", {"backend": "cgal"}),
        "poisson": ("bench_closed:job_poisson", {})}


def _issue17_ratios(n, e, po):
    """The engine's three figures of issue 17, from one run."""
    per_point = lambda mb: mb * 2**20 / n  # noqa: E731
    delaunay = e["stages"]["delaunay"]
    print(f"{'':>9} issue 17: engine closed / its own Delaunay stage {e['seconds'] / delaunay:.3f} "
          f"({e['seconds']:.2f} s / {delaunay:.2f} s; target <= 1.2)")
    if po is not None and "error" not in po:
        print(f"{'':>9}           engine closed / Screened Poisson {e['seconds'] / po['seconds']:.3f} "
              f"({e['seconds']:.2f} s / {po['seconds']:.2f} s, normals not counted; "
              f"target <= 0.25)")
    print(f"{'':>9}           engine peak RSS {per_point(e['peak_mb']):.0f} B/point "
          f"({e['peak_mb']:.0f} MB, whole process; target <= 1000), job alone "
          f"{per_point(e['peak_mb'] - e['base_mb']):.0f} B/point")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[200_000, 1_000_000])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=2, help="runs per job, the fastest is kept")
    ap.add_argument("--jobs", nargs="+", choices=list(JOBS), default=["engine", "poisson"])
    ap.add_argument("--skip-poisson", action="store_true",
                    help="leave Screened Poisson out (e.g. at 10M points)")
    args = ap.parse_args(argv)
    names = [j for j in args.jobs if not (args.skip_poisson and j == "poisson")]
    import os
    print(f"load average at start: {os.getloadavg()}")
    print(f"{'n':>9} {'job':<13} {'time s':>8} {'peak MB':>8}  notes")
    for n in args.sizes:
        jobs = [(name,) + JOBS[name] for name in names]
        rows = {}
        for _ in range(args.repeat):  # interleaved, so a busy spell hits every job alike
            for name, func, extra in jobs:
                rows[name] = keep_fastest(rows.get(name),
                                          run_child(func, n=n, seed=args.seed, **extra))
        for name, func, extra in jobs:
            r = rows[name]
            if "error" in r:
                print(f"{n:>9} {name:<13} failed: {r['error']}")
                continue
            note = ""
            if name.startswith("closed") or name == "engine":
                st = ", ".join(f"{k} {v:.2f}" for k, v in r["stages"].items())
                note = (f"{r['faces']} faces, watertight={r['watertight']}, genus={r['genus']}, "
                        f"nm edges={r['nonmanifold_edges']}, points used "
                        f"{100 * r['point_share']:.2f}% [{st}]")
            elif name == "poisson":
                note = f"{r['faces']} faces; normals took {r['normals_seconds']:.2f} s more"
            print(f"{n:>9} {name:<13} {r['seconds']:>8.2f} {r['peak_mb']:>8.0f}  {note} "
                  f"(runs: {r['all_seconds']} s)")
        if "engine" in rows and "error" not in rows["engine"]:
            _issue17_ratios(n, rows["engine"], rows.get("poisson"))
        if not all(k in rows for k in ("qhull", "closed/qhull", "closed/cgal", "poisson")):
            continue
        q, cq, cc, po = (rows[k] for k in ("qhull", "closed/qhull", "closed/cgal", "poisson"))
        if all("error" not in r for r in (q, cq, cc, po)):
            print(f"{'':>9} ratios: closed/qhull time / qhull alone {cq['seconds'] / q['seconds']:.3f}"
                  f" (target <= 1.25); peak {cq['peak_mb'] / q['peak_mb']:.3f} (target <= 1.3)")
            # the same floor inside the same process: free of the run-to-run spread of qhull
            print(f"{'':>9}         closed/qhull time / its own Delaunay stage "
                  f"{cq['seconds'] / cq['stages']['delaunay']:.3f}")
            print(f"{'':>9}         closed/cgal time / qhull alone {cc['seconds'] / q['seconds']:.3f};"
                  f" peak {cc['peak_mb'] / q['peak_mb']:.3f}")
            print(f"{'':>9}         closed/qhull / Poisson {cq['seconds'] / po['seconds']:.3f}, "
                  f"closed/cgal / Poisson {cc['seconds'] / po['seconds']:.3f} (target <= 1.0; "
                  f"Poisson + normals: {cc['seconds'] / (po['seconds'] + po['normals_seconds']):.3f})")
    print(f"load average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
