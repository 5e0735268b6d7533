"""The lexfilter command line: --help of every subcommand, exit codes, one-line errors."""

import json
import os
import shutil
import subprocess
import sys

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
    ("closed", ["--seeds {automatic,selection,pickpoints,normals,persistence}", "--pp FILE", "--min-persistence",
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
    assert main(["closed", scan, "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert "exists; pass --overwrite" in err and len(err.strip().splitlines()) == 1
    assert main(["closed", scan, "-o", str(out), "--overwrite", "-q"]) == 0
    assert capsys.readouterr().out == ""


def test_closed_inserting_skipped_points(scan, tmp_path, capsys):
    plain, full = tmp_path / "plain.ply", tmp_path / "full.ply"
    # the persistence voids pass points by on this noisy sphere (the labelling does not)
    assert main(["closed", scan, "-o", str(plain), "--backend", "qhull",
                 "--seeds", "persistence"]) == 0
    assert "inserted" not in capsys.readouterr().out
    assert main(["closed", scan, "-o", str(full), "--backend", "qhull", "--seeds",
                 "persistence", "--insert-skipped-points"]) == 0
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
    assert info["seed_sources"] == ["automatic", "pickpoints"]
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


# ----------------------------------------------------------------------------- issue 20
# What a new user hit, each checked through the real command line (a subprocess).

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _env(**extra):
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.update(extra)
    return env


def lexfilter_cli(*args, cwd, env=None, timeout=300):
    """``python -m lexfilter ARGS`` (what the console script runs); the finished process."""
    return subprocess.run([sys.executable, "-m", "lexfilter", *map(str, args)], cwd=cwd,
                          env=env or _env(), capture_output=True, text=True, timeout=timeout)


def one_line_error(proc):
    err = proc.stderr.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    return err


@pytest.fixture
def small_scan(tmp_path):
    return write_ply(tmp_path / "scan.ply", sphere(800, sigma=0.01, seed=3))


# item 1: the viewer's default backend, for real, with and without a display

@pytest.mark.skipif(not (shutil.which("xvfb-run") and shutil.which("xdotool")),
                    reason="needs xvfb-run and xdotool (apt-get install xvfb xdotool)")
def test_view_with_default_arguments_opens_its_window_under_xvfb(small_scan, tmp_path):
    """Regression: the default --polyscope-backend '' made polyscope 2.6 raise at once."""
    script = (f'"{sys.executable}" -m lexfilter view scan.ply > view.log 2>&1 & v=$!\n'
              'for i in $(seq 240); do\n'
              '  xdotool search --name "lexfilter view" > /dev/null 2>&1 && break\n'
              '  kill -0 $v 2> /dev/null || break\n'
              '  sleep 0.25\n'
              'done\n'
              'xdotool search --name "lexfilter view" > window.txt 2>&1; found=$?\n'
              'kill $v 2> /dev/null; wait $v\n'
              'exit $found\n')
    proc = subprocess.run(["xvfb-run", "-a", "sh", "-c", script], cwd=tmp_path, env=_env(),
                          capture_output=True, text=True, timeout=300)
    log = (tmp_path / "view.log").read_text()
    assert proc.returncode == 0, f"no viewer window; the viewer said:\n{log}"
    assert "Bad specifier" not in log and "Traceback" not in log


@pytest.mark.parametrize("display", [None, ":987"])  # unset, or no X server there
def test_view_without_a_display_is_a_one_line_usage_error(small_scan, tmp_path, display):
    env = _env()
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    if display:
        env["DISPLAY"] = display
    proc = lexfilter_cli("view", "scan.ply", cwd=tmp_path, env=env)
    assert proc.returncode == 1
    assert "display" in one_line_error(proc).lower() or "window" in proc.stderr


# items 2 and 3: output formats checked before any work

@pytest.mark.parametrize("output, match", [
    ("out.xyz", ".xyz holds points only, the faces of the closed reconstruction would be lost"),
    ("out.e57", ".e57 holds points only"),
    ("out.foo", "unknown output format '.foo'; use one of ply, obj, off"),
    ("out", "no extension to choose a format"),
])
def test_output_format_refused_before_any_work(tmp_path, output, match):
    # the input is unreadable: a check after loading would report that instead
    (tmp_path / "broken.ply").write_text("ply\nformat ascii 1.0\nelement vertex 9\n")
    proc = lexfilter_cli("closed", "broken.ply", "-o", output, cwd=tmp_path)
    assert proc.returncode == 1
    err = one_line_error(proc)
    assert match in err and "tmp-" not in err
    assert sorted(os.listdir(tmp_path)) == ["broken.ply"]


def test_batch_output_format_refused_before_any_work(small_scan, tmp_path):
    proc = lexfilter_cli("batch", ".", "-o", "out", "--filter", "closed", "--ext", "xyz",
                         cwd=tmp_path)
    assert proc.returncode == 1 and "holds points only" in one_line_error(proc)
    assert not (tmp_path / "out").exists()


# item 4: OBJ

def test_obj_output_carries_its_own_name_not_the_temp_one(small_scan, tmp_path):
    proc = lexfilter_cli("closed", "scan.ply", "-o", "k.obj", "--backend", "qhull", "-q",
                         cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    head = (tmp_path / "k.obj").read_text().splitlines()[:12]
    assert "# Object k.obj" in head and not [ln for ln in head if "tmp" in ln]
    assert sorted(os.listdir(tmp_path)) == ["k.obj", "scan.ply"]


@pytest.mark.parametrize("argv", [["closed", "scan.ply", "-o", "k.obj", "--project"],
                                  ["batch", "scan.ply", "-o", "out", "--filter", "closed",
                                   "--ext", "obj", "--project"]])
def test_obj_with_a_meshlab_project_is_refused(small_scan, tmp_path, argv):
    proc = lexfilter_cli(*argv, cwd=tmp_path)
    assert proc.returncode == 1
    assert "MeshLab 2020.09" in one_line_error(proc) and "write .ply" in proc.stderr
    assert sorted(os.listdir(tmp_path)) == ["scan.ply"]


@pytest.mark.skipif(not (shutil.which("xvfb-run") and shutil.which("meshlabserver")),
                    reason="needs MeshLab 2020.09's meshlabserver and xvfb-run")
@pytest.mark.parametrize("writer", ["lexfilter", "meshlab"])
def test_meshlab_2020_aborts_on_obj_with_faces(small_scan, tmp_path, writer):
    """What the refusal above rests on: meshlabserver 2020.09 asserts in import_obj.h on
    every OBJ with a face, ours and its own alike."""
    if writer == "lexfilter":
        assert lexfilter_cli("closed", "scan.ply", "-o", "k.obj", "-q", cwd=tmp_path) \
            .returncode == 0
    else:
        ok = lexfilter_cli("closed", "scan.ply", "-o", "k.ply", "-q", cwd=tmp_path)
        assert ok.returncode == 0
        subprocess.run(["xvfb-run", "-a", "meshlabserver", "-i", "k.ply", "-o", "k.obj"],
                       cwd=tmp_path, capture_output=True, timeout=120, check=True)
    proc = subprocess.run(["xvfb-run", "-a", "meshlabserver", "-i", "k.obj", "-o", "back.ply"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0 and "import_obj.h" in proc.stdout + proc.stderr


# item 5: exit codes

def test_existing_output_is_a_usage_error_before_any_work(small_scan, tmp_path):
    (tmp_path / "mesh.ply").write_text("mine")
    proc = lexfilter_cli("closed", "scan.ply", "-o", "mesh.ply", cwd=tmp_path)
    assert proc.returncode == 1
    assert "exists; pass --overwrite" in one_line_error(proc)
    assert (tmp_path / "mesh.ply").read_text() == "mine"


def test_batch_with_existing_outputs_is_a_usage_error(small_scan, tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "scan.ply").write_text("mine")
    proc = lexfilter_cli("batch", "scan.ply", "-o", "out", "--filter", "closed", cwd=tmp_path)
    assert proc.returncode == 1
    assert "1 of the 1 outputs exist already" in one_line_error(proc)
    assert "--resume" in proc.stderr and (tmp_path / "out" / "scan.ply").read_text() == "mine"


def test_view_without_polyscope_exits_1(small_scan, tmp_path):
    fake = tmp_path / "no_polyscope"
    (fake / "polyscope").mkdir(parents=True)
    (fake / "polyscope" / "__init__.py").write_text("raise ImportError('no polyscope here')\n")
    env = _env()
    env["PYTHONPATH"] = f"{fake}{os.pathsep}{env['PYTHONPATH']}"
    proc = lexfilter_cli("view", "scan.ply", cwd=tmp_path, env=env)
    assert proc.returncode == 1
    assert "pip install 'lexfilter[viewer]'" in one_line_error(proc)


# item 6: messages that say what is wrong

def _flat_ply(path):
    path.write_text("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
                    "property float y\nend_header\n0 0\n1 0\n0 1\n1 1\n")


@pytest.mark.parametrize("make, argv, code, match", [
    (lambda d: (d / "scans").mkdir(), ["closed", "scans", "-o", "m.ply"], 1,
     "is a folder; closed/open take one scan, 'lexfilter batch scans"),
    (lambda d: (d / "scans").mkdir(), ["info", "scans"], 1, "is a folder; info takes one scan"),
    (lambda d: (d / "two.xyz").write_text("0 0\n1 0\n0 1\n1 1\n"),
     ["closed", "two.xyz", "-o", "m.ply"], 3, "first row has 2 column(s)"),
    (_flat_ply, ["closed", "flat.ply", "-o", "m.ply"], 3,
     "PLY vertices have properties (x, y) without all of x, y, z"),
    (lambda d: write_ply(d / "scan.ply", sphere(300)), ["closed", "scan.ply", "-o", "scan.ply"],
     1, "-o 'scan.ply' is the input file"),
    (lambda d: write_ply(d / "scan.ply", sphere(300)),
     ["closed", "scan.ply", "-o", "m.ply", "--seeds", "selection"], 3,
     "keeps the selection only as PLY vertex flags"),
])
def test_messages_say_what_is_wrong(tmp_path, make, argv, code, match):
    make(tmp_path if argv[1] != "flat.ply" else tmp_path / "flat.ply")
    proc = lexfilter_cli(*argv, cwd=tmp_path)
    assert proc.returncode == code
    err = one_line_error(proc)
    assert match in err
    assert "does not exist" not in err and "it is an input of this batch" not in err


def test_unorderable_boundary_selection_suggests_command_line_options(tmp_path):
    p = sphere(600, seed=2)
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=p))
    ms.compute_selection_by_condition_per_vertex(condselect="z > 0.8")  # a cap, not a ring
    ms.save_current_mesh(str(tmp_path / "cap.ply"), save_vertex_flag=True)
    proc = lexfilter_cli("open", "cap.ply", "-o", "p.ply", "--boundary", "selection",
                         cwd=tmp_path)
    assert proc.returncode == 3
    err = one_line_error(proc)
    assert "cannot be ordered into a cycle" in err and "--boundary FILE.pp" in err
    assert "boundary=[" not in err


# item 7: no tracebacks

@pytest.mark.parametrize("name, text, code, match", [
    ("missing.ply", None, 1, "'missing.ply' does not exist"),
    ("broken.ply", "ply\nformat ascii 1.0\nelement vertex 9\n", 3, "PLY header without end_header"),
])
def test_view_bad_input_is_one_line(tmp_path, name, text, code, match):
    if text is not None:
        (tmp_path / name).write_text(text)
    proc = lexfilter_cli("view", name, cwd=tmp_path, env=_env(DISPLAY=":0"))
    assert proc.returncode == code
    assert match in one_line_error(proc) and "PyMeshLabException" not in proc.stderr


def test_info_into_a_closed_pipe_stops_quietly(small_scan, tmp_path):
    """``lexfilter info scan.ply --json | head -0``: the reader is gone before we write."""
    proc = subprocess.Popen([sys.executable, "-m", "lexfilter", "info", "scan.ply", "--json"],
                            cwd=tmp_path, env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()  # before the child can write anything
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141
    assert err == "", err


# item 8: one vocabulary

@pytest.mark.parametrize("seeds", ["automatic", "auto"])
def test_seeds_take_the_filter_enum_names(small_scan, tmp_path, seeds):
    proc = lexfilter_cli("closed", "scan.ply", "-o", "m.ply", "--seeds", seeds, "--backend",
                         "qhull", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "watertight" in proc.stdout


def test_help_names_the_seed_sources_like_the_filter(tmp_path):
    out = " ".join(lexfilter_cli("closed", "--help", cwd=tmp_path).stdout.split())
    assert "--seeds {automatic,selection,pickpoints,normals,persistence}" in out
    assert "'auto' is accepted too" in out


def test_batch_open_needs_a_boundary_like_open(small_scan, tmp_path):
    proc = lexfilter_cli("batch", "scan.ply", "-o", "out", "--filter", "open", cwd=tmp_path)
    assert proc.returncode == 1
    assert "--filter open needs --boundary" in one_line_error(proc)
    assert not (tmp_path / "out").exists()


def test_closed_reads_npy_like_view(tmp_path):
    np.save(tmp_path / "cloud.npy", sphere(800, sigma=0.01, seed=3))
    proc = lexfilter_cli("closed", "cloud.npy", "-o", "m.ply", "--backend", "qhull",
                         cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(tmp_path / "m.ply"))
    assert ms.current_mesh().vertex_number() == 800 and ms.current_mesh().face_number() > 0


# item 9: progress on a terminal only

def _run_on_a_pty(argv, cwd):
    """Run ``python -m lexfilter ARGV`` with stdout and stderr on a pseudo-terminal; return
    (exit code, everything it wrote)."""
    import pty

    leader, follower = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "lexfilter", *argv], cwd=cwd, env=_env(),
                            stdin=subprocess.DEVNULL, stdout=follower, stderr=follower)
    os.close(follower)
    chunks = []
    while True:
        try:
            data = os.read(leader, 65536)
        except OSError:  # EIO: the child closed its end
            break
        if not data:
            break
        chunks.append(data)
    os.close(leader)
    return proc.wait(timeout=300), b"".join(chunks).decode("utf-8", "replace")


@pytest.mark.parametrize("quiet", [False, True])
def test_progress_bar_by_stage_on_a_terminal(small_scan, tmp_path, quiet):
    code, said = _run_on_a_pty(["closed", "scan.ply", "-o", "m.ply", "--backend", "qhull"]
                               + (["-q"] if quiet else []), tmp_path)
    assert code == 0, said
    # numba's colorama resets the terminal's colours at exit (an invisible ESC [0m)
    said = said.replace("\x1b[0m", "")
    if quiet:
        assert said == ""
    else:
        assert "Delaunay triangulation" in said and "stages" in said and "%|" in said
        assert "wrote m.ply" in said


def test_no_progress_bar_without_a_terminal(small_scan, tmp_path):
    proc = lexfilter_cli("closed", "scan.ply", "-o", "m.ply", "--backend", "qhull",
                         cwd=tmp_path)
    assert proc.returncode == 0
    assert "stages" not in proc.stderr and "%|" not in proc.stderr
