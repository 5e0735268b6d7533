"""Benchmark of the quasilinear core fast paths against one np.argsort.

Not a test. For random 3D clouds (uniform in a cube, or a noisy sphere shell)
of 10^4, 10^5 and 10^6 points it builds the Delaunay dual graph and the
triangle order (not timed; cached as .npy under ``--cache``), then times, in
the same run:

- ``argsort``: one ``np.argsort`` of as many float64 keys as there are
  triangles (the reference unit; its cost is what the order itself costs);
- ``lmc``: :func:`lexicographic_min_cut` from the tetrahedron nearest the
  centre to the infinite vertex;
- ``lmc_multi``: the same with 16 sources and 16 sinks + the infinite vertex;
- ``cotree``: :func:`cotree_filling` of a cycle that bounds a cap of the
  boundary surface of a ball of tetrahedra;
- ``gather`` (reference for the slope only): ``keys[order]``, one random
  gather of as many float64 — the memory-hierarchy floor of any pass that
  visits the triangles in order.

Each time is the best of several runs (``--repeat`` at 1e5 points, scaled
by 1e5/n, at least 2; a first call on a tiny graph loads the C++ engine).
Prints a table, the ratios to argsort, the log-log slope of time against
size fitted over the sizes given, and last the issue-17 figure: the
union-find cut on the largest dual graph / one ``np.argsort`` of as many
keys (target <= 0.3 at 1M points).

Usage::

    python3 benchmarks/bench_core.py                 # 1e4, 1e5, 1e6
    python3 benchmarks/bench_core.py --quick         # 1e4, 1e5
    python3 benchmarks/bench_core.py --sizes 20000 200000 --cloud sphere
"""

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from lexfilter.geometry._delaunay import delaunay_3d  # noqa: E402
from lexfilter.geometry._dual import delaunay_dual_graph  # noqa: E402
from lexfilter.geometry._order import triangle_order  # noqa: E402
from lexfilter.core._cotree import cotree_filling  # noqa: E402
from lexfilter.core._lexmincut import lexicographic_min_cut  # noqa: E402


def make_cloud(n, kind, seed=0):
    rng = np.random.default_rng(seed)
    if kind == "cube":
        return rng.random((n, 3))
    if kind == "sphere":
        p = rng.normal(size=(n, 3))
        p /= np.linalg.norm(p, axis=1)[:, None]
        return p * (1.0 + 0.02 * rng.normal(size=(n, 1)))
    raise SystemExit(f"unknown --cloud {kind!r}")


def load_or_build(n, kind, cache, seed=0, log=print):
    """Points, tetrahedra, neighbours and the triangle order, cached as .npy."""
    os.makedirs(cache, exist_ok=True)
    stem = os.path.join(cache, f"{kind}_{n}_{seed}")
    names = ("points", "tets", "nbrs", "order")
    files = [f"{stem}_{x}.npy" for x in names]
    if all(os.path.exists(f) for f in files):
        pts, tets, nbrs, order = (np.load(f) for f in files)
        return pts, tets, nbrs, order
    pts = make_cloud(n, kind, seed)
    t0 = time.perf_counter()
    tz = delaunay_3d(pts, backend="qhull")
    log(f"  [setup] Delaunay of {n} points: {time.perf_counter() - t0:.1f} s, "
        f"{tz.tetrahedra.shape[0]} tetrahedra")
    dual = delaunay_dual_graph(tz.tetrahedra, tz.neighbors)
    t0 = time.perf_counter()
    order = triangle_order(pts, dual.triangles)
    log(f"  [setup] triangle order of {order.size} triangles: {time.perf_counter() - t0:.1f} s")
    for f, a in zip(files, (pts, tz.tetrahedra, tz.neighbors, order)):
        np.save(f, a)
    return pts, tz.tetrahedra, tz.neighbors, order



def best_of(fn, repeat):
    """(best wall time, best CPU time of this process, result) over `repeat` runs.

    CPU time is shown too because the benchmark machine may be shared: time
    slicing inflates wall time, not process time (cache contention inflates
    both).
    """
    best, best_cpu, out = np.inf, np.inf, None
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return (best, best_cpu), out


def blob_cap_cycle(pts, tets, dual, center, radius):
    """A cycle bounding a cap of the boundary surface of a ball of tetrahedra."""
    cen = pts[tets].mean(axis=1)
    inside = np.zeros(dual.n_dual_vertices, dtype=bool)
    inside[:-1] = np.einsum("ij,ij->i", cen - center, cen - center) < radius ** 2
    de = dual.dual_edges
    surface = inside[de[:, 0]] != inside[de[:, 1]]
    tri = dual.triangles[surface]
    cap = tri[pts[tri].mean(axis=1)[:, 2] > center[2]]
    e = np.concatenate([cap[:, [0, 1]], cap[:, [0, 2]], cap[:, [1, 2]]])
    u, c = np.unique(e, axis=0, return_counts=True)
    return u[c % 2 == 1]


def warm_up():
    edges = np.array([[0, 1], [1, 2], [0, 2], [2, 3]])
    lexicographic_min_cut(4, edges, [3, 0, 2, 1], [0], [3])
    tri = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
    cotree_filling(2, np.array([[0, 1]] * 4), tri, [0, 1, 2, 3], [[0, 1], [1, 2], [0, 2]])


def run_size(n, args):
    pts, tets, nbrs, order = load_or_build(n, args.cloud, args.cache)
    dual = delaunay_dual_graph(tets, nbrs)
    m = order.size
    rng = np.random.default_rng(12345)
    # small sizes are fast and noisy: more repeats there (30 at 1e4, 3 at 1e5, 2 at 1e6)
    repeat = max(2, min(50, args.repeat * 10**5 // n))
    keys = rng.random(m)
    t_sort, _ = best_of(lambda: np.argsort(keys), repeat)
    # the memory floor: one random gather of m float64 through the order
    t_gather, _ = best_of(lambda: keys[order], repeat)
    del keys
    center = pts.mean(axis=0)
    cen = pts[tets].mean(axis=1)
    src = int(np.argmin(np.einsum("ij,ij->i", cen - center, cen - center)))
    del cen
    nv, de, inf = dual.n_dual_vertices, dual.dual_edges, dual.infinite
    t_lmc, cut = best_of(lambda: lexicographic_min_cut(nv, de, order, src, inf), repeat)
    many = rng.choice(dual.n_tets, size=32, replace=False)
    sources, sinks = many[:16], np.r_[many[16:], inf]
    t_multi, cut_multi = best_of(
        lambda: lexicographic_min_cut(nv, de, order, sources, sinks), repeat)
    radius = 0.3 * (pts.max(axis=0) - pts.min(axis=0)).min()
    cycle = blob_cap_cycle(pts, tets, dual, center, radius)
    t_ct, (chain, info) = best_of(
        lambda: cotree_filling(nv, de, dual.triangles, order, cycle, return_info=True), repeat)
    times = dict(argsort=t_sort, gather=t_gather, lmc=t_lmc, multi=t_multi, cotree=t_ct)
    return dict(n=n, tets=dual.n_tets, tri=m, n_cut=cut.n_cut,
                **{k: v[0] for k, v in times.items()},
                **{k + "_cpu": v[1] for k, v in times.items()}, n_cut_multi=cut_multi.n_cut,
                cycle=cycle.shape[0], patch=int(chain.sum()), info=info)


def slope(xs, ys):
    if len(xs) < 2:
        return float("nan")
    return float(np.polyfit(np.log(xs), np.log(ys), 1)[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=None,
                    help="numbers of points (default 1e4 1e5 1e6)")
    ap.add_argument("--quick", action="store_true", help="sizes 1e4 and 1e5 only")
    ap.add_argument("--cloud", choices=("cube", "sphere"), default="cube")
    ap.add_argument("--repeat", type=int, default=3,
                    help="best of this many runs at 1e5 points, scaled by 1e5/n (at least 2)")
    ap.add_argument("--cache", default="/tmp/lexfilter_bench",
                    help="directory for cached triangulations and orders (.npy)")
    args = ap.parse_args(argv)
    sizes = args.sizes or ([10**4, 10**5] if args.quick else [10**4, 10**5, 10**6])
    warm_up()
    rows = []
    for n in sizes:
        print(f"n = {n} ...", flush=True)
        rows.append(run_size(n, args))
    print()
    print(f"cloud: {args.cloud}; times in seconds, best of max(2, {args.repeat}e5/n) runs; "
          f"ratio = time / argsort of the same number of float64 keys")
    hdr = (f"{'points':>9} {'tets':>9} {'triangles':>10} {'argsort':>8} {'lmc':>7} "
           f"{'ratio':>6} {'lmc16x17':>8} {'ratio':>6} {'cotree':>7} {'ratio':>6}")
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        print(f"{r['n']:>9} {r['tets']:>9} {r['tri']:>10} {r['argsort']:>8.3f} "
              f"{r['lmc']:>7.3f} {r['lmc'] / r['argsort']:>6.2f} {r['multi']:>8.3f} "
              f"{r['multi'] / r['argsort']:>6.2f} {r['cotree']:>7.3f} "
              f"{r['cotree'] / r['argsort']:>6.2f}")
    print()
    print("the same, CPU time of the process (robust to a busy machine):")
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        a = r["argsort_cpu"]
        print(f"{r['n']:>9} {r['tets']:>9} {r['tri']:>10} {a:>8.3f} "
              f"{r['lmc_cpu']:>7.3f} {r['lmc_cpu'] / a:>6.2f} {r['multi_cpu']:>8.3f} "
              f"{r['multi_cpu'] / a:>6.2f} {r['cotree_cpu']:>7.3f} {r['cotree_cpu'] / a:>6.2f}")
    print()
    for r in rows:
        i = r["info"]
        print(f"{r['n']:>9}: cut {r['n_cut']} (multi {r['n_cut_multi']}) triangles; "
              f"cycle {r['cycle']} edges -> patch {r['patch']} triangles; peeled "
              f"{i.n_peeled}/{i.n_cotree}, fallback {i.fallback}")
    xs = [r["tri"] for r in rows]
    print()
    for suffix, what in (("", "wall"), ("_cpu", "CPU")):
        print(f"log-log slope of {what} time vs number of triangles: " + ", ".join(
            f"{k} {slope(xs, [r[k + suffix] for r in rows]):.3f}"
            for k in ("argsort", "gather", "lmc", "multi", "cotree")))
    print("per triangle (ns, wall): " + "; ".join(
        f"{r['n']}: argsort {1e9 * r['argsort'] / r['tri']:.0f}, gather "
        f"{1e9 * r['gather'] / r['tri']:.0f}, lmc {1e9 * r['lmc'] / r['tri']:.0f}, cotree "
        f"{1e9 * r['cotree'] / r['tri']:.0f}" for r in rows))
    print("targets at 1e6: lmc <= 1.5x argsort, cotree <= 3.0x argsort, slope <= 1.15")
    big = rows[-1]
    print(f"the union-find cut on a {big['n']}-point dual graph ({big['tri']} edges) / one "
          f"np.argsort of the same number of keys: {big['lmc'] / big['argsort']:.3f} wall, "
          f"{big['lmc_cpu'] / big['argsort_cpu']:.3f} CPU (issue 17 target at 1M: <= 0.3)")


if __name__ == "__main__":
    if "--cache-only" in sys.argv:
        for size in (10**4, 10**5, 10**6):
            load_or_build(size, "cube", "/tmp/lexfilter_bench")
    else:
        main()
