"""Re-seeding cost on one Reconstructor: first run (with Delaunay) vs a re-run with new seeds.

Issue 6 target: a re-run with new seeds costs at most 0.1 of the first run
(the Delaunay, dual graph, order and orientation are kept; only the seed
location, the union-find cut or the co-tree filling rerun)::

    PYTHONPATH=. python3 benchmarks/bench_reseed.py            # 1M points, ~1 min, ~3 GB
    PYTHONPATH=. python3 benchmarks/bench_reseed.py --n 100000

The cloud is a noisy unit sphere (Gaussian radial noise, sigma 0.002).
"""

import argparse
import time

import numpy as np

from lexfilter import Reconstructor
from _clouds import noisy_sphere


def ring(points, height, k=12):
    """k cloud vertices around the horizontal circle at `height`, in order, closed."""
    from scipy.spatial import cKDTree

    r = np.sqrt(1 - height ** 2)
    a = 2 * np.pi * np.arange(k) / k
    _, idx = cKDTree(points).query(np.c_[r * np.cos(a), r * np.sin(a), np.full(k, height)])
    return np.r_[idx, idx[:1]]


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--backend", default="auto")
    ap.add_argument("--no-open", action="store_true", help="skip the open patch")
    args = ap.parse_args(argv)

    pts = noisy_sphere(args.n)
    print(f"noisy sphere, {args.n} points, backend={args.backend}")
    rec = Reconstructor(pts, backend=args.backend)
    first, t_first = timed(lambda: rec.closed(inside=[[0.0, 0.0, 0.0]]))
    print(f"closed, first run (Delaunay + dual + order + orientation + cut): {t_first:8.2f} s  "
          f"[{rec.tetrahedralization.backend}; "
          + ", ".join(f"{k} {v:.2f}" for k, v in first.info.timings.items()) + "]")
    print(f"  {first.faces.shape[0]} faces, watertight={first.topology.watertight}, "
          f"genus={first.topology.genus}")
    second, t_again = timed(lambda: rec.closed(inside=[[0.2, -0.1, 0.3], [-0.3, 0.2, 0.0]],
                                               outside=[[0.0, 0.0, 1.5]]))
    print(f"closed, re-run with new seeds:                                 {t_again:8.2f} s  ["
          + ", ".join(f"{k} {v:.2f}" for k, v in second.info.timings.items()) + "]")
    print(f"  {second.faces.shape[0]} faces, watertight={second.topology.watertight}")
    print(f"closed re-run / first run = {t_again / t_first:.3f}  (target <= 0.1)")
    if args.no_open:
        return
    o1, t_o1 = timed(lambda: rec.open(ring(pts, 0.0)))
    print(f"open, first run on the same Reconstructor (filling only):      {t_o1:8.2f} s  ["
          + ", ".join(f"{k} {v:.2f}" for k, v in o1.info.timings.items()) + "]")
    print(f"  {o1.faces.shape[0]} faces, boundary loops={o1.topology.boundary_loops}, "
          f"routed segments={len(o1.routed_segments)}")
    o2, t_o2 = timed(lambda: rec.open(ring(pts, 0.5)))
    print(f"open, re-run with a new boundary:                              {t_o2:8.2f} s  ["
          + ", ".join(f"{k} {v:.2f}" for k, v in o2.info.timings.items()) + "]")
    print(f"  {o2.faces.shape[0]} faces, boundary loops={o2.topology.boundary_loops}")
    print(f"open re-run / closed first run = {t_o2 / t_first:.3f}; "
          f"open re-run / open first run = {t_o2 / t_o1:.3f}")


if __name__ == "__main__":
    main()
