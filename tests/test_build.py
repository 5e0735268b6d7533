"""The engine is required: a failed build stops with one line saying what to install."""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_engine_build_without_a_compiler_fails_with_one_line_naming_the_packages(tmp_path):
    env = dict(os.environ, CC=str(tmp_path / "no-gcc"), CXX=str(tmp_path / "no-g++"))
    proc = subprocess.run(
        [sys.executable, "setup.py", "-q", "build_ext", "--build-temp", str(tmp_path / "t"),
         "--build-lib", str(tmp_path / "l")],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode != 0
    last = (proc.stderr or proc.stdout).strip().splitlines()[-1]
    assert last.startswith("lexfilter: cannot build the C++ engine: compilation failed")
    assert "apt-get install g++ libcgal-dev libgmp-dev libtbb-dev" in last
    assert not list((tmp_path / "l").rglob("_engine*.so"))
