"""The lexfilter command line: --help of every subcommand, exit codes, one-line errors."""

import json
import os

import numpy as np
import pytest

pymeshlab = pytest.importorskip("pymeshlab")

from lexfilter.cli import EPILOG, main  # noqa: E402
from lexfilter.io._pickpoints import write_pickpoints  # noqa: E402
from lexfilter.io._project import read_project  # noqa: E402
from _clouds import sphere, write_ply  # noqa: E402

SUBCOMMANDS = ["closed", "open", "script", "batch", "info"]


@pytest.fixture
def scan(tmp_path):
    return write_ply(tmp_path / "scan.ply", sphere(1200, sigma=0.01))


def test_top_help(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for cmd in SUBCOMMANDS:
        assert cmd in out
    assert "exit codes:" in out and "partial failure" in out


@pytest.mark.parametrize("cmd, expected", [
    ("closed", ["--seeds {auto,selection,pickpoints,normals}", "--pp FILE", "--min-persistence",
                "--make-manifold", "--insert-skipped-points", "--backend", "-o OUTPUT"]),
    ("open", ["--boundary selection|pickpoints|FILE", "--snap-distance", "--complex",
              "--radius"]),
    ("script", ["SCRIPT.mlx", "INPUT [INPUT ...]", "-o OUTDIR", "-j N", "--resume"]),
    ("batch", ["INPUT_DIR_OR_GLOB", "--filter closed|open|SCRIPT.mlx", "-j N", "--resume",
               "--overwrite", "--quiet", "--report FILE.json", "--project"]),
    ("info", ["INPUT", "--json", "--pp FILE"]),
])
def test_subcommand_help(capsys, cmd, expected):
    with pytest.raises(SystemExit) as e:
        main([cmd, "--help"])
    assert e.value.code == 0
    out = " ".join(capsys.readouterr().out.split())
    for text in expected + ["--verbose", "--debug", "exit codes:"]:
        assert " ".join(text.split()) in out, text
    assert " ".join(EPILOG.split()[:12]) in out


@pytest.mark.parametrize("argv, match", [
    ([], "usage:"),
    (["closed", "x.ply"], "required: -o"),
    (["closed", "nope.ply", "-o", "o.ply"], "does not exist"),
    (["batch", "nope_dir", "-o", "out", "--filter", "closed"], "does not exist"),
    (["batch", "nope_dir", "-o", "out", "--filter", "sideways"], "must be closed, open"),
    (["closed", "x.ply", "-o", "o.ply", "--seeds", "magic"], "invalid choice"),
])
def test_usage_errors_exit_1_with_one_line(tmp_path, monkeypatch, capsys, argv, match):
    monkeypatch.chdir(tmp_path)
    try:
        code = main(argv)
    except SystemExit as e:
        code = e.code
    assert code == 1
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err


def test_closed_writes_output_and_project(scan, tmp_path, capsys):
    out = tmp_path / "mesh.ply"
    assert main(["closed", scan, "-o", str(out), "--project", "--backend", "qhull"]) == 0
    assert "watertight" in capsys.readouterr().out
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(out))
    assert ms.current_mesh().face_number() > 0
    layers = read_project(tmp_path / "mesh.mlp")
    assert [os.path.basename(l.filename) for l in layers] == ["scan.ply", "mesh.ply"]
    ms = pymeshlab.MeshSet()
    ms.load_project(str(tmp_path / "mesh.mlp"))
    assert ms.mesh_number() == 2
    # exists now: refused without --overwrite, with one line
    assert main(["closed", scan, "-o", str(out)]) == 3
    err = capsys.readouterr().err
    assert "exists; pass --overwrite" in err and len(err.strip().splitlines()) == 1
    assert main(["closed", scan, "-o", str(out), "--overwrite", "-q"]) == 0
    assert capsys.readouterr().out == ""


def test_closed_inserting_skipped_points(scan, tmp_path, capsys):
    plain, full = tmp_path / "plain.ply", tmp_path / "full.ply"
    assert main(["closed", scan, "-o", str(plain), "--backend", "qhull"]) == 0
    assert "inserted" not in capsys.readouterr().out
    assert main(["closed", scan, "-o", str(full), "--backend", "qhull",
                 "--insert-skipped-points"]) == 0
    said = capsys.readouterr().out
    k = int(said.split(" skipped points inserted")[0].split()[-1])
    used = []
    for path in (plain, full):
        ms = pymeshlab.MeshSet()
        ms.load_new_mesh(str(path))
        used.append(np.unique(ms.current_mesh().face_matrix()).size)
    assert k > 0 and used[1] == used[0] + k


def test_closed_pickpoints_default_file_and_missing_one(scan, tmp_path, capsys):
    assert main(["closed", scan, "-o", str(tmp_path / "a.ply"), "--seeds", "pickpoints"]) == 3
    assert "scan_picked_points.pp" in capsys.readouterr().err
    write_pickpoints(tmp_path / "scan_picked_points.pp", [[0, 0, 0], [3, 3, 3]], ["in", "out"])
    assert main(["closed", scan, "-o", str(tmp_path / "a.ply"), "--seeds", "pickpoints"]) == 0


def test_info(scan, tmp_path, capsys):
    write_pickpoints(tmp_path / "scan_picked_points.pp", [[0, 0, 0], [3, 3, 3]], ["in", "out1"])
    assert main(["info", scan, "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["vertices"] == 1200 and info["faces"] == 0
    assert (info["picked_inside"], info["picked_outside"]) == (1, 1)
    assert info["seed_sources"] == ["auto", "pickpoints"]
    assert main(["info", scan]) == 0
    assert "seeds usable (closed)" in capsys.readouterr().out


def test_open_with_pickpoints_boundary(tmp_path, capsys):
    rng = np.random.default_rng(0)
    p = sphere(900, sigma=0.01, seed=1)
    p = p[p[:, 2] > 0.05]
    t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    ring = np.c_[np.cos(t), np.sin(t), np.zeros_like(t)]
    scan = write_ply(tmp_path / "cap.ply", np.r_[p, ring + 1e-4 * rng.normal(size=ring.shape)])
    write_pickpoints(tmp_path / "ring.pp", ring)
    code = main(["open", scan, "-o", str(tmp_path / "patch.ply"), "--boundary",
                 str(tmp_path / "ring.pp")])
    assert code == 0, capsys.readouterr().err
    assert "1 boundary loop(s)" in capsys.readouterr().out


def test_script_subcommand_bad_script_is_a_usage_error(scan, tmp_path, capsys):
    bad = tmp_path / "bad.mlx"
    bad.write_text('<!DOCTYPE FilterScript>\n<FilterScript>\n <filter name="Nope"/>\n'
                   "</FilterScript>\n")
    assert main(["script", str(bad), scan, "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "bad.mlx:3: unknown filter 'Nope'" in err
    assert not (tmp_path / "out").exists()


def test_view_help_is_the_viewers_own(capsys):
    from lexfilter.cli import main
    with pytest.raises(SystemExit) as exc:
        main(["view", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "usage: lexfilter view" in out and "--boundary-pp" in out
