"""Build hooks: the optional CGAL Delaunay extension and the plugin manifest.

All metadata lives in setup.cfg. This file only adds

* ``lexfilter.geometry._cgal_delaunay``, a pybind11 C++17 module on CGAL's
  ``Delaunay_triangulation_3`` (Debian: ``libcgal-dev libgmp-dev libtbb-dev``).
  It is optional: when the CGAL headers are missing, or compiling, linking or
  importing the module fails, the build prints one line saying why and the
  package installs without it (the qhull backend is used). TBB (parallel
  insertion) is linked only when its headers are found.
* a copy of the repository-root ``plugin_manifest.json`` (when present) into
  the package as ``lexfilter/plugin_manifest.json`` (wheels and plain
  installs; an editable install reads the root file from the source tree).

Environment switches: ``LEXFILTER_NO_CGAL=1`` skips the extension,
``LEXFILTER_NO_TBB=1`` builds it without TBB, ``LEXFILTER_CGAL_INCLUDE`` adds
an include directory (e.g. a CGAL outside /usr/include).
"""
import glob
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

from pybind11.setup_helpers import Pybind11Extension
from pybind11.setup_helpers import build_ext as _pybind11_build_ext
from setuptools import setup
from setuptools.command.build_py import build_py as _build_py

HERE = Path(__file__).resolve().parent
EXT_NAME = "lexfilter.geometry._cgal_delaunay"
ENGINE_NAME = "lexfilter._engine"
ENGINE_APT = "apt-get install g++ libcgal-dev libgmp-dev libtbb-dev"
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


def _cgal_extension():
    """The extension, configured for what this machine has."""
    define_macros = [("NDEBUG", None), ("CGAL_NDEBUG", None)]
    libraries = []
    include_dirs = []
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
    return Pybind11Extension(
        EXT_NAME,
        ["lexfilter/geometry/_cgal_delaunay.cpp"],
        cxx_std=17,
        include_dirs=include_dirs,
        define_macros=define_macros,
        libraries=libraries,
        extra_compile_args=["-O3"],
    )


def _version():
    text = (HERE / "lexfilter" / "__init__.py").read_text()
    return next(line.split('"')[1] for line in text.splitlines()
                if line.startswith("__version__ ="))


def _engine_extension():
    """The C++ engine (engine/) and its Python binding (bindings/python/): required."""
    sources = sorted(glob.glob("engine/src/*.cpp")) + sorted(glob.glob("bindings/python/*.cpp"))
    ext = _cgal_extension()
    return Pybind11Extension(
        ENGINE_NAME,
        sources,
        cxx_std=17,
        include_dirs=["engine/include"] + ext.include_dirs,
        define_macros=ext.define_macros + [("LEXFILTER_VERSION", f'"{_version()}"')],
        libraries=ext.libraries,
        extra_compile_args=["-O3"],
    )


def _engine_failure(reason):
    """One line saying why the engine cannot be built and what to install."""
    raise SystemExit(f"lexfilter: cannot build the C++ engine: {reason}; {ENGINE_APT}")


def _skip_message(reason):
    return f"lexfilter: CGAL backend not built: {reason}; the qhull backend will be used"


class build_ext(_pybind11_build_ext):
    """Build the CGAL extension if possible; never fail the install over it."""

    def _skip(self, reason):
        print(_skip_message(reason), file=sys.stderr, flush=True)
        # a module left by an earlier build (pip builds in-tree, build/lib is
        # reused) must not be shipped in its place
        stale = self.get_ext_fullpath(EXT_NAME)
        if os.path.exists(stale):
            os.remove(stale)
        # the install must then not look for the missing file
        self.extensions = [e for e in self.extensions if e.name != EXT_NAME]

    def build_extensions(self):
        if not _find_header("CGAL/Delaunay_triangulation_3.h"):
            _engine_failure("CGAL headers not found (CGAL/Delaunay_triangulation_3.h)")
        engine = [e for e in self.extensions if e.name == ENGINE_NAME]
        self.extensions = [e for e in self.extensions if e.name != ENGINE_NAME]
        try:
            for ext in engine:
                self.build_extension(ext)
        except Exception as exc:  # CompileError, LinkError, missing compiler...
            # the compiler's own output is above; this is the line to act on
            _engine_failure(f"compilation failed ({type(exc).__name__})")
        finally:
            self.extensions = engine + self.extensions
        self._build_optional_cgal()

    def _build_optional_cgal(self):
        if _env_flag("LEXFILTER_NO_CGAL"):
            return self._skip("LEXFILTER_NO_CGAL is set")
        optional = [e for e in self.extensions if e.name == EXT_NAME]
        try:
            for ext in optional:
                self.build_extension(ext)
        except Exception as exc:  # CompileError, LinkError, missing compiler...
            text = " ".join(str(exc).split())
            if len(text) > 120:  # the compiler's own output is above
                text = text[:117] + "..."
            return self._skip(f"compilation failed ({type(exc).__name__}: {text})")
        # catch unresolved symbols (e.g. a missing library) now, not at import
        for ext in list(self.extensions):
            path = self.get_ext_fullpath(ext.name)
            if ext.name == EXT_NAME and os.path.exists(path):
                reason = self._import_error(path)
                if reason:
                    return self._skip(f"the built module does not import ({reason})")

    @staticmethod
    def _import_error(path):
        code = (
            "import importlib.util as u, sys\n"
            f"s = u.spec_from_file_location({EXT_NAME.rsplit('.', 1)[1]!r}, sys.argv[1])\n"
            "m = u.module_from_spec(s); s.loader.exec_module(m)\n")
        proc = subprocess.run([sys.executable, "-c", code, path],
                              capture_output=True, text=True)
        if proc.returncode == 0:
            return None
        lines = (proc.stderr or proc.stdout).strip().splitlines()
        return lines[-1] if lines else f"exit code {proc.returncode}"


class build_py(_build_py):
    """Also ship the repository-root plugin_manifest.json inside the package."""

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

    def get_outputs(self, *args, **kwargs):
        outputs = list(super().get_outputs(*args, **kwargs))
        if (HERE / MANIFEST).is_file() and not getattr(self, "editable_mode", False):
            dst = os.path.join(self.build_lib, "lexfilter", MANIFEST)
            if dst not in outputs:
                outputs.append(dst)
        return outputs


setup(
    ext_modules=[_engine_extension(), _cgal_extension()],
    cmdclass={"build_ext": build_ext, "build_py": build_py},
)
