"""The issue-19 benchmark's report writer and summary (benchmarks/bench_autoseeds.py)."""

import pytest

pytest.importorskip("pymeshlab")
bench = pytest.importorskip("benchmarks.bench_autoseeds")


def _row(shape, method, family, p95, genus_ok=True, dense=True, **extra):
    return dict(shape=shape, method=method, family=family, genus_truth=1, n_points=10,
                rho=0.2, dense=dense, noise=0.0, outliers=0.0, status="ok", seconds=1.0,
                genus=1, genus_ok=genus_ok, watertight=True, manifold=True, components=1,
                points_used=1.0, p95=p95, **extra)


def test_report_keeps_the_hand_written_text_after_the_marker(tmp_path):
    path = tmp_path / "REPORT.md"
    path.write_text("# Report\n\n" + bench.SECTION + "\n\nold table\n\n" + bench.END_GENERATED
                    + "\n\nRun notes by hand.\n\n### Analysis\n\nkept\n\n## Next section\n\nx\n")
    bench.write_report(bench.SECTION + "\n\nnew table", path=str(path))
    text = path.read_text()
    assert "old table" not in text and "new table" in text
    assert text.index("new table") < text.index(bench.END_GENERATED) < text.index("Run notes")
    assert "### Analysis\n\nkept" in text and text.count(bench.SECTION) == 1
    assert "## Next section\n\nx" in text


def test_report_without_marker_replaces_the_whole_section(tmp_path):
    path = tmp_path / "REPORT.md"
    path.write_text(bench.SECTION + "\n\nold table\n\nold notes\n")
    bench.write_report(bench.SECTION + "\n\nnew table", path=str(path))
    text = path.read_text()
    assert "old" not in text and text.rstrip().endswith(bench.END_GENERATED)


def test_summary_counts_the_dense_mesh_vertex_clouds():
    rows = [_row("a_vertices", "lexfilter", "mesh vertices", 1e-16, vertex_cloud=True),
            _row("b_vertices", "lexfilter", "mesh vertices", 2e-4, vertex_cloud=True),
            _row("c", "lexfilter", "multi-torus", 1e-5, vertex_cloud=False),
            # written before the key existed: the family says it is a vertex cloud
            _row("pml_x", "lexfilter", "PyMeshLab sample", 1e-16, genus_ok=False)]
    head, _, line = bench.summary(rows, ["lexfilter"]).splitlines()
    got = dict(zip([c.strip() for c in head.strip("|").split("|")],
                   [c.strip() for c in line.strip("|").split("|")]))
    assert got["p95 ≤ 0.01 % (dense, random samples)"] == "1/1"
    assert got["median p95 % (dense, random samples)"] == "0.001"
    assert got["p95 ≤ 0.01 % (dense, mesh vertices)"] == "2/3"
    assert got["genus correct (dense, mesh vertices)"] == "2/3"
