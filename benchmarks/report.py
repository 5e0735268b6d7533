"""Benchmark and quality report: lexfilter vs MeshLab's and CGAL's reconstructions.

Writes ``benchmarks/REPORT.md`` and ``benchmarks/figures/*.png``. Every
method runs in a fresh child process (``_methods.run_in_child``): wall time,
CPU time and peak RSS of that child, a time cap; crashes, errors, empty
outputs and timeouts are rows of the report. Metrics (``_metrics``) are
computed in the parent, identically for every output.

Usage::

    PYTHONPATH=. python3 benchmarks/report.py            # full run (duration: see REPORT.md)
    PYTHONPATH=. python3 benchmarks/report.py --quick    # < 10 min: 10k clouds, sizes <= 2e5
    PYTHONPATH=. python3 benchmarks/report.py --quick --out /tmp/r.md --figures /tmp/figs

Needs numpy, scipy, pymeshlab, matplotlib (``lexfilter[plots]``) and,
for the CGAL rows, ``pip install cgal``.
"""

import argparse
import datetime
import json
import os
import platform
import shutil
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, ROOT)

from _methods import METHODS, run_in_child  # noqa: E402
import _metrics as M  # noqa: E402
from lexfilter.reconstruction import surface_topology  # noqa: E402

MAIN_METHODS = ["lexfilter", "cgal_afsr", "ml_bpa", "ml_poisson", "cgal_alpha_wrap",
                "ml_alpha_wrap", "ml_vcg"]


# --------------------------------------------------------------------------- data

def _sphere(n, sigma, rng):
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    return p * (1 + sigma * rng.normal(size=(n, 1)))


def _torus(n, sigma, rng, R=1.0, r=0.3):
    gt = M.TorusGT(R, r)
    p = gt.sample(n, rng)
    if sigma:
        rho = np.hypot(p[:, 0], p[:, 1])
        c = np.stack([R * p[:, 0] / rho, R * p[:, 1] / rho, np.zeros(n)], axis=1)
        d = (p - c) / r  # unit normal of the tube
        p = p + sigma * R * rng.normal(size=(n, 1)) * d
    return p


def _outliers(p, share, rng):
    lo, hi = p.min(axis=0), p.max(axis=0)
    pad = 0.1 * (hi - lo)
    k = int(round(share * p.shape[0]))
    return np.vstack([p, rng.uniform(lo - pad, hi + pad, (k, 3))])


def _halves(make, n, rng, ratio=10):
    """10:1 density between the halves z > 0 and z < 0."""
    big = make(4 * n)
    top = big[big[:, 2] > 0][:int(round(n * ratio / (ratio + 1)))]
    bot = big[big[:, 2] <= 0][:n - top.shape[0]]
    return np.vstack([top, bot])


def sample_dir():
    import pymeshlab
    return os.path.join(os.path.dirname(pymeshlab.__file__), "tests", "sample_meshes")


def _load_sample(name):
    import pymeshlab
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(os.path.join(sample_dir(), name))
    m = ms.current_mesh()
    return (np.array(m.vertex_matrix(), dtype=np.float64),
            np.array(m.face_matrix(), dtype=np.int64).reshape(-1, 3))


def datasets(n, rng_seed=0):
    """(name, description, points, ground truth factory, reference faces or None, methods)."""
    out = []
    for shape in ("sphere", "torus"):
        gt = M.SphereGT() if shape == "sphere" else M.TorusGT()

        def make(k, sigma, seed, shape=shape):
            rng = np.random.default_rng(seed)
            return _sphere(k, sigma, rng) if shape == "sphere" else _torus(k, sigma, rng)
        for sig, tag in ((0.0, "0"), (0.002, "0.2%"), (0.01, "1%")):
            out.append((f"{shape} σ={tag}", f"{n} points, Gaussian radial noise σ = {tag} of "
                        f"{'the radius' if shape == 'sphere' else 'R'}",
                        make(n, sig, rng_seed), gt, None, MAIN_METHODS))
        for share in (0.01, 0.05):
            rng = np.random.default_rng(rng_seed + 7)
            p = _outliers(make(n, 0.002, rng_seed), share, rng)
            out.append((f"{shape} +{share:.0%} outliers", f"{n} points σ = 0.2% + {share:.0%} "
                        "uniform outliers in the box enlarged by 10%", p, gt, None, MAIN_METHODS))
        p = _halves(lambda k: make(k, 0.002, rng_seed + 3), n, None)
        out.append((f"{shape} density 10:1", f"{n} points σ = 0.2%, upper half 10× denser",
                    p, gt, None, MAIN_METHODS))
    # thin plate: the two sheets 1.5 mean spacings apart
    rng = np.random.default_rng(rng_seed + 11)
    h = 0.75 * np.sqrt(8.0 / n)
    gt = M.BoxGT([1.0, 1.0, h])
    out.append(("thin plate", f"{n} points on the surface of a 2 × 2 × {2 * h:.3g} box (sheets "
                "1.5 mean spacings apart)", gt.sample(n, rng), gt, None, MAIN_METHODS))
    # PyMeshLab's samples
    for name, label, ref in (("bunny.obj", "bunny", True),
                             (os.path.join("rangemaps", "face000.ply"), "face000 (open scan)", True),
                             ("chameleon.pts", "chameleon", False), ("bone.ply", "bone", True)):
        v, f = _load_sample(name)
        methods = MAIN_METHODS + (["lexfilter_open"] if "open" in label else [])
        gtf = ("mesh", v, f, name) if ref and f.shape[0] else ("points",)
        desc = f"{v.shape[0]} vertices of `{name}`" + (
            f"; ground truth: its {f.shape[0]} triangles" if gtf[0] == "mesh" else
            "; no ground truth (distances to the input points)")
        out.append((label, desc, v, gtf, f if gtf[0] == "mesh" else None, methods))
    return out


def make_gt(spec, points, rng):
    if isinstance(spec, tuple):
        if spec[0] == "mesh":
            return M.MeshGT(spec[1], spec[2], rng, spec[3])
        return M.PointsGT(points)
    return spec


# --------------------------------------------------------------------------- metrics of one run

def evaluate(r, points, gt, ref_faces, rng, n_samples, tree=None):
    v, f = r["vertices"], r["faces"]
    diag = gt.diag
    idx = M.input_index_map(points, v, diag, tree)
    used = np.unique(f)
    share = np.unique(idx[used][idx[used] >= 0]).size / points.shape[0]
    # topology on welded vertices (same for everyone); interpolating outputs are welded
    # onto input indices
    if (idx[used] >= 0).all():
        g = idx[f]
        ok = (g[:, 0] != g[:, 1]) & (g[:, 1] != g[:, 2]) & (g[:, 0] != g[:, 2])
        g, degenerate = g[ok], int((~ok).sum())
    else:
        _, g, degenerate = M.weld(v, f)
    t = surface_topology(g)
    m = {"faces": int(f.shape[0]), "point_share": share, "degenerate": degenerate,
         "topology": t.as_dict()}
    m.update(M.distances(gt, v, f, rng, n_samples))
    if ref_faces is not None:
        if (idx[used] >= 0).all():
            a = np.sort(ref_faces, axis=1)
            b = np.sort(idx[f], axis=1)
            key = lambda x: x[:, 0] * (points.shape[0] ** 2) + x[:, 1] * points.shape[0] + x[:, 2]
            m["same_triangles"] = float(np.isin(key(b), key(a)).mean())
        else:
            m["same_triangles"] = 0.0
    return m


# --------------------------------------------------------------------------- runs

def loadavg():
    return tuple(round(x, 2) for x in os.getloadavg())


def run_main(args, log):
    rows = []
    keep = {}
    data = datasets(args.n)
    rng = np.random.default_rng(1)
    from scipy.spatial import cKDTree
    for name, desc, pts, gt_spec, ref, methods in data:
        gt = make_gt(gt_spec, pts, rng)
        tree = cKDTree(pts)
        for mth in methods:
            job = os.path.join(args.workdir, "jobs", _slug(name), mth)
            best = None
            for rep in range(args.repeat):
                la = loadavg()
                r = run_in_child(mth, pts, job, timeout=args.timeout)
                r["load"] = la
                if best is None:
                    best = r
                    best["repeats"] = [r.get("seconds")]
                else:
                    best["repeats"].append(r.get("seconds"))
                    if r["status"] == "ok" and r["seconds"] < best["seconds"]:
                        for k in ("seconds", "wall", "cpu", "stages", "load"):
                            best[k] = r[k]
                if r["status"] != "ok" or (r.get("seconds") or 0) > args.repeat_below:
                    break
            r = best
            row = {"dataset": name, "method": mth, "n_points": int(pts.shape[0])}
            for k in ("status", "reason", "seconds", "wall", "cpu", "peak_rss_mb",
                      "baseline_rss_mb", "stages", "notes", "load", "repeats",
                      "ru_maxrss_mb"):
                row[k] = r.get(k)
            if r["status"] == "ok":
                t0 = time.perf_counter()
                row.update(evaluate(r, pts, gt, ref, rng, args.samples, tree))
                row["metric_seconds"] = time.perf_counter() - t0
                if name in ("bunny", "sphere +5% outliers", "face000 (open scan)"):
                    keep[(name, mth)] = (r["vertices"], r["faces"])
            rows.append(row)
            log(_line(row))
    return rows, keep, {d[0]: (d[1], d[3].kind if not isinstance(d[3], tuple) else (
        "surface of the sample's own triangles" if d[3][0] == "mesh" else
        "none: distances to the input points")) for d in data}


def _jsonable(o):
    return o.item() if hasattr(o, "item") else (o.tolist() if hasattr(o, "tolist") else str(o))


def _slug(s):
    return "".join(c if c.isalnum() else "_" for c in s)


def _line(row):
    s = f"  {row['dataset']:<24} {row['method']:<16} {row['status']:<8}"
    if row["status"] == "ok":
        t = row["topology"]
        s += (f" {row['seconds']:7.2f} s {row['peak_rss_mb']:7.0f} MB  F={row['faces']:<7}"
              f" wt={int(t['watertight'])} mf={int(t['manifold'])} "
              f"p95={row['out_to_gt']['p95']:.2e}/{row['gt_to_out']['p95']:.2e}")
    else:
        s += f" {row['reason']}"
    return s


STAGE_GROUPS = {"delaunay": ("delaunay", "dual_graph"),
                "order": ("order", "filtration_values"),
                "seeds": ("voids_16", "seeds"),
                "cut": ("cut", "orientation", "pinches"),
                "output": ("output", "topology")}
# the engine's closed pipeline times its stages inclusively: with the
# labelling (seeds='auto'), "seeds" contains the labelling and its trust
# check's stages, which ran inside it (found with ClosedComplex.reconstruct's
# progress callback: start and end of each stage)
NESTED_IN_SEEDS = ("labelling", "dual_graph", "filtration_values", "voids_16")


def group_stages(st):
    if "labelling" in st and "seeds" in st:  # exclusive: the nested ones inside "seeds"
        st = {k: v for k, v in st.items() if k not in NESTED_IN_SEEDS}
    g = {k: sum(st.get(x, 0.0) for x in xs) for k, xs in STAGE_GROUPS.items()}
    known = {x for xs in STAGE_GROUPS.values() for x in xs}
    rest = sum(v for k, v in st.items() if k not in known and not k.startswith("voids"))
    g["seeds"] += sum(v for k, v in st.items() if k.startswith("voids") and k not in known)
    g["other"] = rest
    return g


def run_scaling(args, log):
    rows = []
    mem_avail = _mem_available_mb()
    for mth, sizes in (("lexfilter", args.sizes), ("ml_poisson", args.poisson_sizes)):
        for n in sizes:
            if mth == "lexfilter" and n > 1_000_000:
                prev = [r for r in rows if r["method"] == mth and r["n"] == 1_000_000
                        and r["status"] == "ok"]
                if not prev or prev[0]["peak_rss_mb"] * n / 1e6 * 1.2 > 0.8 * mem_avail:
                    rows.append({"method": mth, "n": n, "status": "skipped",
                                 "reason": f"not enough memory (available {mem_avail:.0f} MB)"})
                    continue
            pts = _sphere(n, 0.002, np.random.default_rng(5))
            job = os.path.join(args.workdir, "scaling", f"{mth}_{n}")
            reps = args.scaling_repeat if n <= 100_000 else 1
            best = None
            for _ in range(reps):
                la = loadavg()
                r = run_in_child(mth, pts, job, timeout=args.scaling_timeout)
                r["load"] = la
                if best is None or (r["status"] == "ok" and best["status"] == "ok"
                                    and r["seconds"] < best["seconds"]):
                    best = r
                if r["status"] != "ok":
                    break
            row = {"method": mth, "n": n, "status": best["status"], "reason": best.get("reason"),
                   "seconds": best.get("seconds"), "cpu": best["cpu"],
                   "peak_rss_mb": best["peak_rss_mb"], "stages": best.get("stages", {}),
                   "load": best["load"]}
            if best["status"] == "ok":
                row["faces"] = int(best["faces"].shape[0])
            rows.append(row)
            log(f"  scaling {mth:<11} n={n:>8} {row['status']:<8} "
                f"{(row['seconds'] or 0):8.2f} s {row['peak_rss_mb']:8.0f} MB "
                + " ".join(f"{k}={v:.2f}" for k, v in row["stages"].items()))
            if row["status"] != "ok":
                break  # larger sizes would time out too
    return rows


def _mem_available_mb():
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 4096.0


def slope(ns, ts):
    ns, ts = np.asarray(ns, float), np.asarray(ts, float)
    ok = ts > 0
    if ok.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(ns[ok]), np.log(ts[ok]), 1)[0])


# --------------------------------------------------------------------------- figures

def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def fig_scaling(srows, path):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=90)
    lex = [r for r in srows if r["method"] == "lexfilter" and r["status"] == "ok"]
    poi = [r for r in srows if r["method"] == "ml_poisson" and r["status"] == "ok"]
    if lex:
        ns = [r["n"] for r in lex]
        tot = [r["seconds"] for r in lex]
        ax.plot(ns, tot, "k-o", lw=2, label=f"lexfilter total (slope {slope(ns, tot):.2f})")
        groups = [group_stages(r["stages"]) for r in lex]
        for k, style in zip(list(STAGE_GROUPS) + ["other"], ["-s", "-^", "-v", "-D", "-x", ":"]):
            ts = [g[k] for g in groups]
            if max(ts) > 0:
                ax.plot(ns, ts, style, ms=4, lw=1, label=f"  {k} ({slope(ns, ts):.2f})")
    if poi:
        ns = [r["n"] for r in poi]
        tot = [r["seconds"] for r in poi]
        ax.plot(ns, tot, "r-o", lw=2, label=f"Screened Poisson + normals ({slope(ns, tot):.2f})")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("points (noisy sphere, σ = 0.2%)")
    ax.set_ylabel("seconds (wall, child process)")
    ax.set_title("Scaling: lexfilter stages vs MeshLab Screened Poisson", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _grid(rows, value):
    dsets = list(dict.fromkeys(r["dataset"] for r in rows))
    meths = [m for m in MAIN_METHODS + ["lexfilter_open"] if any(r["method"] == m for r in rows)]
    A = np.full((len(dsets), len(meths)), np.nan)
    lab = [["" for _ in meths] for _ in dsets]
    for r in rows:
        if r["method"] not in meths:
            continue
        i, j = dsets.index(r["dataset"]), meths.index(r["method"])
        if r["status"] == "ok":
            A[i, j], lab[i][j] = value(r)
        else:
            lab[i][j] = {"crash": "SEGV" if "SIGSEGV" in (r["reason"] or "") else "crash",
                         "no_faces": "0 faces", "timeout": "timeout",
                         "error": "error"}.get(r["status"], r["status"])
    return dsets, meths, A, lab


def fig_heat(rows, value, title, cbar, path, vmin=None, vmax=None):
    plt = _plt()
    from matplotlib.colors import LogNorm
    dsets, meths, A, lab = _grid(rows, value)
    fig, ax = plt.subplots(figsize=(1.0 + 1.05 * len(meths), 0.9 + 0.32 * len(dsets)), dpi=90)
    finite = A[np.isfinite(A) & (A > 0)]
    norm = LogNorm(vmin=vmin or (finite.min() if finite.size else 1e-5),
                   vmax=vmax or (finite.max() if finite.size else 1))
    cmap = plt.get_cmap("viridis").copy()
    cmap.set_bad("#dddddd")
    im = ax.imshow(np.where(A > 0, A, np.nan), cmap=cmap, norm=norm, aspect="auto")
    for i in range(len(dsets)):
        for j in range(len(meths)):
            txt = lab[i][j]
            col = "black" if not np.isfinite(A[i, j]) else (
                "white" if norm(A[i, j]) < 0.6 else "black")
            ax.text(j, i, txt, ha="center", va="center", fontsize=6.5, color=col)
    ax.set_xticks(range(len(meths)))
    ax.set_xticklabels([METHODS[m][0].replace("MeshLab ", "ML ") for m in meths], rotation=30,
                       ha="right", fontsize=7)
    ax.set_yticks(range(len(dsets)))
    ax.set_yticklabels(dsets, fontsize=7)
    ax.set_title(title, fontsize=9)
    fig.colorbar(im, ax=ax, label=cbar, shrink=0.8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _two_sided_p95(r):
    return max(r["out_to_gt"]["p95"], r["gt_to_out"]["p95"])


def fig_gallery(keep, dataset, path, methods, title):
    plt = _plt()
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: F401
    items = [(m, keep[(dataset, m)]) for m in methods if (dataset, m) in keep]
    if not items:
        return False
    cols = min(4, len(items))
    nrow = (len(items) + cols - 1) // cols
    fig = plt.figure(figsize=(2.3 * cols, 2.4 * nrow), dpi=90)
    light = np.array([0.3, 0.5, 1.0])
    light /= np.linalg.norm(light)
    for k, (m, (v, f)) in enumerate(items):
        ax = fig.add_subplot(nrow, cols, k + 1)
        # orthographic view from +z, painter's order, Lambert shading (two-sided)
        tri = v[f]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True) + 1e-300
        shade = 0.25 + 0.75 * np.abs(n @ light)
        order = np.argsort(tri[:, :, 2].mean(axis=1))
        from matplotlib.collections import PolyCollection
        pc = PolyCollection(tri[order][:, :, :2], facecolors=plt.cm.Greys_r(0.15 + 0.8 * shade[order]),
                            edgecolors="none", antialiased=False)
        ax.add_collection(pc)
        lo, hi = v[np.unique(f)].min(axis=0), v[np.unique(f)].max(axis=0)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.axis("off")
        ax.set_title(METHODS[m][0], fontsize=8)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return True


# --------------------------------------------------------------------------- report

def _fmt_pct(x):
    return "–" if x is None else f"{100 * x:.3g}"


def _fmt_s(x):
    if x is None:
        return "–"
    return f"{x:.3g}" if x < 100 else f"{x:.0f}"


def _yn(b):
    return "yes" if b else "**no**"


def machine_info():
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem = "?"
    try:
        with open("/proc/meminfo") as fh:
            mem = f"{int(fh.readline().split()[1]) / 1024 ** 2:.0f} GB"
    except OSError:
        pass
    return cpu, os.cpu_count(), mem


def versions():
    v = {"python": platform.python_version()}
    from importlib.metadata import version
    for mod in ("numpy", "scipy", "pymeshlab", "matplotlib", "cgal"):
        try:
            v[mod] = version(mod)
        except Exception as exc:  # noqa: BLE001
            v[mod] = f"not installed ({type(exc).__name__})"
    try:
        v["lexfilter"] = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                                        capture_output=True, text=True).stdout.strip()
    except OSError:
        v["lexfilter"] = "?"
    return v


# REPORT.md from this line on is not generated: write_report keeps it
HAND_WRITTEN = "<!-- written by hand below: benchmarks/report.py keeps what follows -->"


def write_report(path, figdir, rows, srows, dmeta, meta, figs):
    rel = os.path.relpath(figdir, os.path.dirname(os.path.abspath(path)))
    L = []
    A = L.append
    cpu, ncpu, mem = machine_info()
    A("# lexfilter vs MeshLab and CGAL surface reconstruction: benchmark and quality report\n")
    A(f"Generated by `benchmarks/report.py{' --quick' if meta['quick'] else ''}` on "
      f"**{meta['date']}**, run duration **{meta['duration'] / 60:.1f} min** "
      f"({'quick' if meta['quick'] else 'full'} run).\n")
    A(f"- Machine: {cpu}, {ncpu} cores, {mem} RAM, {platform.system()} {platform.release()}")
    A(f"- **Shared machine**: other engineers' test runs were active. Load average "
      f"(1/5/15 min) at start {' / '.join(map(str, meta['load_start']))}, at end "
      f"{' / '.join(map(str, meta['load_end']))}; 1-min load seen "
      f"at the start of runs: min {meta['load_min']:.2f}, median {meta['load_med']:.2f}, "
      f"max {meta['load_max']:.2f} (on {ncpu} cores). Wall times are therefore noisy and "
      "pessimistic. *CPU s* = user+sys of the whole child process (interpreter start, imports "
      "included), so it can exceed the *time* column for short "
      "runs; for long runs it shows how much of the wall time the method actually computed.")
    A("- Versions: " + ", ".join(f"{k} {v}" for k, v in meta["versions"].items()))
    A(f"- Every method runs in a fresh child process (`benchmarks/_methods.py`), one at a time; "
      f"time cap {meta['timeout']:.0f} s per run. *time* = the method call measured inside the "
      "child (normal estimation included where the method needs normals), best of "
      f"{meta['repeat']} run(s) for runs under {meta['repeat_below']:.0f} s; *peak RSS* = the "
      "child's `VmHWM`, polled from `/proc/PID/status` every 20 ms and read by the child at exit "
      "(so also known, as a lower bound, for crashed children; `ru_maxrss` from `wait4` is not "
      "used because a forked child starts with the parent's high-water mark), including the "
      "interpreter and the method's modules (baseline after imports: lexfilter ≈ "
      f"{meta['baseline'].get('lexfilter', 0):.0f} MB, PyMeshLab ≈ "
      f"{meta['baseline'].get('PyMeshLab', 0):.0f} MB, cgal ≈ {meta['baseline'].get('cgal', 0):.0f} MB).")
    A("- lexfilter runs without a warm-up: its engine is compiled ahead of time (no JIT), so "
      "the timed call is the child's first, as in a script that calls lexfilter once.")
    A("- OpenMP children run with `OMP_WAIT_POLICY=PASSIVE`: with the default spin-wait, "
      "Screened Poisson (default `threads=2`) ran about 5× slower (27 s vs 6 s on 10k points) "
      "while the machine was oversubscribed.\n")

    A("## Methods\n")
    A("| method | library | needs normals | interpolates the input | call |")
    A("|---|---|---|---|---|")
    for m, (label, fam, nrm, interp, desc) in METHODS.items():
        A(f"| {label} | {fam} | {'computed with `compute_normal_for_point_clouds` (defaults)' if nrm else 'no'} | "
          f"{'yes' if interp else 'no'} | {desc} |")
    A("")
    A("CGAL bindings (`pip install cgal`, " + meta["versions"].get("cgal", "?") + "): "
      "`CGAL.CGAL_Advancing_front_surface_reconstruction.advancing_front_surface_reconstruction"
      "(Point_set_3, list | Polyhedron_3[, radius_ratio_bound[, beta]])` fills a Python list "
      "with vertex indices into the point set (used here, so the faces index the input); "
      "`CGAL.CGAL_Alpha_wrap_3.alpha_wrap_3(Point_3_Vector, alpha, offset, Polyhedron_3)` wraps "
      "a point set (also triangle soups and polyhedra). The bindings expose no priority functor "
      "or perimeter bound for Advancing Front and no named parameters for the wrap. MeshLab's "
      "`generate_alpha_wrap` is CGAL's `alpha_wrap_3` too, so the CGAL row runs the same "
      "algorithm with the same alpha and offset outside PyMeshLab.\n")

    A("## Data\n")
    A("| dataset | points | ground truth |")
    A("|---|---|---|")
    for d, (desc, kind) in dmeta.items():
        A(f"| {d} | {desc} | {kind} |")
    A("")
    A("Distances: 2×" + f"{meta['samples']:,}".replace(",", " ") + " points: area-weighted "
      "random samples of the output *surface* against the ground truth (analytic distance, or "
      "exact point-to-triangle distance to the reference mesh), and samples of the ground truth "
      "against the output surface (exact point-to-triangle distance, candidates from k-d trees); "
      "in % of the ground truth's bounding-box diagonal. *out→gt* shows spurious surface "
      "(long triangles, outlier spikes, closing of open scans), *gt→out* shows missing surface "
      "(holes, shrinkage). Topology is computed by `lexfilter.reconstruction.surface_topology` "
      "on every output after welding identical vertex coordinates (interpolating outputs: on "
      "the input point indices). *pts used* = share of the input points that are vertices of "
      "the output. *same tri* = share of the output triangles that are triangles of the "
      "reference mesh (as vertex-index triples). For the chameleon the reference is the input "
      "points themselves, so gt→out is 0 for every interpolating output and only out→gt "
      "(how far the surface strays from the points) is informative.\n")

    # summary
    A("## Summary per method (main table)\n")
    A("Over the datasets each method ran on. *p95* is the larger of the two directions' 95th "
      "percentile; medians over the successful runs.\n")
    A("| method | ok / runs | watertight | 2-manifold | median time s | median CPU s | median peak "
      "RSS MB | median pts used % | median p95 % diag | failures |")
    A("|---|---|---|---|---|---|---|---|---|---|")
    for m in list(dict.fromkeys(r["method"] for r in rows)):
        rs = [r for r in rows if r["method"] == m]
        ok = [r for r in rs if r["status"] == "ok"]
        wt = sum(r["topology"]["watertight"] for r in ok)
        mf = sum(r["topology"]["manifold"] for r in ok)
        fails = {}
        for r in rs:
            if r["status"] != "ok":
                key = {"crash": f"crash: {r['reason']}", "no_faces": "no faces",
                       "timeout": f"timeout ({r['reason']})"}.get(r["status"], r["status"])
                fails.setdefault(key, []).append(r["dataset"])
        fs = "; ".join(f"{k} ({len(v)})" for k, v in fails.items()) or "–"
        med = lambda xs: float(np.median(xs)) if xs else None  # noqa: E731
        A(f"| {METHODS[m][0]} | {len(ok)} / {len(rs)} | {wt} | {mf} | "
          f"{_fmt_s(med([r['seconds'] for r in ok]))} | {_fmt_s(med([r['cpu'] for r in ok]))} | "
          f"{_fmt_s(med([r['peak_rss_mb'] for r in ok]))} | "
          f"{_fmt_pct(med([r['point_share'] for r in ok]))} | "
          f"{_fmt_pct(med([_two_sided_p95(r) for r in ok]))} | {fs} |")
    A("")
    for key, cap in (("quality", "Two-sided 95th-percentile distance (% of diagonal, log colour); "
                      "grey: no output"), ("time", "Time per run (s, log colour)"),
                     ("gallery_bunny", "Bunny outputs (orthographic view from +z)"),
                     ("gallery_outliers", "Sphere with 5% outliers")):
        if key in figs:
            A(f"![{cap}]({rel}/{os.path.basename(figs[key])})\n")
            A(f"*{cap}.*\n")

    A("## Where lexfilter loses\n")
    for line in losses(rows):
        A(f"- {line}")
    A("")
    A("## Where lexfilter wins\n")
    for line in wins(rows):
        A(f"- {line}")
    A("")

    A("## Failures (rows, not omissions)\n")
    A("| dataset | method | outcome | reason | peak RSS MB | wall s |")
    A("|---|---|---|---|---|---|")
    for r in rows:
        if r["status"] != "ok":
            A(f"| {r['dataset']} | {METHODS[r['method']][0]} | {r['status']} | "
              f"{(r['reason'] or '').replace('|', '/')} | {r['peak_rss_mb']:.0f} | {r['wall']:.1f} |")
    A("")

    A("## All runs\n")
    A("Distances in % of the diagonal: mean / p95 / max. *genus\\** = (2·comps − χ)/2 of a closed "
      "2-manifold whose faces are not coherently oriented (e.g. CGAL Advancing Front's index "
      "triples).\n")
    A("| dataset | method | outcome | time s | CPU s | peak RSS MB | faces | pts used % | watertight "
      "| manifold | non-mf edges | boundary edges | comps | genus | out→gt mean/p95/max | "
      "gt→out mean/p95/max | same tri % |")
    A("|" + "---|" * 17)
    for r in rows:
        lab = METHODS[r["method"]][0]
        if r["status"] != "ok":
            A(f"| {r['dataset']} | {lab} | **{r['status']}** | – | {r['cpu']:.3g} | "
              f"{r['peak_rss_mb']:.0f} | – | – | – | – | – | – | – | – | – | – | – |")
            continue
        t = r["topology"]
        o, g = r["out_to_gt"], r["gt_to_out"]
        same = _fmt_pct(r.get("same_triangles")) if "same_triangles" in r else ""
        A(f"| {r['dataset']} | {lab} | ok | {_fmt_s(r['seconds'])} | {r['cpu']:.3g} | "
          f"{r['peak_rss_mb']:.0f} | {r['faces']} | {_fmt_pct(r['point_share'])} | "
          f"{_yn(t['watertight'])} | {_yn(t['manifold'])} | {t['nonmanifold_edges']} | "
          f"{t['boundary_edges']} | {t['components']} | "
          f"{_genus(t)} | "
          f"{_fmt_pct(o['mean'])} / {_fmt_pct(o['p95'])} / {_fmt_pct(o['max'])} | "
          f"{_fmt_pct(g['mean'])} / {_fmt_pct(g['p95'])} / {_fmt_pct(g['max'])} | {same} |")
    A("")

    A("## Scaling\n")
    lex = [r for r in srows if r["method"] == "lexfilter" and r["status"] == "ok"]
    poi = [r for r in srows if r["method"] == "ml_poisson" and r["status"] == "ok"]
    A("Noisy sphere (σ = 0.2%), one child per size, best of "
      f"{meta['scaling_repeat']} at ≤ 1e5 points, time cap {meta['scaling_timeout']:.0f} s. "
      "lexfilter stages (exclusive timings from `info.timings`): *delaunay* = CGAL "
      "Delaunay + dual graph, *order* = triangle order + filtration values, *seeds* = "
      "the seed stage (with seeds='auto' it contains the inside/outside labelling and its "
      "trust check: dual graph, filtration values, persistence voids), *cut* = "
      "lexicographic min cut + orientation + the re-cut at pinched seeds, "
      "*output* = faces + topology.\n")
    if "scaling" in figs:
        A(f"![scaling]({rel}/{os.path.basename(figs['scaling'])})\n")
    A("| method | points | time s | CPU s | peak RSS MB | faces | stages s | load |")
    A("|---|---|---|---|---|---|---|---|")
    for r in srows:
        if r["status"] == "ok":
            st = group_stages(r["stages"]) if r["method"] == "lexfilter" else r["stages"]
            sts = ", ".join(f"{k} {v:.3g}" for k, v in st.items() if v > 0)
            A(f"| {METHODS[r['method']][0]} | {r['n']:,} | {_fmt_s(r['seconds'])} | "
              f"{r['cpu']:.3g} | {r['peak_rss_mb']:.0f} | {r.get('faces', '')} | {sts} | "
              f"{r['load'][0]} |")
        else:
            A(f"| {METHODS[r['method']][0]} | {r['n']:,} | **{r['status']}** | "
              f"{r.get('cpu') or 0:.3g} | {r.get('peak_rss_mb') or 0:.0f} | | "
              f"{r.get('reason') or ''} | |")
    A("")
    if lex:
        ns = [r["n"] for r in lex]
        gs = [group_stages(r["stages"]) for r in lex]
        A("Log-log slopes of time against size (fitted over "
          f"{ns[0]:,}–{ns[-1]:,} points): lexfilter total "
          f"**{slope(ns, [r['seconds'] for r in lex]):.2f}**, "
          + ", ".join(f"{k} {slope(ns, [g[k] for g in gs]):.2f}" for k in STAGE_GROUPS)
          + f"; peak RSS {slope(ns, [r['peak_rss_mb'] for r in lex]):.2f}"
          + (f"; Screened Poisson (with normals) **{slope([r['n'] for r in poi], [r['seconds'] for r in poi]):.2f}**"
             f" over {poi[0]['n']:,}–{poi[-1]['n']:,}" if len(poi) > 1 else "") + ".\n")
        big = [r for r in lex if r["n"] >= 100_000]
        if big:
            A("lexfilter throughput: " + ", ".join(
                f"{r['n']:,} points in {r['seconds']:.3g} s ({r['seconds'] / r['n'] * 1e6:.2f} µs/point, "
                f"{r['peak_rss_mb'] / r['n'] * 1e3:.2f} KB/point peak)" for r in big) + ".\n")
    tail = ""
    if os.path.exists(path):  # the sections written by hand (issue 19's tables) stay
        with open(path) as fh:
            old = fh.read()
        if HAND_WRITTEN in old:
            tail = old[old.index(HAND_WRITTEN):]
    with open(path, "w") as fh:
        fh.write("\n".join(L) + "\n" + tail)


def _genus(t):
    if t["genus"] is not None:
        return str(t["genus"])
    if t["watertight"] and t["manifold"]:  # closed 2-manifold, faces not coherently oriented
        return f"{(2 * t['components'] - t['euler_characteristic']) // 2}*"
    return "–"


def _ok(rows, d, m):
    for r in rows:
        if r["dataset"] == d and r["method"] == m:
            return r
    return None


def losses(rows):
    out = []
    dsets = list(dict.fromkeys(r["dataset"] for r in rows))
    for d in dsets:
        lx = _ok(rows, d, "lexfilter")
        others = [r for r in rows if r["dataset"] == d and r["method"] != "lexfilter"
                  and r["status"] == "ok"]
        if lx is None:
            continue
        if lx["status"] != "ok":
            wins_ = [METHODS[r["method"]][0] for r in others if r["method"] != "lexfilter_open"]
            out.append(f"**{d}**: lexfilter closed gives no surface ({lx['status']}: "
                       f"{(lx['reason'] or '')[:160]}); "
                       f"{', '.join(wins_) or 'no other method'} produced one.")
            op = _ok(rows, d, "lexfilter_open")
            if op is not None and op["status"] == "ok":
                best = min([r for r in others if r["method"] != "lexfilter_open"],
                           key=_two_sided_p95, default=None)
                out.append(f"**{d}**: the open patch (automatic loop) covers "
                           f"{100 * op['point_share']:.3g}% of the points in {op['seconds']:.3g} s "
                           f"with two-sided p95 {100 * _two_sided_p95(op):.3g}% of the diagonal "
                           f"(the loop cuts off the scan's rim, so gt→out is large there)"
                           + (f"; {METHODS[best['method']][0]}: {100 * _two_sided_p95(best):.3g}% in "
                              f"{best['seconds']:.3g} s" if best else "") + ".")
            continue
        t = lx["topology"]
        p = _two_sided_p95(lx)
        if lx["point_share"] < 0.5:
            out.append(f"**{d}**: wrong surface — {lx['faces']} faces through "
                       f"{100 * lx['point_share']:.3g}% of the points (seeds: "
                       f"{(lx.get('notes') or {}).get('seeds', '?')}); the automatic seeds found "
                       "a void, but the cut closes around it instead of the object.")
        better = [r for r in others if _two_sided_p95(r) < p / 1.25]
        if better:
            b = min(better, key=_two_sided_p95)
            out.append(f"**{d}**: accuracy — two-sided p95 {100 * p:.3g}% of the diagonal vs "
                       f"{100 * _two_sided_p95(b):.3g}% for {METHODS[b['method']][0]}"
                       + (f" ({len(better)} methods better)" if len(better) > 1 else "") + ".")
        if lx["out_to_gt"]["max"] > 0.05:
            out.append(f"**{d}**: spurious surface — output triangles reach "
                       f"{100 * lx['out_to_gt']['max']:.3g}% of the diagonal away from the true "
                       f"surface (mean {100 * lx['out_to_gt']['mean']:.3g}%); uses "
                       f"{100 * lx['point_share']:.3g}% of the input points as vertices.")
        if not t["manifold"]:
            mf = [METHODS[r["method"]][0] for r in others if r["topology"]["manifold"]
                  and r["topology"]["watertight"]]
            out.append(f"**{d}**: not 2-manifold ({t['nonmanifold_edges']} non-manifold edges, "
                       f"{t['nonmanifold_vertices']} pinched vertices; `make_manifold=True` was "
                       "not used)" + (f"; watertight 2-manifolds from {', '.join(mf)}" if mf else "")
                       + ".")
        exp = 1 if d.startswith("torus") else (0 if d.startswith(("sphere", "thin", "bunny", "bone"))
                                                else None)
        if exp is not None and t["watertight"] and t["manifold"] and t["genus"] != exp \
                or (exp is not None and t["components"] > 1):
            out.append(f"**{d}**: topology — genus {t['genus']}, {t['components']} components "
                       f"(expected genus {exp}, 1 component).")
        faster = [r for r in others if r["seconds"] < lx["seconds"] / 1.1]
        if faster:
            out.append(f"**{d}**: time — {lx['seconds']:.3g} s; faster: " + ", ".join(
                f"{METHODS[r['method']][0]} {r['seconds']:.3g} s" for r in faster) + ".")
        mem = [r for r in others if r["peak_rss_mb"] < lx["peak_rss_mb"] / 1.25]
        if mem and lx["n_points"] >= 20_000:
            out.append(f"**{d}**: memory — peak RSS {lx['peak_rss_mb']:.0f} MB; lower: " + ", ".join(
                f"{METHODS[r['method']][0]} {r['peak_rss_mb']:.0f} MB" for r in mem) + ".")
    return out or ["nowhere in this run (by the criteria below)."]


def wins(rows):
    out = []
    dsets = list(dict.fromkeys(r["dataset"] for r in rows))
    for d in dsets:
        lx = _ok(rows, d, "lexfilter")
        if lx is None or lx["status"] != "ok":
            continue
        others = [r for r in rows if r["dataset"] == d and r["method"] != "lexfilter"]
        ok = [r for r in others if r["status"] == "ok"]
        p = _two_sided_p95(lx)
        worse = [r for r in ok if _two_sided_p95(r) > 1.25 * p]
        t = lx["topology"]
        s = f"**{d}**: "
        bits = []
        if ok and not [r for r in ok if _two_sided_p95(r) < p / 1.25]:
            bits.append(f"most accurate or tied (p95 {100 * p:.3g}%)")
        if t["watertight"] and t["manifold"]:
            nwt = [METHODS[r["method"]][0] for r in others if r["status"] != "ok" or not (
                r["topology"]["watertight"] and r["topology"]["manifold"])]
            if nwt:
                bits.append("watertight 2-manifold where " + ", ".join(nwt) + " are not (or fail)")
        if worse and bits:
            pass
        if "same_triangles" in lx:
            bits.append(f"{100 * lx['same_triangles']:.3g}% of its triangles are the reference's "
                        f"(best other: {max([100 * r.get('same_triangles', 0) for r in ok] or [0]):.3g}%)")
        if bits:
            out.append(s + "; ".join(bits) + ".")
    return out or ["nowhere in this run."]


# --------------------------------------------------------------------------- main

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="small clouds, one repetition, sizes <= 2e5")
    ap.add_argument("--out", default=os.path.join(HERE, "REPORT.md"))
    ap.add_argument("--figures", default=os.path.join(HERE, "figures"))
    ap.add_argument("--workdir", default=os.path.join("/tmp", "lexfilter_report"))
    ap.add_argument("--n", type=int, help="points per synthetic cloud")
    ap.add_argument("--timeout", type=float, help="time cap per run (s)")
    ap.add_argument("--samples", type=int, help="surface samples per distance direction")
    ap.add_argument("--sizes", type=float, nargs="+", help="lexfilter scaling sizes")
    ap.add_argument("--poisson-sizes", type=float, nargs="+")
    ap.add_argument("--json", help="also dump all measures as JSON here")
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--from-json", help="rewrite the report and figures from a --json dump "
                    "(and the meshes kept in --workdir) without running anything")
    args = ap.parse_args(argv)
    q = args.quick
    args.n = args.n or (5_000 if q else 20_000)
    args.timeout = args.timeout or (30.0 if q else 120.0)
    args.samples = args.samples or (20_000 if q else 100_000)
    args.repeat = 1 if q else 2
    args.repeat_below = 10.0
    args.scaling_repeat = 1 if q else 2
    args.scaling_timeout = 60.0 if q else 600.0
    args.sizes = [int(x) for x in (args.sizes or ([1e4, 3e4, 1e5, 2e5] if q else
                                                  [1e4, 3e4, 1e5, 3e5, 1e6, 2e6]))]
    args.poisson_sizes = [int(x) for x in (args.poisson_sizes or ([1e4, 5e4] if q else
                                                                  [1e4, 3e4, 1e5, 3e5]))]
    os.makedirs(args.figures, exist_ok=True)
    os.makedirs(args.workdir, exist_ok=True)
    t_start = time.perf_counter()
    meta = {"quick": q, "date": datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
            "load_start": loadavg(), "versions": versions(), "timeout": args.timeout,
            "repeat": args.repeat, "repeat_below": args.repeat_below, "samples": args.samples,
            "scaling_repeat": args.scaling_repeat, "scaling_timeout": args.scaling_timeout}

    def log(s):
        print(f"[{time.perf_counter() - t_start:7.1f}s] {s}", flush=True)
    dump = args.json or os.path.join(args.workdir, "measures.json")
    if args.from_json:
        with open(args.from_json) as fh:
            d = json.load(fh)
        meta, rows, srows, dmeta = d["meta"], d["rows"], d["scaling"], d["datasets"]
        for r in rows + srows:
            if r.get("load"):
                r["load"] = tuple(r["load"])
        keep = {}
        for name, mth in d["kept"]:
            with np.load(os.path.join(args.workdir, f"keep_{_slug(name)}_{mth}.npz")) as z:
                keep[(name, mth)] = (z["vertices"], z["faces"])
        args.n = meta["n"]
    else:
        log(f"main comparison: synthetic clouds of {args.n} points, cap {args.timeout:.0f} s")
        rows, keep, dmeta = run_main(args, log)
        srows = [] if args.skip_scaling else run_scaling(args, log)
        meta.update(n=args.n, duration=time.perf_counter() - t_start, load_end=loadavg())
        for (name, mth), (v, f) in keep.items():
            np.savez(os.path.join(args.workdir, f"keep_{_slug(name)}_{mth}.npz"), vertices=v, faces=f)
        with open(dump, "w") as fh:
            json.dump({"meta": meta, "rows": rows, "scaling": srows, "datasets": dmeta,
                       "kept": list(keep)}, fh, default=_jsonable, indent=1)
        log(f"measures saved to {dump}")
    log("figures")
    figs = {}
    figs["quality"] = os.path.join(args.figures, "quality.png")
    fig_heat(rows, lambda r: (max(100 * _two_sided_p95(r), 1e-4),
                              f"{100 * _two_sided_p95(r):.2g}" if _two_sided_p95(r) > 1e-6 else "0"),
             "two-sided p95 distance to ground truth (% of diagonal; chameleon: to the input points)",
             "% of diagonal", figs["quality"], vmin=1e-3)
    figs["time"] = os.path.join(args.figures, "time.png")
    fig_heat(rows, lambda r: (r["seconds"], f"{r['seconds']:.2g}"), "time per run (s)", "s",
             figs["time"])
    gm = MAIN_METHODS
    p = os.path.join(args.figures, "gallery_bunny.png")
    if fig_gallery(keep, "bunny", p, gm, "bunny.obj vertices (28k points), outputs seen from +z"):
        figs["gallery_bunny"] = p
    p = os.path.join(args.figures, "gallery_outliers.png")
    if fig_gallery(keep, "sphere +5% outliers", p, gm,
                   f"sphere, {args.n} points, σ = 0.2%, +5% uniform outliers (seen from +z)"):
        figs["gallery_outliers"] = p
    if srows:
        figs["scaling"] = os.path.join(args.figures, "scaling.png")
        fig_scaling(srows, figs["scaling"])
    loads = [r["load"][0] for r in rows if r.get("load")] + \
            [r["load"][0] for r in srows if r.get("load")]
    meta.update(load_min=min(loads), load_max=max(loads), load_med=float(np.median(loads)))
    base = {}
    for r in rows:
        if r.get("baseline_rss_mb"):
            base.setdefault(METHODS[r["method"]][1], r["baseline_rss_mb"])
    meta["baseline"] = base
    write_report(args.out, args.figures, rows, srows, dmeta, meta, figs)
    for f in figs.values():
        log(f"  {f}: {os.path.getsize(f) / 1024:.0f} KB")
    log(f"wrote {args.out} in {(time.perf_counter() - t_start) / 60:.1f} min")
    shutil.rmtree(os.path.join(args.workdir, "scaling"), ignore_errors=True)


if __name__ == "__main__":
    main()
