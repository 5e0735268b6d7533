"""With real MeshLab 2020.09 (meshlabserver under xvfb-run): inputs and a native script made by
MeshLab, our filter added, run by `lexfilter script`, outputs loaded back by PyMeshLab and MeshLab.

Skipped when meshlabserver or xvfb-run is absent (CI installs ``meshlab xvfb``).
"""

import os
import re
import shutil
import subprocess
import sys

import pytest

pymeshlab = pytest.importorskip("pymeshlab")

from lexfilter.io._mlx import read_filter_script, write_filter_script  # noqa: E402

pytestmark = pytest.mark.skipif(
    not (shutil.which("meshlabserver") and shutil.which("xvfb-run")),
    reason="needs MeshLab's meshlabserver and xvfb-run (apt-get install meshlab xvfb)")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(os.path.dirname(__file__), "data")

# Poisson-disk sampling as MeshLab 2020.09 writes it (2020.09 filter and parameter names)
SAMPLING_2020 = """<!DOCTYPE FilterScript>
<FilterScript>
 <filter name="Poisson-disk Sampling">
  <Param value="{n}" type="RichInt" description="Number of samples" tooltip="" name="SampleNum"/>
  <Param value="0" min="0" max="3.4641" type="RichAbsPerc" description="Explicit Radius" tooltip="" name="Radius"/>
  <Param value="20" type="RichInt" description="MonterCarlo OverSampling" tooltip="" name="MontecarloRate"/>
  <Param value="false" type="RichBool" description="Save Montecarlo" tooltip="" name="SaveMontecarlo"/>
  <Param value="false" type="RichBool" description="Approximate Geodesic Distance" tooltip="" name="ApproximateGeodesicDistance"/>
  <Param value="false" type="RichBool" description="Base Mesh Subsampling" tooltip="" name="Subsample"/>
  <Param value="false" type="RichBool" description="Refine Existing Samples" tooltip="" name="RefineFlag"/>
  <Param value="0" type="RichMesh" description="Samples to be refined" tooltip="" name="RefineMesh"/>
  <Param value="true" type="RichBool" description="Best Sample Heuristic" tooltip="" name="BestSampleFlag"/>
  <Param value="10" type="RichInt" description="Best Sample Pool Size" tooltip="" name="BestSamplePool"/>
  <Param value="false" type="RichBool" description="Precise sample number" tooltip="" name="ExactNumFlag"/>
  <Param value="1" type="RichFloat" description="Radius Variance" tooltip="" name="RadiusVariance"/>
 </filter>
</FilterScript>
"""


def meshlabserver(*args, cwd):
    p = subprocess.run(["xvfb-run", "-a", "meshlabserver", *map(str, args)], cwd=cwd,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    return p.stdout + p.stderr


def test_meshlab_script_with_our_filter(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    # inputs made by MeshLab: spheres of two sizes sampled by its Poisson-disk filter
    for i, (sub, n) in enumerate([(4, 1500), (4, 1200)]):
        ms = pymeshlab.MeshSet()
        ms.create_sphere(subdiv=sub, radius=1.0 + i)
        ms.save_current_mesh(str(tmp_path / f"sphere{i}.ply"))
        (tmp_path / "sample.mlx").write_text(SAMPLING_2020.format(n=n))
        log = meshlabserver("-i", f"sphere{i}.ply", "-o", f"cloud{i}.ply", "-s", "sample.mlx",
                            cwd=tmp_path)
        assert re.search(r"saved as .*cloud%d\.ply \(\d+ vn 0 fn\)" % i, log), log
    # the native 2020.09 script (normals for point sets) is one MeshLab runs itself
    native = os.path.join(DATA, "normals_meshlab2020.mlx")
    log = meshlabserver("-i", "cloud0.ply", "-o", "normals.ply", "-m", "vn", "-s", native,
                        cwd=tmp_path)
    assert "saved as" in log
    # add our filter to it and run it through the command line
    steps = list(read_filter_script(native).steps)
    write_filter_script("mixed.mlx", steps + [("Lexicographic closed reconstruction",
                                               {"seedsource": "automatic"})])
    env = dict(os.environ, PYTHONPATH=ROOT)
    p = subprocess.run([sys.executable, "-m", "lexfilter", "script", "mixed.mlx", "cloud0.ply",
                        "cloud1.ply", "-o", "out", "-j", "2", "--project", "--report",
                        "report.json"], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "2 ok, 0 failed" in p.stdout
    for i in range(2):
        out = tmp_path / "out" / f"cloud{i}.ply"
        ms = pymeshlab.MeshSet()                       # back in PyMeshLab
        ms.load_new_mesh(str(out))
        faces = ms.current_mesh().face_number()
        assert faces > 0 and ms.current_mesh().vertex_number() > 1000
        ms.load_project(str(tmp_path / "out" / f"cloud{i}.mlp"))
        # back in MeshLab 2020.09: the mesh, and the project with both layers
        log = meshlabserver("-i", out, "-o", tmp_path / f"re{i}.ply", cwd=tmp_path)
        assert re.search(r"\(\d+ vn %d fn\)" % faces, log), log
    log = meshlabserver("-p", tmp_path / "out" / "cloud0.mlp", "-o", tmp_path / "layer0.ply",
                        "-l", "0", cwd=tmp_path)
    assert re.search(r"\(\d+ vn 0 fn\)", log), log   # the project's layer 0 is the cloud
