"""Speed of the engine's inside/outside labelling (issue 19) against the Delaunay stage.

Not a test. One process, two measurements of a noisy sphere, each a ratio of
two times taken on the same machine state (target <= 0.3 at 1M):

- standalone: ``_engine.delaunay_3d`` on the points as given (random order),
  then ``_engine.auto_label`` on its tetrahedra;
- in the closed pipeline (what ``seeds="auto"`` runs): ``ClosedComplex``
  numbers the points along the Morton curve before its Delaunay, and
  ``reconstruct(seeds="labelling")`` times its "labelling" stage
  (``auto_label`` on that numbering: neighbouring tetrahedra share cache
  lines, so it runs faster than standalone).

Usage::

    python benchmarks/bench_autolabel.py --points 1000000
"""

import argparse
import os
import time

import numpy as np


def noisy_sphere(n, sigma, seed=0):
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    return p * (1 + sigma * rng.normal(size=(n, 1)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--sigma", type=float, default=0.002)
    ap.add_argument("--threads", type=int, default=0, help="0: the engine's default")
    args = ap.parse_args(argv)
    from lexfilter import _engine
    p = noisy_sphere(args.points, args.sigma)
    print(f"{args.points} points, sigma {args.sigma}; load average {os.getloadavg()}")
    t0 = time.perf_counter()
    tets, nbrs, _, _, used = _engine.delaunay_3d(p, threads=args.threads)
    t_del = time.perf_counter() - t0
    t0 = time.perf_counter()
    r = _engine.auto_label(p, tets, nbrs, threads=args.threads)
    t_lab = time.perf_counter() - t0
    print(f"delaunay {t_del:.2f} s ({tets.shape[0]} tetrahedra, {used} thread(s)); "
          f"labelling {t_lab:.2f} s; ratio {t_lab / t_del:.2f}")
    print("labelling steps: " + ", ".join(f"{k} {v:.2f} s" for k, v in r["timings"].items()))
    print(f"seeds {r['inside_seeds']} inside / {r['outside_seeds']} outside, {r['uncertain']} "
          f"uncertain, {r['conflicts']} conflicts, vote {r['clusters_voted']} clusters in "
          f"{r['vote_iterations']} iterations; load average {os.getloadavg()}")
    del tets, nbrs, r
    c = _engine.ClosedComplex(p, threads=args.threads)
    c.reconstruct(seeds="labelling")
    st = dict(c.stage_timings())
    print(f"in the closed pipeline: delaunay stage {st['delaunay']:.2f} s; labelling stage "
          f"{st['labelling']:.2f} s; ratio {st['labelling'] / st['delaunay']:.2f}; "
          f"load average {os.getloadavg()}")


if __name__ == "__main__":
    main()
