"""The engine's topology measures against the numba implementation they replaced.

Not a test. ``lexfilter.reconstruction.surface_topology`` runs in C++
(engine/src/topology.cpp) since issue 17; ``_topology_numba.py`` is a frozen
copy of the numba kernels it replaced. Both run on the same surfaces in one
process, alternately, each ``--repeat`` times after a warm-up (numba's
compilation is not counted); the best time of each is kept. Surfaces:

- ``reconstruction``: the faces of the engine's closed pipeline on a noisy
  unit sphere of ``--points`` points (sigma = 0.2 % of the radius, seeded),
  in their output order (the triangle order);
- ``grid``: a closed triangulated torus of about ``--points`` vertices, its
  vertex numbers and face order shuffled (seeded).

Printed per surface: faces, both times, the ratio engine / numba (below 1:
the engine is faster) and whether the two SurfaceTopology agree field for
field.

Usage::

    python benchmarks/bench_topology.py                    # 1M points
    python benchmarks/bench_topology.py --points 100000    # quick look
"""

import argparse
import time

import numpy as np

from _clouds import noisy_sphere


def torus_grid(a, b):
    """Closed oriented triangulated torus on an a x b grid."""
    i, j = np.meshgrid(np.arange(a), np.arange(b), indexing="ij")
    v00 = (i * b + j).ravel()
    v10 = (((i + 1) % a) * b + j).ravel()
    v01 = (i * b + (j + 1) % b).ravel()
    v11 = (((i + 1) % a) * b + (j + 1) % b).ravel()
    return np.concatenate([np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1)])


def surfaces(n, seed):
    from lexfilter import _engine

    t0 = time.perf_counter()
    faces = _engine.reconstruct_closed(noisy_sphere(n, seed), [0.0, 0.0, 0.0])["faces"]
    print(f"(reconstruction of {n} points: {time.perf_counter() - t0:.1f} s)")
    yield "reconstruction", faces.astype(np.int64)
    side = int(round(np.sqrt(n)))
    rng = np.random.default_rng(seed)
    g = torus_grid(side, side)
    yield "grid", np.ascontiguousarray(rng.permutation(side * side)[g][rng.permutation(len(g))])


def best_of(repeat, jobs):
    """Run the jobs alternately `repeat` times; the best seconds and last result of each."""
    best = [float("inf")] * len(jobs)
    out = [None] * len(jobs)
    for _ in range(repeat):
        for k, job in enumerate(jobs):
            t0 = time.perf_counter()
            out[k] = job()
            best[k] = min(best[k], time.perf_counter() - t0)
    return best, out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    try:
        import _topology_numba
    except ModuleNotFoundError as e:  # numba left lexfilter's dependencies (issue 17)
        raise SystemExit(f"bench_topology.py compares the engine with the numba kernels it "
                         f"replaced and needs numba: pip install numba ({e})") from None
    from lexfilter.reconstruction import surface_topology

    _topology_numba.surface_topology(torus_grid(4, 4))  # compile (or load numba's cache)
    print(f"{'surface':15s} {'faces':>9s} {'numba s':>8s} {'engine s':>8s} "
          f"{'engine/numba':>12s}  equal")
    for name, faces in surfaces(args.points, args.seed):
        (t_numba, t_engine), (ref, got) = best_of(args.repeat, [
            lambda: _topology_numba.surface_topology(faces),
            lambda: surface_topology(faces)])
        print(f"{name:15s} {faces.shape[0]:9d} {t_numba:8.3f} {t_engine:8.3f} "
              f"{t_engine / t_numba:12.2f}  {ref == got}")


if __name__ == "__main__":
    main()
