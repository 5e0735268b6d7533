"""The paper's Algorithms 1-2 on a Delaunay boundary matrix: engine against the reference.

Not a test. For a uniform random cloud of ``--points`` points, builds ∂3 of
its Delaunay complex (rows: triangles in the §1 order, columns: tetrahedra),
then times in one run, best of ``--repeat``:

- ``reduce``: :func:`reduce_boundary_matrix` with V (Algorithm 1), the C++
  engine (``method="fast"``) and the plain-Python reference on sets;
- ``total``: :func:`total_reduction` (Algorithm 2) of a random 50-triangle chain.

Both must return the same arrays (checked here); prints the times and the
ratio reference / engine.

Usage::

    python3 benchmarks/bench_reduction.py --points 3000
"""

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from scipy.spatial import Delaunay  # noqa: E402

from lexfilter.core._reduction import reduce_boundary_matrix, total_reduction  # noqa: E402
from lexfilter.core._z2 import boundary_matrix  # noqa: E402
from lexfilter.geometry import triangle_order  # noqa: E402


def _best(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--points", type=int, default=3000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    p = rng.random((args.points, 3))
    tets = np.sort(Delaunay(p).simplices, axis=1)
    tri = np.unique(np.sort(np.concatenate([tets[:, [0, 1, 2]], tets[:, [0, 1, 3]],
                                            tets[:, [0, 2, 3]], tets[:, [1, 2, 3]]]), axis=1),
                    axis=0)
    matrix = boundary_matrix(tri, tets, triangle_order(p, tri))
    chain = np.zeros(matrix.n_rows, dtype=bool)
    chain[rng.integers(0, matrix.n_rows, 50)] = True
    print(f"{args.points} points: boundary matrix {matrix.n_rows} x {matrix.n_cols}")
    times = {}
    results = {}
    for method in ("fast", "reference"):
        t_red, red = _best(lambda: reduce_boundary_matrix(matrix, track_v=True, method=method),
                           args.repeat)
        t_tot, out = _best(lambda: total_reduction(chain, red, method=method), args.repeat)
        times[method] = (t_red, t_tot)
        results[method] = (red, out)
        print(f"  {method:9s} reduce (with V) {t_red:9.4f} s   total_reduction {t_tot:9.5f} s")
    (a, ca), (b, cb) = results["fast"], results["reference"]
    same = all(np.array_equal(x, y) for x, y in [
        (a.R.indptr, b.R.indptr), (a.R.indices, b.R.indices), (a.V.indptr, b.V.indptr),
        (a.V.indices, b.V.indices), (a.low, b.low), (ca, cb)])
    print(f"  identical results: {same}")
    print(f"  reference / engine: reduce {times['reference'][0] / times['fast'][0]:.0f}x, "
          f"total_reduction {times['reference'][1] / times['fast'][1]:.0f}x")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
