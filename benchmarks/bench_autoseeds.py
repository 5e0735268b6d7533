"""Automatic seeds (issue 19): lexfilter against Screened Poisson and CGAL Advancing Front
on the closed shapes of known genus of ``benchmarks/shapes.py``.

Not a test. Every method runs on every shape in a fresh child process
(``_methods.run_in_child``), one after the other:

- ``lexfilter``: ``reconstruct_closed(points)``, default seeds (``"auto"``: the
  engine's inside/outside labelling, engine/include/lexfilter/autolabel.hpp);
- ``lexfilter+mm``: the same with ``make_manifold=True``;
- ``persistence`` / ``persistence+mm``: ``seeds="persistence"`` (the default before
  issue 19);
- ``labelled`` / ``labelled+mm`` (``--prototype``): the prototype labelling of
  ``_autoseeds_proto.py`` as explicit inside/outside seeds;
- ``poisson``: PyMeshLab normals + Screened Poisson, defaults;
- ``afsr``: CGAL Advancing Front, defaults.

Measured per output: genus correct (closed, 2-manifold, one component, the
truth's genus), watertight, 2-manifold, points used (share of the input
points that are vertices of a face; interpolating methods only), two-sided
p95 distance to the truth mesh (the larger of the two directions' 95th
percentiles, % of the truth's bounding-box diagonal; 30k area-weighted
samples each way, ``_metrics.MeshDistance``), time (the method's own call,
measured in the child).

Usage::

    python benchmarks/bench_autoseeds.py                       # every shape, baseline methods
    python benchmarks/bench_autoseeds.py --shapes multitorus_g3 cgal_eight --prototype
    python benchmarks/bench_autoseeds.py --report              # also rewrite REPORT.md's section
    python benchmarks/bench_autoseeds.py --family "mesh vertices" --methods poisson --json p.json

Re-running only the lexfilter columns, in shards, and keeping the other methods' rows
(``benchmarks/results/``: the rows of the runs the report shows; with ``--from-json`` a
(shape, method) row is taken from the first file that has it)::

    nice python benchmarks/bench_autoseeds.py --methods lexfilter lexfilter+mm \
        --shapes multitorus_g0 ... --json /tmp/lex1.json          # one shard, and so on
    python benchmarks/bench_autoseeds.py --from-json /tmp/lex*.json benchmarks/results/*.json \
        --report                                                  # hand-written notes kept
"""

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.dirname(HERE))

from _methods import run_in_child  # noqa: E402
from _metrics import MeshDistance, sample_mesh, weld  # noqa: E402

from benchmarks.shapes import make_shape, shape_family, shape_names  # noqa: E402

# row label -> (runner in _methods.RUNNERS, params, interpolating)
METHODS = {
    "lexfilter": ("lexfilter", {}, True),
    "lexfilter+mm": ("lexfilter", {"make_manifold": True}, True),
    "persistence": ("lexfilter", {"seeds": "persistence"}, True),
    "persistence+mm": ("lexfilter", {"seeds": "persistence", "make_manifold": True}, True),
    "labelled": ("lexfilter_labelled", {}, True),
    "labelled+mm": ("lexfilter_labelled", {"make_manifold": True}, True),
    "poisson": ("ml_poisson", {}, False),
    "afsr": ("cgal_afsr", {}, True),
}
BASELINE = ["lexfilter", "lexfilter+mm", "persistence", "persistence+mm", "poisson", "afsr"]
PROTOTYPE = ["labelled", "labelled+mm"]
SECTION = "## Automatic seeds on closed shapes of known genus (issue 19)"
PREAMBLE = """
`python benchmarks/bench_autoseeds.py` on the {n_shapes} shapes of `benchmarks/shapes.py`
(synthetic: implicit surfaces meshed by PyMeshLab's `create_implicit_surface`, points
sampled at random on the mesh, area-weighted and seeded; public: the vertices of
PyMeshLab's closed sample meshes and of 15 closed meshes of CGAL's data, Debian
`libcgal-demo`; **mesh vertices** (`*_vertices`): the dense synthetic shapes
remeshed by PyMeshLab's `meshing_isotropic_explicit_remeshing`, the cloud being the
remeshed truth mesh's own vertices). Each method in a child process, nice'd, on a
shared 2-core machine (load average around 10: times are inflated, compare them
within a row).

- **lexfilter**: `reconstruct_closed(points)`, seeds `"auto"` = the engine's
  inside/outside labelling (`engine/include/lexfilter/autolabel.hpp`; persistence voids
  as its fallback where it is not trusted); **+mm**: `make_manifold=True`.
  **persistence**: `seeds="persistence"`, the default before issue 19. **labelled**: the
  prototype labelling of `benchmarks/_autoseeds_proto.py` as explicit inside/outside
  seeds. **poisson**: PyMeshLab normals + Screened Poisson, defaults. **afsr**: CGAL
  Advancing Front, defaults.
- Cell: genus (**bold** = closed, 2-manifold, one component and the truth's genus;
  `–` = not a closed 2-manifold), watertight/2-manifold (`cc k`: k components),
  points used (interpolating methods), two-sided p95 distance to the truth mesh
  (% of its diagonal; the larger of the two directions' 95th percentiles, 30k
  samples each way), time.
- **rho** = h / f: mean spacing h = sqrt(area / points) (the sparse part's for the
  10:1 density changes) over the feature size f of the thinnest part (half its
  thickness: tube, limb, wall or gap; for public meshes the 2nd percentile of the
  vertices' shrinking-ball medial radii, inside and outside). **Dense** = rho <= 0.5
  and noise-free; `*` marks the others (sparse, noisy, or coarse public meshes).
- The p95 of random samples measures the chords between samples on curved parts
  (sagitta ~ h^2 / 8 r): the 0.01 % target can only be met where the points are the
  truth mesh's own vertices. The **mesh-vertex** clouds are that test, as issue 19's
  held-out set ("the clouds are the vertices of public meshes"), on dense meshes: the
  marching-cubes surface remeshed isotropically (vertices reprojected on it) at the
  edge length that gives the random variant's spacing (its sparse part's for the
  density variants, whose bands are remeshed at 1/sqrt(w) of it), capped at
  rho <= 0.45, and the truth is the remeshed mesh; every one is dense by the same
  criterion (rho = h / f <= 0.5 with h = sqrt(area / vertices), f as for the random
  variant). The summary's p95 columns count the dense rows apart: "(dense, random
  samples)" and "(dense, mesh vertices)", whose cloud is its truth mesh's vertices
  (the `*_vertices` shapes; no public mesh here is dense).
"""


class TruthMesh:
    """Distances to a shape's truth mesh (what ``_metrics`` calls a ground truth)."""

    def __init__(self, shape, rng, n_samples=50_000):
        self.v, self.f = shape.vertices, shape.faces
        self.diag = shape.diagonal
        self._md = MeshDistance(self.v, self.f, rng, n_samples=n_samples)

    def sample(self, n, rng):
        return sample_mesh(self.v, self.f, n, rng)[0]

    def distance(self, q):
        return self._md(q)


def measure(shape, truth, res, interpolating, rng, n_samples=30_000):
    """Metrics of one run's output (a dict of plain values)."""
    from lexfilter.reconstruction._topology import surface_topology
    row = {"status": res["status"], "seconds": res.get("seconds"),
           "reason": res.get("reason", "")}
    if res["status"] != "ok":
        return row
    v, f = res["vertices"], res["faces"]
    if not interpolating:
        v, f, _ = weld(v, f)
    t = surface_topology(f, v.shape[0])
    genus = t.genus
    if genus is None and t.watertight and t.manifold:  # closed 2-manifold, not consistently
        genus = (2 * int(t.components) - int(t.euler_characteristic)) // 2  # oriented (AFSR)
    row.update(watertight=bool(t.watertight), manifold=bool(t.manifold),
               components=int(t.components), genus=genus, nm_edges=int(t.nonmanifold_edges),
               oriented=bool(t.oriented), euler=int(t.euler_characteristic),
               faces=int(f.shape[0]))
    row["genus_ok"] = bool(t.watertight and t.manifold and t.components == 1
                           and genus == shape.genus)
    if interpolating:
        row["points_used"] = float(np.unique(f).size / shape.points.shape[0])
    s, _ = sample_mesh(v, f, n_samples, rng)
    d_out = truth.distance(s) / truth.diag
    g = truth.sample(n_samples, rng)
    d_in = MeshDistance(v, f, rng, n_samples=n_samples)(g) / truth.diag
    row["p95"] = float(max(np.quantile(d_out, 0.95), np.quantile(d_in, 0.95)))
    row["notes"] = res.get("notes", {})
    return row


def run(names, methods, jobroot, timeout, log=print, json_path=None, n_samples=30_000):
    rows = []
    for name in names:
        t0 = time.perf_counter()
        shape = make_shape(name)
        rng = np.random.default_rng(7)
        truth = TruthMesh(shape, rng)
        info = {"shape": name, "family": shape.family, "genus_truth": shape.genus,
                "n_points": int(shape.points.shape[0]), "rho": float(shape.rho),
                "dense": bool(shape.dense), "noise": shape.noise, "outliers": shape.outliers,
                "vertex_cloud": bool(shape.vertex_cloud)}
        for label in methods:
            runner, params, interp = METHODS[label]
            res = run_in_child(runner, shape.points, os.path.join(jobroot, f"{name}_{label}"),
                               params=params, timeout=timeout)
            row = dict(info, method=label,
                       **measure(shape, truth, res, interp, rng, n_samples=n_samples))
            rows.append(row)
            log(_line(row))
        log(f"    ({name}: {time.perf_counter() - t0:.1f} s with the metrics)")
        if json_path:  # after every shape: a long run stopped midway keeps its rows
            with open(json_path, "w") as fh:
                json.dump(rows, fh, indent=1, default=str)
    return rows


def _fmt_pct(x, nd=3):
    return "–" if x is None else f"{100 * x:.{nd}g}"


def _line(r):
    if r["status"] != "ok":
        return (f"{r['shape']:22s} {r['method']:13s} {r['status']}: "
                f"{(r.get('reason') or '')[:120]}")
    return (f"{r['shape']:22s} {r['method']:13s} genus {str(r['genus']):>4s}/{r['genus_truth']:<4d}"
            f" ok={r['genus_ok']!s:5s} wt={r['watertight']!s:5s} mf={r['manifold']!s:5s} "
            f"cc={r['components']:3d} used={_fmt_pct(r.get('points_used'), 4):>6s}% "
            f"p95={_fmt_pct(r['p95']):>7s}% t={r['seconds']:.2f}s")


def table(rows, methods):
    """Markdown: one row per shape, one cell per method:
    ``genus watertight/manifold points-used% p95% seconds`` (genus in bold when correct)."""
    by = {}
    for r in rows:
        by.setdefault(r["shape"], {})[r["method"]] = r
    head = ["shape", "family", "genus", "points", "rho"] + methods
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for shape, ms in by.items():
        first = next(iter(ms.values()))
        cells = [shape, first["family"], str(first["genus_truth"]), str(first["n_points"]),
                 f"{first['rho']:.2f}" + ("" if first["dense"] else "*")]
        for m in methods:
            r = ms.get(m)
            if r is None:
                cells.append("")
            elif r["status"] != "ok":
                cells.append(r["status"])
            else:
                g = "–" if r["genus"] is None else str(r["genus"])
                used = r.get("points_used")
                cells.append(" ".join([
                    ("**" + g + "**") if r["genus_ok"] else g,
                    f"{'Y' if r['watertight'] else 'n'}/{'Y' if r['manifold'] else 'n'}"
                    + (f" cc{r['components']}" if r["components"] != 1 else ""),
                    "" if used is None else f"{_fmt_pct(used, 4)}%",
                    f"{_fmt_pct(r['p95'], 2)}%", f"{r['seconds']:.1f}s"]).replace("  ", " "))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out)


#: families whose clouds are their truth mesh's vertices (rows written before the
#: ``vertex_cloud`` key existed)
VERTEX_FAMILIES = ("mesh vertices", "PyMeshLab sample", "CGAL data")


def _vertex_cloud(row):
    return row.get("vertex_cloud", row["family"] in VERTEX_FAMILIES)


def summary(rows, methods):
    """Per method: counts over all shapes and over the dense noise-free ones; the p95
    apart for random samples (chords between samples) and for clouds that are their truth
    mesh's vertices."""
    out = ["| method | genus correct (all) | genus correct (dense) | watertight | 2-manifold | "
           "no output | points used ≥ 99 % (noise-free) | median p95 % (dense, random samples) | "
           "p95 ≤ 0.01 % (dense, random samples) | genus correct (dense, mesh vertices) | "
           "p95 ≤ 0.01 % (dense, mesh vertices) | median time s |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in methods:
        rs = [r for r in rows if r["method"] == m]
        if not rs:
            continue
        ok = [r for r in rs if r["status"] == "ok"]
        dense = [r for r in rs if r["dense"]]
        clean = [r for r in rs if r["noise"] == 0 and r["outliers"] == 0]
        used = [r for r in clean if r["status"] == "ok" and r.get("points_used") is not None]
        dense_r = [r for r in dense if not _vertex_cloud(r)]
        p95 = [r["p95"] for r in dense_r if r["status"] == "ok"]
        dense_v = [r for r in dense if _vertex_cloud(r)]
        p95_v = [r["p95"] for r in dense_v if r["status"] == "ok"]
        secs = [r["seconds"] for r in ok if r.get("seconds") is not None]
        used_cell = (f"{sum(r['points_used'] >= 0.99 for r in used)}/{len(clean)}"
                     if any(r.get("points_used") is not None for r in used) else "–")
        out.append(
            f"| {m} | {sum(r.get('genus_ok', False) for r in rs)}/{len(rs)} | "
            f"{sum(r.get('genus_ok', False) for r in dense)}/{len(dense)} | "
            f"{sum(r.get('watertight', False) for r in rs)}/{len(rs)} | "
            f"{sum(r.get('manifold', False) for r in rs)}/{len(rs)} | {len(rs) - len(ok)} | "
            f"{used_cell} | {_fmt_pct(float(np.median(p95)) if p95 else None)} | "
            f"{sum(p <= 1e-4 for p in p95)}/{len(dense_r)} | "
            f"{sum(r.get('genus_ok', False) for r in dense_v)}/{len(dense_v)} | "
            f"{sum(p <= 1e-4 for p in p95_v)}/{len(dense_v)} | "
            f"{np.median(secs):.2f} |" if secs else f"| {m} | no result |")
    return "\n".join(out)


def clean_up_changes(rows, pairs=(("lexfilter", "lexfilter+mm"), ("persistence", "persistence+mm"),
                                  ("labelled", "labelled+mm"))):
    """Shapes where make_manifold changed the genus of a correct result."""
    by = {(r["shape"], r["method"]): r for r in rows}
    out = []
    for a, b in pairs:
        for (shape, m), r in by.items():
            if m != a or not r.get("genus_ok"):
                continue
            rb = by.get((shape, b))
            if rb is not None and not rb.get("genus_ok"):
                out.append(f"{shape}: {a} genus {r['genus']} correct, {b} "
                           f"{rb.get('genus', rb['status'])}")
    return out


#: ends the generated part of the section; what follows it (the hand-written run notes
#: and analysis) is kept by write_report
END_GENERATED = "<!-- end of bench_autoseeds.py output: hand-written text below is kept -->"


def write_report(text, path=os.path.join(HERE, "REPORT.md")):
    """Replace the generated part of our section of REPORT.md by `text`.

    The section runs from SECTION to the next "## " heading; the part after
    END_GENERATED in it is kept (without the marker, the whole section is replaced)."""
    with open(path) as fh:
        old = fh.read()
    kept = ""
    if SECTION in old:
        start = old.index(SECTION)
        nxt = old.find("\n## ", start + len(SECTION))
        end = nxt + 1 if nxt >= 0 else len(old)
        section = old[start:end]
        if END_GENERATED in section:
            kept = section[section.index(END_GENERATED) + len(END_GENERATED):].strip()
        old = old[:start].rstrip() + "\n\n" + old[end:]
    text = text.rstrip() + "\n\n" + END_GENERATED + ("\n\n" + kept if kept else "")
    with open(path, "w") as fh:
        fh.write(old.rstrip() + "\n\n" + text.rstrip() + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--shapes", nargs="+", help="shape names (default: all)")
    ap.add_argument("--family", help="only shapes of this family")
    ap.add_argument("--methods", nargs="+", choices=list(METHODS), help="default: the baseline")
    ap.add_argument("--prototype", action="store_true", help="add the prototype labelling")
    ap.add_argument("--timeout", type=float, default=300.0)
    ap.add_argument("--samples", type=int, default=30_000,
                    help="area-weighted samples each way for the p95 distance")
    ap.add_argument("--json", help="write the rows to this JSON file")
    ap.add_argument("--from-json", nargs="+", help="print/report rows read from JSON files")
    ap.add_argument("--report", action="store_true", help="write the section of REPORT.md")
    args = ap.parse_args(argv)
    methods = args.methods or (BASELINE + (PROTOTYPE if args.prototype else []))
    if args.from_json:
        seen, rows = set(), []
        for p in args.from_json:  # shards of one run; a (shape, method) row once, first wins
            with open(p) as fh:
                for r in json.load(fh):
                    if (r["shape"], r["method"]) not in seen:
                        seen.add((r["shape"], r["method"]))
                        rows.append(r)
        methods = [m for m in METHODS if any(r["method"] == m for r in rows)]
        rank = {n: i for i, n in enumerate(shape_names(include_cgal=True))}
        rows.sort(key=lambda r: rank.get(r["shape"], len(rank)))  # the set's order
    else:
        names = args.shapes or shape_names()
        if args.family:
            names = [n for n in names if shape_family(n) == args.family]
        print(f"{len(names)} shapes x {len(methods)} methods; load average {os.getloadavg()}")
        with tempfile.TemporaryDirectory(prefix="bench_autoseeds_") as jobroot:
            rows = run(names, methods, jobroot, args.timeout, json_path=args.json,
                       n_samples=args.samples)
        print(f"load average at end {os.getloadavg()}")
    n_shapes = len({r["shape"] for r in rows})
    text = "\n\n".join([SECTION, PREAMBLE.format(n_shapes=n_shapes).strip(),
                         summary(rows, methods), table(rows, methods)])
    changes = clean_up_changes(rows)
    text += ("\n\n`make_manifold` changed the genus of a correct result: "
             + ("; ".join(changes) or "never"))
    print(text)
    if args.report:
        write_report(text)


if __name__ == "__main__":
    main()
