"""The engine's shared LSD radix sort (engine/src/radix_sort.hpp) is stable
and thread-count independent: a small C++ program compiled against the
header compares it with std::stable_sort on keys with many ties.

Its callers' own tests (the triangle order, the voids) meet few exact ties
whose order would show; this checks the sort itself.
"""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_radix_sort_is_stable_for_any_thread_count(tmp_path):
    cxx = shutil.which("g++")
    if cxx is None:
        pytest.skip("no g++ (the engine's build needs it too)")
    exe = tmp_path / "radix_sort_check"
    subprocess.run([cxx, "-O2", "-std=c++17", "-DCGAL_LINKED_WITH_TBB",
                    f"-I{ROOT / 'engine' / 'include'}", f"-I{ROOT / 'engine' / 'src'}",
                    str(ROOT / "tests" / "cpp" / "radix_sort_check.cpp"), "-o", str(exe),
                    "-ltbb"], check=True, capture_output=True)
    run = subprocess.run([str(exe)], capture_output=True, text=True)
    lines = run.stdout.splitlines()
    assert run.returncode == 0, run.stdout + run.stderr
    assert len(lines) == 6 and all("same as std::stable_sort" in line for line in lines), lines
