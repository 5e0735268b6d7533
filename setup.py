"""Build hooks: the C++ engine and the plugin manifest.

All metadata lives in setup.cfg. This file only adds

* ``lexfilter._engine``, the C++17 engine (engine/, on CGAL's
  ``Delaunay_triangulation_3``; Debian: ``libcgal-dev libgmp-dev libtbb-dev``)
  with its pybind11 binding (bindings/python/). It is required: without a
  compiler or the CGAL headers the install fails with one line saying what
  to apt-get. TBB (parallel insertion) is linked only when its headers are
  found.
* a copy of the repository-root ``plugin_manifest.json`` (when present) into
  the package as ``lexfilter/plugin_manifest.json`` (wheels and plain
  installs; an editable install reads the root file from the source tree).

Environment switches: ``LEXFILTER_NO_TBB=1`` builds the engine without TBB,
``LEXFILTER_CGAL_INCLUDE`` adds an include directory (e.g. a CGAL outside
/usr/include).
"""
import glob
import os
import shutil
import sys
import sysconfig
from pathlib import Path

from pybind11.setup_helpers import Pybind11Extension
from pybind11.setup_helpers import build_ext as _pybind11_build_ext
from setuptools import setup
from setuptools.command.build_py import build_py as _build_py

HERE = Path(__file__).resolve().parent
ENGINE_NAME = "lexfilter._engine"
ENGINE_APT = "apt-get install g++ libcgal-dev libgmp-dev libtbb-dev libeigen3-dev"
MANIFEST = "plugin_manifest.json"


def _include_dirs():
    dirs = []
    for var in ("LEXFILTER_CGAL_INCLUDE", "CPATH", "CPLUS_INCLUDE_PATH"):
        dirs += [d for d in os.environ.get(var, "").split(os.pathsep) if d]
    if os.environ.get("CONDA_PREFIX"):
        dirs.append(os.path.join(os.environ["CONDA_PREFIX"], "include"))
    multiarch = sysconfig.get_config_var("MULTIARCH")  # Debian: gmp.h lives there
    for base in ("/usr/local/include", "/usr/include"):
        dirs.append(base)
        if multiarch:
            dirs.append(os.path.join(base, multiarch))
        else:
            dirs += sorted(glob.glob(os.path.join(base, "*-linux-gnu*")))
    return dirs


def _find_header(relpath):
    for d in _include_dirs():
        if os.path.isfile(os.path.join(d, relpath)):
            return d
    return None


def _env_flag(name):
    return os.environ.get(name, "").strip().lower() not in ("", "0", "false", "no")


def _cgal_flags():
    """Include dirs, macros and libraries for CGAL (and TBB, GMP) on this machine."""
    define_macros = [("NDEBUG", None), ("CGAL_NDEBUG", None)]
    libraries = []
    include_dirs = []
    # Eigen: the principal axes of a selected region (engine/src/selection.cpp)
    eigen = _find_header(os.path.join("eigen3", "Eigen", "Core"))
    if eigen:
        include_dirs.append(os.path.join(eigen, "eigen3"))
    extra = os.environ.get("LEXFILTER_CGAL_INCLUDE")
    if extra:
        include_dirs.append(extra)
    if not _env_flag("LEXFILTER_NO_TBB") and (
            _find_header("tbb/parallel_for.h") or _find_header("oneapi/tbb.h")):
        define_macros.append(("CGAL_LINKED_WITH_TBB", None))
        # CGAL's concurrent containers use tbb::scalable_allocator
        libraries += ["tbb", "tbbmalloc"]
    # exact fallbacks of the filtered predicates use GMP/MPFR when present
    # (CGAL otherwise falls back to Boost.Multiprecision, header-only)
    if _find_header("gmp.h"):
        libraries.append("gmp")
        if _find_header("mpfr.h"):
            libraries.append("mpfr")
    # Eigen (header-only): the vote of the automatic labelling (autolabel.cpp)
    eigen = _find_header("eigen3/Eigen/Sparse")
    if eigen:
        include_dirs.append(os.path.join(eigen, "eigen3"))
    return include_dirs, define_macros, libraries


def _version():
    text = (HERE / "lexfilter" / "__init__.py").read_text()
    return next(line.split('"')[1] for line in text.splitlines()
                if line.startswith("__version__ ="))


def _engine_extension():
    """The C++ engine (engine/) and its Python binding (bindings/python/): required."""
    sources = sorted(glob.glob("engine/src/*.cpp")) + sorted(glob.glob("bindings/python/*.cpp"))
    # the headers too: an edit of one alone rebuilds the engine
    headers = sorted(glob.glob("engine/include/lexfilter/*.hpp") + glob.glob("engine/src/*.hpp")
                     + glob.glob("bindings/python/*.hpp"))
    include_dirs, define_macros, libraries = _cgal_flags()
    return Pybind11Extension(
        ENGINE_NAME,
        sources,
        depends=headers,
        cxx_std=17,
        include_dirs=["engine/include"] + include_dirs,
        define_macros=define_macros + [("LEXFILTER_VERSION", f'"{_version()}"')],
        libraries=libraries,
        # no fused multiply-add: the triangle order must round as the
        # reference (NumPy/numba) arithmetic does, bit for bit
        extra_compile_args=["-O3", "-ffp-contract=off"],
    )


def _engine_failure(reason):
    """One line saying why the engine cannot be built and what to install."""
    raise SystemExit(f"lexfilter: cannot build the C++ engine: {reason}; {ENGINE_APT}")


class build_ext(_pybind11_build_ext):
    """Build the engine; on failure stop with one line saying what to install."""

    def build_extensions(self):
        if not _find_header("CGAL/Delaunay_triangulation_3.h"):
            _engine_failure("CGAL headers not found (CGAL/Delaunay_triangulation_3.h)")
        if not _find_header(os.path.join("eigen3", "Eigen", "Core")):
            _engine_failure("Eigen headers not found (eigen3/Eigen/Core)")
        try:
            super().build_extensions()
        except Exception as exc:  # CompileError, LinkError, missing compiler...
            # the compiler's own output is above; this is the line to act on
            _engine_failure(f"compilation failed ({type(exc).__name__})")


# What `lexfilter install-meshlab-plugin` builds the MeshLab plugin from: a
# wheel ships them as lexfilter/_plugin_source/ (the checkout's layout), so
# that a non-editable install needs no --source
PLUGIN_SOURCES = ["meshlab_plugin/*.txt", "meshlab_plugin/*.cpp", "meshlab_plugin/*.h",
                  "meshlab_plugin/*.sh", "meshlab_plugin/*.py", "meshlab_plugin/tests/*.cpp",
                  "engine/include/lexfilter/*.hpp", "engine/src/*.cpp", "engine/src/*.hpp",
                  MANIFEST, "lexfilter/__init__.py"]


def _plugin_source_files():
    return sorted({f for pattern in PLUGIN_SOURCES for f in glob.glob(str(HERE / pattern))})


class build_py(_build_py):
    """Also ship the repository-root plugin_manifest.json inside the package, and the
    MeshLab plugin's sources (non-editable builds)."""

    def run(self):
        super().run()
        src = HERE / MANIFEST
        # editable installs import the source tree, where lexfilter reads the
        # root file itself; a copy there would only go stale
        if not src.is_file() or getattr(self, "editable_mode", False):
            return
        dst = Path(self.build_lib) / "lexfilter" / MANIFEST
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dst)
        for f in _plugin_source_files():
            out = Path(self.build_lib) / "lexfilter" / "_plugin_source" / Path(f).relative_to(HERE)
            out.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(f, out)

    def get_outputs(self, *args, **kwargs):
        outputs = list(super().get_outputs(*args, **kwargs))
        if (HERE / MANIFEST).is_file() and not getattr(self, "editable_mode", False):
            dst = os.path.join(self.build_lib, "lexfilter", MANIFEST)
            if dst not in outputs:
                outputs.append(dst)
            outputs += [os.path.join(self.build_lib, "lexfilter", "_plugin_source",
                                     os.path.relpath(f, HERE)) for f in _plugin_source_files()]
        return outputs


setup(
    ext_modules=[_engine_extension()],
    cmdclass={"build_ext": build_ext, "build_py": build_py},
)
