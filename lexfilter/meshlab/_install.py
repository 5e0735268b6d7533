"""Build the native MeshLab plugins (meshlab_plugin/) and install them.

``lexfilter install-meshlab-plugin`` runs this: for each host it fetches
MeshLab's headers from Debian's source packages (meshlab_plugin/fetch_headers.sh),
configures and builds the plugin with CMake in a cache directory, then copies

* the MeshLab 2020.09 build (float, Debian's ``meshlab`` / ``meshlabserver``)
  into ``/usr/lib/x86_64-linux-gnu/meshlab/plugins`` (root; ``destdir``
  prefixes it, as ``DESTDIR`` does for ``make install``), and
* the MeshLab 2025.07 build (double, PyMeshLab 2025.7) into this package's
  ``plugins/`` folder, where ``lexfilter.register()`` loads it.

``pip install`` never runs this: the engine installs without MeshLab's headers.
The plugin sources are those of a lexfilter source checkout (an editable
install finds its own).
"""

import glob
import importlib.util
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .._errors import BackendUnavailableError

__all__ = ["HOSTS", "SYSTEM_PLUGIN_DIR", "PLUGIN_FILE", "package_plugin_dir", "installed_plugin",
           "find_source_tree", "default_cache_dir", "missing_build_packages", "build_plugin",
           "install_plugins"]

HOSTS = ("2020.09", "2025.07")
PLUGIN_FILE = "libfilter_lexfilter.so"  # MeshLab's naming for filter plugins
DEBIAN_MESHLAB_DIR = "/usr/lib/x86_64-linux-gnu/meshlab"
SYSTEM_PLUGIN_DIR = DEBIAN_MESHLAB_DIR + "/plugins"  # where Debian's meshlab looks


def package_plugin_dir():
    """The folder of the PyMeshLab 2025.7 build of the plugin.

    ``$LEXFILTER_MESHLAB_PLUGIN_DIR`` when set (e.g. a read-only
    site-packages), else this package's ``plugins/``.
    """
    override = os.environ.get("LEXFILTER_MESHLAB_PLUGIN_DIR", "").strip()
    return Path(override) if override else Path(__file__).resolve().parent / "plugins"


def installed_plugin():
    """Path of the installed PyMeshLab 2025.7 plugin, or None when not installed."""
    path = package_plugin_dir() / PLUGIN_FILE
    return path if path.is_file() else None


def find_source_tree(source=None):
    """The lexfilter checkout holding meshlab_plugin/, engine/ and plugin_manifest.json.

    Raises
    ------
    BackendUnavailableError
        `source` (or, by default, the folder above this package, else the
        plugin sources a wheel ships in ``lexfilter/_plugin_source``) is not one.
    """
    needed = ("meshlab_plugin/CMakeLists.txt", "engine/src/closed.cpp", "plugin_manifest.json")
    if source is not None:
        root = Path(source)
    else:
        # a checkout (editable install), else the copy a wheel ships (setup.py's build_py)
        here = Path(__file__).resolve()
        candidates = [here.parents[2], here.parents[1] / "_plugin_source"]
        root = next((c for c in candidates if all((c / name).is_file() for name in needed)),
                    candidates[0])
    absent = [name for name in needed if not (root / name).is_file()]
    if absent:
        raise BackendUnavailableError(
            f"{root} is not a lexfilter source checkout (no {', '.join(absent)}): the MeshLab "
            "plugin is built from the sources; pass --source <checkout>")
    return root


def default_cache_dir():
    """``$XDG_CACHE_HOME/lexfilter/meshlab-plugin`` (``~/.cache`` by default)."""
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "lexfilter" / "meshlab-plugin"


def _header(name):
    # multiarch folders too: Debian's gmp.h is in /usr/include/x86_64-linux-gnu
    folders = ["/usr/include", "/usr/local/include", *glob.glob("/usr/include/*-linux-gnu*")]
    return any(os.path.exists(os.path.join(d, name)) for d in folders)


def _cmake_package(name):
    patterns = [f"/usr/lib/*/cmake/{name}/{name}Config.cmake",
                f"/usr/lib/cmake/{name}/{name}Config.cmake",
                f"/usr/local/lib/cmake/{name}/{name}Config.cmake"]
    return any(glob.glob(p) for p in patterns)


def missing_build_packages(hosts=HOSTS, headers_cached=()):
    """Debian packages (or pip requirements) missing to build the plugin for `hosts`.

    `headers_cached` lists the hosts whose MeshLab headers are already
    fetched (then apt-get's source download is not needed for them).
    """
    checks = [
        ("cmake", lambda: shutil.which("cmake")),
        ("g++", lambda: shutil.which("c++") or shutil.which("g++")),
        ("qtbase5-dev", lambda: _cmake_package("Qt5Widgets") and _cmake_package("Qt5Xml")),
        ("libqt5opengl5-dev", lambda: _cmake_package("Qt5OpenGL")),
        ("libglew-dev", lambda: _header("GL/glew.h")),
        ("libglu1-mesa-dev", lambda: _header("GL/glu.h")),
        ("libeigen3-dev", lambda: _header("eigen3/Eigen/Core")),
        ("libcgal-dev", lambda: _header("CGAL/Delaunay_triangulation_3.h")),
        ("libgmp-dev", lambda: _header("gmp.h")),
    ]
    if "2020.09" in hosts:
        checks.append(("meshlab",
                       lambda: os.path.exists(DEBIAN_MESHLAB_DIR + "/libmeshlab-common.so")))
    if set(hosts) - set(headers_cached):
        checks.append(("apt", lambda: shutil.which("apt-get")
                       and os.path.exists("/etc/apt/sources.list.d/debian.sources")))
    missing = [package for package, present in checks if not present()]
    if "2025.07" in hosts and importlib.util.find_spec("pymeshlab") is None:
        missing.append("pymeshlab")
    return missing


def _check_build_tools(hosts, headers):
    cached = [h for h in hosts if (headers / h / ".complete").is_file()]
    missing = missing_build_packages(hosts, cached)
    if not missing:
        return
    apt = [p for p in missing if p not in ("apt", "pymeshlab")]
    fixes = []
    if apt:
        fixes.append("apt-get install " + " ".join(apt))
    if "pymeshlab" in missing:
        fixes.append("pip install pymeshlab==2025.7")
    if "apt" in missing:
        fixes.append("a Debian apt configuration (/etc/apt/sources.list.d/debian.sources) to "
                     "download MeshLab's source package")
    raise BackendUnavailableError(
        f"cannot build the MeshLab plugin: missing {', '.join(missing)}; needs " + "; ".join(fixes))


def _run(cmd, log, what):
    """Run `cmd`, appending its output to `log`; raise naming `what` and the log on failure."""
    with open(log, "a", encoding="utf-8") as fh:
        fh.write("$ " + " ".join(map(str, cmd)) + "\n")
        fh.flush()
        proc = subprocess.run([str(c) for c in cmd], stdout=fh, stderr=subprocess.STDOUT)
    if proc.returncode != 0:
        text = Path(log).read_text(encoding="utf-8", errors="replace").splitlines()
        reason = next((line.strip() for line in text if "error" in line.lower()),
                      text[-1].strip() if text else "no output")
        raise BackendUnavailableError(f"{what} failed ({reason}); full log: {log}")


def build_plugin(host, *, source=None, cache_dir=None, jobs=2, tbb=None):
    """Build the plugin for MeshLab `host` (incrementally) and return the built ``.so``.

    Parameters
    ----------
    host : {"2020.09", "2025.07"}
    source : path, optional
        The lexfilter checkout (default: the one this package is in).
    cache_dir : path, optional
        Holds ``meshlab-headers/<host>`` and the build tree ``plugin-<host>``
        (default :func:`default_cache_dir`; a checkout's ``build/`` has the
        same layout).
    jobs : int
        Parallel compile jobs.
    tbb : bool, optional
        ``LEXFILTER_WITH_TBB``; None keeps CMake's default for the host.

    Raises
    ------
    BackendUnavailableError
        A build dependency is missing, or a step failed (the message names the
        log file).
    """
    if host not in HOSTS:
        raise BackendUnavailableError(f"unknown MeshLab host {host!r}: one of {', '.join(HOSTS)}")
    root = find_source_tree(source)
    cache = Path(cache_dir).resolve() if cache_dir is not None else default_cache_dir()
    headers = cache / "meshlab-headers"
    tree = cache / f"plugin-{host}"
    _check_build_tools([host], headers)
    tree.mkdir(parents=True, exist_ok=True)
    log = cache / f"build-{host}.log"
    log.write_text("", encoding="utf-8")
    _run(["sh", root / "meshlab_plugin" / "fetch_headers.sh", host, headers], log,
         f"fetching MeshLab {host}'s headers from Debian's source package")
    configure = ["cmake", "-S", root / "meshlab_plugin", "-B", tree, f"-DHOST={host}",
                 f"-DMESHLAB_HEADERS_CACHE={headers}", f"-DPython3_EXECUTABLE={sys.executable}"]
    if tbb is not None:
        configure.append(f"-DLEXFILTER_WITH_TBB={'ON' if tbb else 'OFF'}")
    _run(configure, log, f"configuring the MeshLab {host} plugin (cmake)")
    _run(["cmake", "--build", tree, "--target", "filter_lexfilter", "-j", str(jobs)], log,
         f"building the MeshLab {host} plugin")
    return tree / PLUGIN_FILE


def _copy(built, folder):
    """Copy `built` into `folder` through a temporary file (no half-written plugin)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".lexfilter-", suffix=".so")
        os.close(fd)
        shutil.copyfile(built, tmp)
        os.chmod(tmp, 0o755)
        os.replace(tmp, folder / PLUGIN_FILE)
    except PermissionError:
        raise BackendUnavailableError(
            f"cannot write {folder}: install the MeshLab plugin as root "
            "(sudo lexfilter install-meshlab-plugin) or give --destdir") from None
    return folder / PLUGIN_FILE


def install_plugins(hosts=HOSTS, *, source=None, cache_dir=None, destdir=None,
                    system_dir=SYSTEM_PLUGIN_DIR, plugin_dir=None, jobs=2, tbb=None, echo=print):
    """Build the plugin for each of `hosts` and install it; return {host: installed path}.

    The 2020.09 build goes to ``destdir + system_dir`` (Debian's MeshLab), the
    2025.07 build to `plugin_dir` (default :func:`package_plugin_dir`).
    `echo` receives one line per step done.
    """
    installed = {}
    for host in hosts:
        start = time.monotonic()
        built = build_plugin(host, source=source, cache_dir=cache_dir, jobs=jobs, tbb=tbb)
        echo(f"built the MeshLab {host} plugin: {built} ({time.monotonic() - start:.0f} s)")
        if host == "2020.09":
            folder = Path(system_dir)
            if destdir:
                folder = Path(destdir) / folder.relative_to(folder.anchor)
            target = _copy(built, folder)
            echo(f"installed it for Debian's meshlab and meshlabserver: {target}")
        else:
            target = _copy(built, Path(plugin_dir) if plugin_dir else package_plugin_dir())
            echo(f"installed it for PyMeshLab 2025.7 (import lexfilter loads it): {target}")
        installed[host] = target
    return installed
