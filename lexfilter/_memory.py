"""Memory model of one reconstruction and the guard that refuses what would not fit.

The model is a peak-bytes-per-input-point figure per Delaunay backend,
calibrated by ``benchmarks/bench_memory.py`` (closed reconstruction of a
noisy sphere shell, every stage measured in a fresh child process; see
``docs/memory.md``). Peaks grow linearly with the point count because a
3D Delaunay triangulation of a scan has ~6.2-6.5 tetrahedra per point and
every later array is per tetrahedron or per triangle.

The guard (:func:`check_memory`) runs before the Delaunay stage of
:class:`lexfilter.Reconstructor`: if the estimate exceeds the limit — an
explicit ``max_memory``, else the process-wide setting
(:func:`memory_budget`, or ``LEXFILTER_MAX_MEMORY``), else the kernel's
``MemAvailable`` — it raises :class:`~lexfilter.MemoryBudgetError` at once
instead of letting the OS kill the process mid-batch. The override is
``check_memory=False`` (Python), ``--ignore-memory-limit`` (command line) or
``LEXFILTER_IGNORE_MEMORY_LIMIT=1``.
"""

import contextlib
import os
import re

from ._errors import InvalidInputError, MemoryBudgetError

__all__ = ["MODEL", "estimate_peak_bytes", "available_memory_bytes", "parse_size",
           "format_size", "memory_budget", "memory_limit", "check_memory", "resident_bytes",
           "check_load_memory"]

# ----------------------------------------------------------------------------- the model

#: Calibrated model: peak bytes above the process' resident set before the
#: reconstruction = ``margin * (fixed + per_point * n)`` (closed
#: reconstruction with automatic seeds, every stage; the open patch stays
#: below it). Fitted through the two measurements in ``measured``: the higher
#: of the stage-by-stage peak and of one ``reconstruct_closed`` call (where
#: the triangle order is built beside the seeds, both alive at once), bytes
#: per point above the child's RSS before Delaunay, noisy sphere shell,
#: ``python benchmarks/bench_memory.py``, 2 cores, 24 GB, scipy 1.17, CGAL
#: 5.5; each a fresh child process. ``fixed`` includes the compiled kernels
#: loaded during the Delaunay stage. ``margin`` covers real scans (a few %
#: more tetrahedra per point than the shell's 6.23 at 1e6) and run-to-run
#: allocator noise. See docs/memory.md for the per-stage table.
#: ``cold_cache`` (added after the margin, issue 21) is what the first run
#: after an install costs on top (measured when the kernels were numba's,
#: compiled on first use instead of loaded from their cache; kept as margin) (``lexfilter closed`` on 100k points, CGAL:
#: 397 MiB peak above the RSS at the guard with an empty cache, 304 MiB with
#: it; peaks of whole commands, docs/memory.md).
MODEL = {
    "cgal": {
        "fixed": 125_600_000, "per_point": 1688.4,
        "peak_stage": "seeds (automatic: filtration values + persistent voids) beside the order",
        "measured": {100_000: 2944, 1_000_000: 1814},
    },
    "qhull": {
        "fixed": 50_000_000, "per_point": 2247.0,
        "peak_stage": "delaunay (scipy.spatial.Delaunay holds ~4.8x its output transiently)",
        "measured": {100_000: 2747, 1_000_000: 2297},
    },
    "margin": 1.15,
    "cold_cache": 100 * 2**20,
}


def _backend_of(backend):
    if backend in ("cgal", "qhull"):
        return backend
    if backend == "auto":
        from .geometry._delaunay import _cgal_built
        return "cgal" if _cgal_built() else "qhull"
    raise InvalidInputError(f"`backend` must be 'auto', 'cgal' or 'qhull', got {backend!r}")


def estimate_peak_bytes(n_points, backend="auto"):
    """Estimated peak memory of one closed reconstruction of `n_points` points.

    Parameters
    ----------
    n_points : int
    backend : {"auto", "cgal", "qhull"}

    Returns
    -------
    int
        Bytes above what the process holds before the reconstruction
        (interpreter, imports, the points), margin included.

    Examples
    --------
    >>> estimate_peak_bytes(10**6, "cgal") > estimate_peak_bytes(10**5, "cgal")
    True
    """
    n = int(n_points)
    if n < 0:
        raise InvalidInputError(f"`n_points` must be >= 0, got {n_points}")
    m = MODEL[_backend_of(backend)]
    return int(MODEL["margin"] * (m["fixed"] + m["per_point"] * n) + MODEL["cold_cache"])


# ----------------------------------------------------------------------------- the limit

def available_memory_bytes():
    """``MemAvailable`` of ``/proc/meminfo`` (bytes), the cgroup limit if lower; None if unknown."""
    avail = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    except OSError:
        return None
    # a container's memory.max (cgroup v2) may be tighter than the host's memory
    with contextlib.suppress(OSError, ValueError):
        with open("/sys/fs/cgroup/memory.max") as fh:
            raw = fh.read().strip()
        if raw != "max":
            with open("/sys/fs/cgroup/memory.current") as fh:
                room = int(raw) - int(fh.read().strip())
            avail = room if avail is None else min(avail, room)
    return avail


_UNITS = {"": 1, "b": 1, "k": 2**10, "kb": 10**3, "kib": 2**10, "m": 2**20, "mb": 10**6,
          "mib": 2**20, "g": 2**30, "gb": 10**9, "gib": 2**30, "t": 2**40, "tb": 10**12,
          "tib": 2**40}


def parse_size(text):
    """``"8G"``, ``"512MiB"``, ``"2.5e9"`` -> bytes (``K/M/G/T`` alone are binary)."""
    if isinstance(text, (int, float)) and not isinstance(text, bool):
        value = float(text)
    else:
        m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([A-Za-z]*)\s*", str(text))
        if not m or m.group(2).lower() not in _UNITS:
            raise InvalidInputError(
                f"memory size {text!r} not understood; write e.g. 8G, 512M, 16GiB or bytes")
        value = float(m.group(1)) * _UNITS[m.group(2).lower()]
    if value <= 0:
        raise InvalidInputError(f"memory size must be > 0, got {text!r}")
    return int(value)


def format_size(n):
    """Bytes for people: ``1.23 GiB``."""
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if abs(n) >= size:
            return f"{n / size:.2f} {unit}"
    return f"{int(n)} B"


_SETTING = {"max_memory": None, "check": None, "source": None}


@contextlib.contextmanager
def memory_budget(max_memory=None, *, check=None, source="max_memory"):
    """Process-wide memory budget for the reconstructions run inside the block.

    What the PyMeshLab filters, filter scripts and batch workers use (they
    build their :class:`~lexfilter.Reconstructor` without arguments). With
    both arguments None the block changes nothing.

    Parameters
    ----------
    max_memory : int or str, optional
        Limit in bytes (or ``"8G"``); None: unchanged (default ``MemAvailable``).
    check : bool, optional
        False disables the guard (the override); None: unchanged.
    source : str
        How the limit is named in the error message.
    """
    old = dict(_SETTING)
    if max_memory is not None:
        _SETTING.update(max_memory=parse_size(max_memory), source=source)
    if check is not None:
        _SETTING["check"] = bool(check)
    try:
        yield
    finally:
        _SETTING.update(old)


def _env_check():
    v = os.environ.get("LEXFILTER_IGNORE_MEMORY_LIMIT", "").strip().lower()
    return v in ("", "0", "no", "false", "off")


def memory_limit(max_memory=None):
    """The limit that applies: (bytes or None, where it comes from)."""
    if max_memory is not None:
        return parse_size(max_memory), "max_memory"
    if _SETTING["max_memory"] is not None:
        return _SETTING["max_memory"], _SETTING["source"] or "max_memory"
    env = os.environ.get("LEXFILTER_MAX_MEMORY", "").strip()
    if env:
        return parse_size(env), "LEXFILTER_MAX_MEMORY"
    return available_memory_bytes(), "MemAvailable"


def check_memory(n_points, backend="auto", *, max_memory=None, check=None):
    """Raise MemoryBudgetError when a reconstruction of `n_points` would not fit.

    Parameters
    ----------
    n_points : int
    backend : {"auto", "cgal", "qhull"}
    max_memory : int or str, optional
        Limit; default: the process setting, ``LEXFILTER_MAX_MEMORY``, or
        ``MemAvailable``.
    check : bool, optional
        False skips the check; default: the process setting, then
        ``LEXFILTER_IGNORE_MEMORY_LIMIT``.

    Returns
    -------
    (estimate, limit) : (int, int or None)
        With an explicit limit (`max_memory`, :func:`memory_budget`,
        ``LEXFILTER_MAX_MEMORY``) the estimate is of the whole process: its
        resident set now plus the reconstruction's peak, since such a limit
        bounds the process; against ``MemAvailable`` only the
        reconstruction's peak counts.

    Raises
    ------
    MemoryBudgetError
        With the estimate, the limit and how to override.
    """
    if check is None:
        check = _SETTING["check"] if _SETTING["check"] is not None else _env_check()
    est = estimate_peak_bytes(n_points, backend)
    if not check:
        return est, None
    limit, source = memory_limit(max_memory)
    # an explicit limit bounds the whole process (what /usr/bin/time, ulimit and
    # cgroups see); MemAvailable is what is left besides what it holds already
    held = 0 if source == "MemAvailable" else resident_bytes()
    if limit is not None and held + est > limit:
        b = _backend_of(backend)
        also = f" on top of the {format_size(held)} this process holds" if held else ""
        raise MemoryBudgetError(
            f"reconstructing {int(n_points):,} points with backend {b!r} needs an estimated "
            f"{format_size(est)} of memory (model in docs/memory.md){also}, more than the limit "
            f"{format_size(limit)} ({source}); free memory, raise the limit (--max-memory / "
            f"max_memory=), {'use the CGAL backend, ' if b == 'qhull' else ''}subsample the "
            f"cloud, or override with "
            f"--ignore-memory-limit (Python: check_memory=False; environment: "
            f"LEXFILTER_IGNORE_MEMORY_LIMIT=1)")
    return held + est, limit


def resident_bytes():
    """Resident set size of this process now (bytes; 0 where ``/proc`` is missing)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


#: Bytes PyMeshLab holds per loaded vertex and face (``load_new_mesh`` of a
#: binary PLY: 81 B per vertex of a cloud, 68 B more per face of a mesh,
#: measured on 300k points and their 582k-face reconstruction), rounded up for
#: the optional attributes (normals, colours, quality) a file may declare.
LOAD_MODEL = {"per_vertex": 128, "per_face": 96}


def check_load_memory(path, n_vertices, n_faces=0, *, max_memory=None, check=None):
    """Raise MemoryBudgetError when loading a file that declares these counts would not fit.

    The counts come from the file's header (read before PyMeshLab allocates
    them); the limit and the override are those of :func:`check_memory`.

    Returns
    -------
    (estimate, limit) : (int, int or None)
    """
    if check is None:
        check = _SETTING["check"] if _SETTING["check"] is not None else _env_check()
    est = int(MODEL["margin"] * (LOAD_MODEL["per_vertex"] * int(n_vertices)
                                 + LOAD_MODEL["per_face"] * int(n_faces)))
    if not check:
        return est, None
    limit, source = memory_limit(max_memory)
    held = 0 if source == "MemAvailable" else resident_bytes()
    if limit is not None and held + est > limit:
        also = f" on top of the {format_size(held)} this process holds" if held else ""
        raise MemoryBudgetError(
            f"{os.fspath(path)!r} declares {int(n_vertices):,} vertices and {int(n_faces):,} "
            f"faces: loading them needs an estimated {format_size(est)} of memory{also}, more "
            f"than the limit {format_size(limit)} ({source}); check the file's header, raise the "
            f"limit (--max-memory) or override with --ignore-memory-limit")
    return held + est, limit
