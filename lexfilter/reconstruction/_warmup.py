"""Loading the compiled kernels while the Delaunay stage runs.

Only for the numba kernels still left in lexfilter.reconstruction (the
modules being moved to the engine); delete this module, and its call in
``Reconstructor.tetrahedralization``, once they are gone.

The first call of each numba kernel in a process loads its machine code from
the cache: about 0.4 s for the closed pipeline, paid after the Delaunay stage
otherwise. Both Delaunay backends release the GIL (qhull inside SciPy, the
CGAL extension), so a background thread can pay it meanwhile by running the
same pipeline on a tiny cloud: same functions, same argument types, hence the
same compiled code. Numba serialises compilation and cache loads behind one
lock, so a kernel the main thread needs before the thread got to it is simply
loaded once, by whoever comes first.

Best effort: any failure in the thread is swallowed (the real call then
loads or compiles the kernel itself and reports any real problem).
"""

import threading

import numpy as np

__all__ = ["start_warm_up", "WARM_UP_MIN_POINTS"]

# below this the Delaunay stage is shorter than the warm-up: nothing to hide
WARM_UP_MIN_POINTS = 50_000

_lock = threading.Lock()
_done = set()  # pipeline kinds warmed (or being warmed) in this process


def _sphere(n):
    """``n`` points on the unit sphere (Fibonacci spiral): deterministic, no ties."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (1.0 + 5 ** 0.5) * i
    return np.c_[r * np.cos(phi), r * np.sin(phi), z]


def _tiny_reconstructor(points, reuse):
    from ._reconstructor import Reconstructor

    rec = Reconstructor(points, backend="qhull", reuse=reuse, check_memory=False)
    rec.tetrahedralization  # noqa: B018 - here, before the big triangulation starts
    return rec


def _closed_job(reuse):
    rec = _tiny_reconstructor(_sphere(200), reuse)

    def run():
        rec.closed()  # seeds="auto": voids, cut (on the forest when reuse), output, topology
    return run


def _open_job(reuse):
    # a cap of the sphere above its boundary ring
    ring = 24
    t = np.linspace(0, 2 * np.pi, ring, endpoint=False)
    cap = _sphere(400)
    cap = cap[cap[:, 2] > 0.15]
    pts = np.r_[np.c_[np.cos(t), np.sin(t), np.zeros(ring)], cap]
    rec = _tiny_reconstructor(pts, reuse)

    def run():
        from ._open import _greedy_path_length

        rec.open(np.r_[np.arange(ring), 0])  # a closed polyline: first vertex repeated
        # the ring's segments are all edges here: the routing kernel on its own
        indptr, incident = rec.vertex_tetrahedra
        _greedy_path_length(rec.local_points, rec.tetrahedralization.tetrahedra, indptr,
                            incident, 0, ring + 1)
    return run


_JOBS = {"closed": _closed_job, "open": _open_job}


def start_warm_up(kind, n_points, *, reuse=False):
    """Warm the kernels of the ``kind`` pipeline in a background thread, once per process.

    Call just before a long GIL-free stage and join the thread after it.
    Returns the started thread, or
    ``None`` when there is nothing to gain: already warmed, a small cloud
    (``n_points < WARM_UP_MIN_POINTS``), or a single allowed thread
    (``LEXFILTER_THREADS=1``). The tiny cloud's own triangulation runs here,
    in the caller's thread, so that two qhull runs never overlap.
    """
    from ..core._kernels import thread_count

    if kind not in _JOBS or n_points < WARM_UP_MIN_POINTS or thread_count() < 2:
        return None
    with _lock:
        if kind in _done:
            return None
        _done.add(kind)
    try:
        run = _JOBS[kind](reuse)
    except Exception:  # noqa: BLE001 - best effort, see the module docstring
        return None

    def quiet():
        try:
            run()
        except Exception:  # noqa: BLE001
            pass

    thread = threading.Thread(target=quiet, name=f"lexfilter-warm-up-{kind}", daemon=True)
    thread.start()
    return thread
