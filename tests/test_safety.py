"""Data loss and safety holes of issue 21, one regression test (or more) per item.

The data-loss items (1, 2) run the command line as a subprocess with the
arguments the shell would pass (globs expanded), as typed in the issue.
"""

import contextlib
import glob
import json
import os
import resource
import subprocess
import sys
import warnings

import numpy as np
import pytest

from lexfilter import FileFormatError, FilterScriptError, reconstruct_closed
from lexfilter.io._pickpoints import MAX_PICKED_POINTS, read_pickpoints, write_pickpoints

from _clouds import sphere, write_ply

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))


def cli(*args, cwd=None, timeout=600):
    return subprocess.run([sys.executable, "-m", "lexfilter", *map(str, args)], env=ENV,
                          capture_output=True, text=True, cwd=cwd, timeout=timeout)


def _scans(folder, names=("a", "b", "c"), n=300):
    folder.mkdir(exist_ok=True)
    for i, name in enumerate(names):
        write_ply(folder / f"{name}.ply", sphere(n, sigma=0.01, seed=i), binary=True)
    return folder


def _dead_pid():
    p = subprocess.Popen(["true"])
    p.wait()
    return p.pid


def _files_under(path):
    return sorted(os.path.relpath(os.path.join(d, f), path)
                  for d, _, fs in os.walk(path) for f in fs)


# ---------------------------------------------------------------- 1. --report

def test_report_glob_typo_does_not_overwrite_a_scan(tmp_path):
    """Regression: `lexfilter batch --report scans/*.ply -o out --filter closed` replaced
    scans/a.ply with the JSON report, processed b and c, and exited with 0."""
    pytest.importorskip("pymeshlab")
    _scans(tmp_path / "scans")
    before = (tmp_path / "scans" / "a.ply").read_bytes()
    expanded = sorted(glob.glob("scans/*.ply", root_dir=tmp_path))  # what the shell passes
    p = cli("batch", "--report", *expanded, "-o", "out", "--filter", "closed", cwd=tmp_path)
    assert p.returncode == 1, p.stdout + p.stderr
    assert "--report 'scans/a.ply' exists and is not a lexfilter report" in p.stderr
    assert "shell glob" in p.stderr
    assert (tmp_path / "scans" / "a.ply").read_bytes() == before
    assert not (tmp_path / "out").exists()  # nothing was processed


@pytest.mark.parametrize("target", ["input", "output", "other_file", "folder"])
def test_report_never_replaces_an_input_an_output_or_another_file(tmp_path, target):
    """Regression: --report naming the file being processed, or an output just written,
    replaced it."""
    pytest.importorskip("pymeshlab")
    _scans(tmp_path / "scans", names=("a", "b"))
    out = tmp_path / "out"
    out.mkdir()
    path = {"input": tmp_path / "scans" / "b.ply", "output": out / "b.ply",
            "other_file": tmp_path / "notes.json", "folder": tmp_path / "somewhere"}[target]
    if target == "other_file":
        path.write_text('{"my": "data"}\n')
    elif target == "folder":
        path.mkdir()
    before = path.read_bytes() if path.is_file() else None
    p = cli("batch", tmp_path / "scans", "-o", out, "--filter", "closed", "--report", path)
    assert p.returncode == 1, p.stdout + p.stderr
    assert "--report" in p.stderr and "refusing to replace it" in p.stderr
    assert os.listdir(out) == []  # before any work
    if before is not None:
        assert path.read_bytes() == before


def test_report_replaces_an_earlier_report(tmp_path):
    pytest.importorskip("pymeshlab")
    _scans(tmp_path / "scans", names=("a",))
    report = tmp_path / "r.json"
    for i in range(2):  # the same command twice: the report is rewritten
        p = cli("batch", tmp_path / "scans", "-o", tmp_path / f"out{i}", "--filter", "closed",
                "--report", report)
        assert p.returncode == 0, p.stderr
        assert json.loads(report.read_text())["files"][0]["output"].endswith(f"out{i}/a.ply")


# ---------------------------------------------------------------- 2. --project

@pytest.mark.parametrize("where", ["output_folder", "next_to_input"])
def test_project_does_not_replace_an_existing_mlp(tmp_path, where):
    """Regression: --project silently replaced an existing <name>.mlp without --overwrite,
    in the output folder and next to the input when the output sits there."""
    pytest.importorskip("pymeshlab")
    scans = _scans(tmp_path / "scans", names=("a", "b"))
    if where == "output_folder":
        out, mlp = tmp_path / "out", tmp_path / "out" / "a.mlp"
        out.mkdir()
        args = ("batch", scans, "-o", out, "--filter", "closed", "--project")
    else:  # the output next to the input: lexfilter closed scans/a.ply -o scans/a_mesh.ply
        mlp = scans / "a_mesh.mlp"
        args = ("closed", scans / "a.ply", "-o", scans / "a_mesh.ply", "--project")
    mlp.write_text("my own project\n")
    p = cli(*args)
    assert p.returncode in (2, 3), p.stdout + p.stderr
    assert "a_mesh.mlp" in p.stdout + p.stderr or "a.mlp" in p.stdout + p.stderr
    assert "exists; pass --overwrite" in p.stdout + p.stderr
    assert mlp.read_text() == "my own project\n"
    p = cli(*args, "--overwrite")
    assert p.returncode == 0, p.stdout + p.stderr
    assert "<MeshLabProject>" in mlp.read_text()


# ---------------------------------------------------------------- 3. .pp from devices, FIFOs

def _pp_script(path, ppfile):
    path.write_text(
        '<!DOCTYPE FilterScript>\n<FilterScript>\n <filter name="Lexicographic closed '
        'reconstruction">\n  <Param type="RichEnum" name="seedsource" value="2" '
        f'enum_cardinality="4"/>\n  <Param type="RichString" name="ppfile" value="{ppfile}"/>\n'
        ' </filter>\n</FilterScript>\n')
    return path


@pytest.mark.parametrize("kind", ["dev_zero", "fifo", "folder"])
@pytest.mark.parametrize("how", ["--pp", "mlx"])
def test_pickpoints_from_devices_fifos_and_folders_refused(tmp_path, kind, how):
    """Regression: `--pp /dev/zero` read without limit (all of RAM), `--pp fifo.pp` hung for
    ever (also through ppfile= in a .mlx), `--pp DIR` was a raw IsADirectoryError."""
    pytest.importorskip("pymeshlab")
    cloud = write_ply(tmp_path / "cloud.ply", sphere(300), binary=True)
    pp = {"dev_zero": "/dev/zero", "fifo": str(tmp_path / "fifo.pp"),
          "folder": str(tmp_path)}[kind]
    if kind == "fifo":
        os.mkfifo(pp)
    what = {"dev_zero": "a device", "fifo": "a FIFO", "folder": "a folder"}[kind]

    def limited():  # a regression must not take the machine with it
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))

    if how == "--pp":
        args = ["closed", cloud, "-o", tmp_path / "m.ply", "--pp", pp]
    else:
        args = ["script", _pp_script(tmp_path / "s.mlx", pp), cloud, "-o", tmp_path / "o"]
    p = subprocess.run([sys.executable, "-m", "lexfilter", *map(str, args)], env=ENV,
                       capture_output=True, text=True, timeout=120, preexec_fn=limited)
    assert p.returncode == 3, p.stdout + p.stderr
    assert f"is {what}, not a regular file; refused" in p.stdout + p.stderr
    assert "Traceback" not in p.stderr


def test_pickpoints_point_count_capped(tmp_path):
    """Regression: an 800k-point .pp under the size cap cost 43 s on a 2k cloud."""
    rng = np.random.default_rng(0)
    path = tmp_path / "many.pp"
    write_pickpoints(path, rng.normal(size=(MAX_PICKED_POINTS + 1, 3)))
    with pytest.raises(FileFormatError, match=f"more than {MAX_PICKED_POINTS:,} points"):
        read_pickpoints(path)
    write_pickpoints(path, rng.normal(size=(MAX_PICKED_POINTS, 3)))
    assert read_pickpoints(path).points.shape == (MAX_PICKED_POINTS, 3)


# ---------------------------------------------------------------- 4, 6. headers

def _ply_header(n, fmt="binary_little_endian"):
    return (f"ply\nformat {fmt} 1.0\nelement vertex {n}\nproperty float x\n"
            f"property float y\nproperty float z\nend_header\n").encode()


def _peak_of_child(args):
    """Exit code, output and peak RSS (bytes) of one `lexfilter` run in a fresh process."""
    code = ("import json, resource, subprocess, sys\n"
            "p = subprocess.run(sys.argv[1:], capture_output=True, text=True)\n"
            "peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024\n"
            "print(json.dumps([p.returncode, p.stdout + p.stderr, peak]))\n")
    out = subprocess.run([sys.executable, "-c", code, sys.executable, "-m", "lexfilter",
                          *map(str, args)], env=ENV, capture_output=True, text=True,
                         check=True, timeout=600)
    return json.loads(out.stdout)


def test_declared_counts_are_checked_before_loading(tmp_path):
    """Regression: a 48 KB PLY whose header declares 30M vertices used 2.4 GB of RSS with
    --max-memory 100M, then failed with "Unexpected EOF"."""
    pytest.importorskip("pymeshlab")
    path = tmp_path / "liar.ply"
    path.write_bytes(_ply_header(30_000_000) + sphere(4000).astype("<f4").tobytes())
    code, text, peak = _peak_of_child(["closed", path, "-o", tmp_path / "m.ply",
                                       "--max-memory", "100M"])
    assert code == 3, text
    assert "declares 30,000,000 vertices" in text and "the body has 48,000" in text
    assert peak < 600 * 2**20, peak  # the interpreter and imports, nothing allocated for the file


def test_declared_counts_meet_the_memory_guard(tmp_path):
    """A file that really holds what it declares is refused by the guard before loading."""
    pytest.importorskip("pymeshlab")
    path = tmp_path / "big.ply"
    n = 30_000_000
    with open(path, "wb") as fh:  # sparse: 360 MB declared, no disk used
        fh.write(_ply_header(n))
        fh.truncate(len(_ply_header(n)) + 12 * n)
    code, text, peak = _peak_of_child(["closed", path, "-o", tmp_path / "m.ply",
                                       "--max-memory", "100M"])
    assert code == 3, text
    assert "declares 30,000,000 vertices" in text and "estimated" in text
    assert "--ignore-memory-limit" in text
    assert peak < 600 * 2**20, peak


@pytest.mark.parametrize("count,match", [
    ("-5", "declares -5 'vertex' elements"),
    ("2000000000", "need at least 24,000,000,000 bytes"),
    ("1e9", "is not an integer"),
])
def test_negative_and_absurd_counts_are_clear_errors(tmp_path, count, match):
    """Regression: -5 gave `vector::_M_default_append`, 2e9 `std::bad_alloc`."""
    pytest.importorskip("pymeshlab")
    path = tmp_path / "bad.ply"
    path.write_bytes(_ply_header(count) + sphere(100).astype("<f4").tobytes())
    p = cli("closed", path, "-o", tmp_path / "m.ply")
    assert p.returncode == 3, p.stdout + p.stderr
    assert match in p.stderr, p.stderr


@pytest.mark.parametrize("fmt", ["ascii", "binary_little_endian"])
def test_ply_declaring_fewer_vertices_than_its_body_is_refused(tmp_path, fmt):
    """Regression: a PLY header declaring 1000 of the 2000 vertices of its body was read
    as the first 1000 points, silently."""
    pytest.importorskip("pymeshlab")
    pts = sphere(2000)
    path = tmp_path / "short.ply"
    body = pts.astype("<f4").tobytes() if fmt != "ascii" else \
        "".join(f"{x:.7g} {y:.7g} {z:.7g}\n" for x, y, z in pts).encode()
    path.write_bytes(_ply_header(1000, fmt) + body)
    p = cli("closed", path, "-o", tmp_path / "m.ply")
    assert p.returncode == 3, p.stdout + p.stderr
    assert "more" in p.stderr and "than declared" in p.stderr
    assert not (tmp_path / "m.ply").exists()
    path.write_bytes(_ply_header(2000, fmt) + body)  # the honest file goes through
    assert cli("closed", path, "-o", tmp_path / "m.ply").returncode == 0


# ---------------------------------------------------------------- 5. tiny / huge coordinates

@pytest.fixture(scope="module")
def unit_sphere():
    pts = sphere(2000, seed=0)
    return pts, reconstruct_closed(pts)


@pytest.mark.parametrize("backend", ["cgal", "qhull"])
@pytest.mark.parametrize("scale", [1e-55, 1e-70, 1e-200, 1e40, 1e48])
def test_tiny_and_huge_coordinates_give_the_unit_sphere_faces(unit_sphere, backend, scale):
    """Regression: the unit sphere scaled to 1e-55 gave 3732 faces, 153 of 2000 points
    dropped and 13 non-manifold edges, with exit 0; at 1e-70 "probably an open surface"."""
    from lexfilter.geometry._delaunay import _cgal_built
    if backend == "cgal" and not _cgal_built():
        pytest.skip("CGAL extension not built")
    pts, ref = unit_sphere
    assert ref.faces.shape == (3996, 3) and ref.topology.watertight and ref.topology.genus == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no point dropped, no warning
        got = reconstruct_closed(pts * scale, backend=backend)
    assert got.topology.watertight and got.topology.genus == 0
    assert got.info.points_used == 2000 and got.info.dropped_points.size == 0
    if backend == "cgal":  # the reference ran on CGAL: same faces, face for face
        assert np.array_equal(got.faces, ref.faces)
    else:
        assert got.faces.shape == (3996, 3)


@pytest.mark.parametrize("scale", [1.0, 1e-9, 1e9, 1e-15, 1e15])
def test_ordinary_extents_are_not_rescaled(scale):
    """Outputs of ordinary clouds must stay bit-for-bit those of earlier versions."""
    from lexfilter import Reconstructor
    assert Reconstructor(sphere(50) * scale).scale == 1.0


def test_rescaled_seeds_and_cech_radius_follow_the_points():
    from lexfilter import Reconstructor, reconstruct_open
    pts, s = sphere(800, seed=3), 1e-60
    ref = reconstruct_closed(pts, inside=[[0, 0, 0]], outside=[[3, 0, 0]])
    got = reconstruct_closed(pts * s, inside=[[0, 0, 0]], outside=[[3 * s, 0, 0]])
    assert np.array_equal(got.faces, ref.faces)
    nrm = pts / np.linalg.norm(pts, axis=1, keepdims=True)
    assert np.array_equal(reconstruct_closed(pts * s, normals=nrm).faces,
                          reconstruct_closed(pts, normals=nrm).faces)
    assert Reconstructor(pts * s).scale != 1.0
    a = np.linspace(0, 2 * np.pi, 12, endpoint=False)
    circle = np.stack([0.8 * np.cos(a), 0.8 * np.sin(a), np.full(12, 0.6)], axis=1)
    ring = [int(np.argmin(np.linalg.norm(pts - c, axis=1))) for c in circle]
    ring.append(ring[0])
    ref_open = reconstruct_open(pts, boundary=ring, complex="cech", radius=0.2)
    got_open = reconstruct_open(pts * s, boundary=ring, complex="cech", radius=0.2 * s)
    assert np.array_equal(got_open.faces, ref_open.faces)


# ---------------------------------------------------------------- 7. paths outside -o

@pytest.mark.parametrize("opt,value", [("--suffix", "/../../escaped"),
                                       ("--ext", "ply/../../../x.ply")])
def test_suffix_and_ext_cannot_leave_the_output_folder(tmp_path, opt, value):
    """Regression: they wrote outside -o OUTDIR, with the record in ../.lexfilter/."""
    pytest.importorskip("pymeshlab")
    work = tmp_path / "a" / "b" / "c"
    work.mkdir(parents=True)
    _scans(work / "scans", names=("a",))
    before = _files_under(tmp_path)
    p = cli("batch", "scans", "-o", "out", "--filter", "closed", opt, value, cwd=work)
    assert p.returncode == 1, p.stdout + p.stderr
    assert "must stay inside the output folder" in p.stderr
    assert _files_under(tmp_path) == before


# ---------------------------------------------------------------- 8. leftovers

def test_one_file_command_removes_its_stale_temp_file(tmp_path):
    """Regression: a SIGKILL during the save of `closed` left .out.tmp-PID.ply, which only
    `batch` ever cleaned."""
    pytest.importorskip("pymeshlab")
    cloud = write_ply(tmp_path / "cloud.ply", sphere(300), binary=True)
    stale = tmp_path / f".out.tmp-{_dead_pid()}.ply"
    stale.write_bytes(b"\0" * 528_000)
    foreign = tmp_path / f".other.tmp-{_dead_pid()}.ply"  # not this command's
    foreign.write_bytes(b"x")
    p = cli("closed", cloud, "-o", tmp_path / "out.ply")
    assert p.returncode == 0, p.stderr
    assert not stale.exists() and foreign.exists()


def test_batch_removes_stale_record_temp_files(tmp_path):
    """Regression: a disk full during the record write left a 0-byte
    .lexfilter/<name>.json.tmpPID that the clean-up pattern did not match."""
    pytest.importorskip("pymeshlab")
    scans = _scans(tmp_path / "scans", names=("a",))
    rec = tmp_path / "out" / ".lexfilter"
    rec.mkdir(parents=True)
    stale = rec / f"a.ply.json.tmp{_dead_pid()}"
    stale.write_bytes(b"")
    live = rec / f"b.ply.json.tmp{os.getpid()}"  # a running writer's: kept
    live.write_bytes(b"")
    p = cli("batch", scans, "-o", tmp_path / "out", "--filter", "closed")
    assert p.returncode == 0, p.stderr
    assert not stale.exists() and live.exists()


@pytest.fixture
def full_disk(tmp_path):
    """A 2 MiB tmpfs, filled up; skipped where mounting is not allowed."""
    mnt = tmp_path / "small"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a small tmpfs here (needs root)")
    try:
        with contextlib.suppress(OSError), open(mnt / "filler", "wb") as fh:
            while True:
                fh.write(b"\0" * 4096)
                fh.flush()
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], check=True)


def test_full_disk_during_the_record_leaves_no_temp_file(full_disk):
    from lexfilter.batch import _atomic_json
    with pytest.raises(FileFormatError, match="No space left on device"):
        _atomic_json(full_disk / "rec.json", {"x": "y" * 100_000})
    assert sorted(os.listdir(full_disk)) == ["filler"]


def test_full_disk_during_the_save_says_so(full_disk, tmp_path):
    """Regression: a full disk gave PyMeshLab's "Output Stream Error"."""
    pytest.importorskip("pymeshlab")
    from lexfilter.batch import Task, process_file
    cloud = write_ply(tmp_path / "cloud.ply", sphere(3000), binary=True)
    r = process_file(cloud, full_disk / "m.ply", Task("closed"), record=False)
    assert r.status == "failed" and "the disk is full" in r.error, r.error
    assert sorted(os.listdir(full_disk)) == ["filler"]


# ---------------------------------------------------------------- 9. messages

def test_output_that_is_a_folder_is_named_so(tmp_path):
    """Regression: `-o existing_dir --overwrite` said "Unknown format for save: tmp-24601"."""
    pytest.importorskip("pymeshlab")
    cloud = write_ply(tmp_path / "cloud.ply", sphere(300), binary=True)
    (tmp_path / "meshes").mkdir()
    p = cli("closed", cloud, "-o", tmp_path / "meshes", "--overwrite")
    assert p.returncode != 0
    assert "is a folder; give a file name" in p.stderr and "tmp-" not in p.stderr


@pytest.mark.parametrize("where", ["ours"])
def test_inf_in_a_script_is_refused_before_any_work(tmp_path, where):
    """Regression: `inf` passed the up-front check and failed every file at run time
    (exit 3 instead of 1)."""
    pytest.importorskip("pymeshlab")
    if where == "ours":
        step = ('<filter name="Lexicographic closed reconstruction">\n'
                '  <Param type="RichFloat" name="minpersistence" value="inf"/>\n </filter>')
    else:
        step = ('<filter name="Compute normals for point sets">\n'
                '  <Param type="RichInt" name="K" value="10"/>\n'
                '  <Param type="RichFloat" name="smoothiter" value="inf"/>\n </filter>')
    script = tmp_path / "s.mlx"
    script.write_text(f"<!DOCTYPE FilterScript>\n<FilterScript>\n {step}\n</FilterScript>\n")
    from lexfilter.io._mlx import validate_filter_script
    if where == "ours":
        with pytest.raises(FilterScriptError, match=r"s.mlx:4: .*finite number, got 'inf'"):
            validate_filter_script(script)
    _scans(tmp_path / "scans", names=("a", "b"))
    p = cli("script", script, tmp_path / "scans", "-o", tmp_path / "out")
    assert p.returncode == 1, p.stdout + p.stderr
    assert "s.mlx:4" in p.stderr and not (tmp_path / "out").exists()


def test_refused_name_collision_leaves_no_output_folder(tmp_path):
    """Regression: a refused collision (a.ply and a.xyz both -> out/a.ply) left an empty
    output folder."""
    pytest.importorskip("pymeshlab")
    scans = _scans(tmp_path / "scans", names=("a",))
    np.savetxt(scans / "a.xyz", sphere(300))
    p = cli("batch", scans, "-o", tmp_path / "out", "--filter", "closed")
    assert p.returncode == 1 and "would both write" in p.stderr
    assert not (tmp_path / "out").exists()


def test_newline_in_a_file_name_keeps_the_summary_table(tmp_path):
    pytest.importorskip("pymeshlab")
    scans = _scans(tmp_path / "scans", names=("plain", "two\nlines"))
    p = cli("batch", scans, "-o", tmp_path / "out", "--filter", "closed")
    assert p.returncode == 0, p.stderr
    table = p.stdout.strip().splitlines()
    assert len(table) == 1 + 2 + 1, p.stdout  # header, two rows, totals
    assert any("two\\nlines.ply" in row for row in table)


# ---------------------------------------------------------------- 10. the estimate bounds the peak

def test_memory_estimate_is_an_upper_bound_of_the_measured_peak(tmp_path):
    """Regression: 693 MiB estimated against 834 MiB measured (whole process) for 300k
    points, so a limit between the two was accepted and then exceeded. Measure the peak of
    a real run; a limit just below it must be refused up front."""
    pytest.importorskip("pymeshlab")
    cloud = write_ply(tmp_path / "cloud.ply", sphere(100_000), binary=True)
    code, text, peak = _peak_of_child(["closed", cloud, "-o", tmp_path / "m.ply", "-q"])
    assert code == 0, text
    limit = int(0.97 * peak)
    code, text, _ = _peak_of_child(["closed", cloud, "-o", tmp_path / "m2.ply", "-q",
                                    "--max-memory", limit])
    assert code == 3 and "estimated" in text, (peak, text)
    assert not (tmp_path / "m2.ply").exists()
