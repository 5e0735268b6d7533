"""benchmarks/bench_memory.py runs on the engine's pipeline (its stage-by-stage child had
rotted: it imported Python stages the engine replaced, and every closed/ row printed an
ImportError instead of its peaks)."""

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_bench_memory_reports_every_engine_stage(tmp_path):
    out = tmp_path / "rows.json"
    subprocess.run([sys.executable, os.path.join(ROOT, "benchmarks", "bench_memory.py"),
                    "--sizes", "3000", "--backends", "cgal", "--no-qhull-alone",
                    "--json", str(out)], check=True, capture_output=True, text=True, timeout=300)
    rows = {r["kind"]: r for r in json.loads(out.read_text())}
    assert set(rows) == {"closed/cgal", "whole/cgal"}
    assert not [r["error"] for r in rows.values() if "error" in r]
    closed = rows["closed/cgal"]
    stages = closed["stages"]
    for name in ("delaunay", "seeds", "labelling", "order", "cut", "output", "topology"):
        assert name in stages, (name, sorted(stages))
        assert stages[name]["seconds"] is not None and stages[name]["seconds"] >= 0
    # the triangulation's arrays are held from the Delaunay on, above the baseline
    assert all(s["peak"] > 0 for s in stages.values())
    assert closed["peak"] == max(s["peak"] for s in stages.values())
    assert closed["watertight"] and closed["faces"] > 0 and closed["genus"] == 0
    assert rows["whole/cgal"]["peak"] > 0
