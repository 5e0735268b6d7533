"""The C++ engine's closed pipeline against its own Delaunay stage and today's Python pipeline.

Not a test. One noisy unit sphere (sigma = 0.2 % of the radius, seeded),
one inside marker at the centre; each job in a fresh child process
(``_child``), so that time and peak memory are its own, in one run:

- ``engine``: ``lexfilter._engine.reconstruct_closed`` (engine/src/closed.cpp:
  Delaunay, seeds, dual graph, order, cut, faces, topology), timed around
  the call; its per-stage seconds come from the engine;
- ``python``: ``lexfilter.reconstruct_closed(points, inside=..., backend="cgal")``,
  the Python pipeline (numba kernels; since issue 17 it already calls the
  engine for its Delaunay, dual graph and triangle order).

Printed: engine closed / the engine's Delaunay stage, engine closed / Python
closed, whether both gave the same faces (a hash of the face array), and the
peak resident set per point of each child (whole process, VmHWM; also
without the memory the child held before the job: interpreter, imports,
points).

Usage::

    python benchmarks/bench_engine.py                    # 1M points
    python benchmarks/bench_engine.py --size 100000      # quick look
"""

import argparse
import time

from _child import run_child
from _clouds import noisy_sphere


def _face_hash(faces):
    import hashlib

    import numpy as np
    return hashlib.sha1(np.ascontiguousarray(faces, dtype=np.int64).tobytes()).hexdigest()


def _points(n, seed):
    # both children import the same modules before their baseline, so the
    # "job alone" memory is the job's (lexfilter imports numba, pymeshlab...)
    import lexfilter  # noqa: F401
    from lexfilter import _engine  # noqa: F401
    return {"points": noisy_sphere(n, seed)}


def job_engine(points):
    from lexfilter import _engine

    t0 = time.perf_counter()
    r = _engine.reconstruct_closed(points, [0.0, 0.0, 0.0])
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "stages": r["timings"], "faces": int(r["faces"].shape[0]),
            "hash": _face_hash(r["faces"]), "watertight": r["topology"]["watertight"],
            "genus": r["topology"]["genus"]}


def job_python(points):
    import lexfilter

    t0 = time.perf_counter()
    r = lexfilter.reconstruct_closed(points, inside=[[0.0, 0.0, 0.0]], backend="cgal")
    seconds = time.perf_counter() - t0
    return {"seconds": seconds, "stages": r.info.timings, "faces": int(r.faces.shape[0]),
            "hash": _face_hash(r.faces), "watertight": r.topology.watertight,
            "genus": r.topology.genus}


job_engine.prepare = _points
job_python.prepare = _points


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=1_000_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    n = args.size
    results = {}
    for name in ("engine", "python"):
        results[name] = r = run_child(f"bench_engine:job_{name}", n=n, seed=args.seed)
        if "error" in r:
            print(f"{name}: {r['error']}")
            continue
        stages = ", ".join(f"{k} {v:.2f}" for k, v in r["stages"].items())
        print(f"{name:7s} n={n}: {r['seconds']:.2f} s, {r['faces']} faces, watertight "
              f"{r['watertight']}, genus {r['genus']}; peak {r['peak_mb']:.0f} MB "
              f"(before the job {r['base_mb']:.0f} MB); stages: {stages}")
    e, p = results["engine"], results.get("python", {})
    if "error" in e:
        return
    delaunay = e["stages"]["delaunay"]
    print(f"engine closed / engine Delaunay stage: {e['seconds'] / delaunay:.2f} "
          f"({e['seconds']:.2f} s / {delaunay:.2f} s)")
    per_point = lambda r, mb: mb * 2**20 / n  # noqa: E731
    print(f"engine peak RSS per point: {per_point(e, e['peak_mb']):.0f} B "
          f"(job alone: {per_point(e, e['peak_mb'] - e['base_mb']):.0f} B)")
    if "error" not in p:
        print(f"engine closed / python closed: {e['seconds'] / p['seconds']:.2f} "
              f"({e['seconds']:.2f} s / {p['seconds']:.2f} s); same faces: "
              f"{e['hash'] == p['hash']}")
        print(f"python peak RSS per point: {per_point(p, p['peak_mb']):.0f} B "
              f"(job alone: {per_point(p, p['peak_mb'] - p['base_mb']):.0f} B)")


if __name__ == "__main__":
    main()
