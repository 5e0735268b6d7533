"""One cloud, triangulated and ordered once, answering many reconstructions.

Everything that depends only on the points (Delaunay, dual graph, triangle
order, tetrahedron orientation, filtration values) is computed lazily and
kept; a new set of seeds or a new boundary reruns only the union-find or the
peeling (issue 6: interactive seeding).
"""

import threading
import time
import warnings

import numpy as np

from .._errors import LexfilterWarning
from ..core._validation import as_flag, as_points

__all__ = ["Reconstructor"]


def _incidence(tets, n):
    """CSR of the tetrahedra around each vertex (ascending per vertex): a stable sort
    of the corners by vertex."""
    flat = tets.ravel()
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(flat, minlength=n), out=indptr[1:])
    return indptr, np.argsort(flat, kind="stable") // tets.shape[1]


#: Extent (largest absolute centred coordinate) inside which the geometry runs on
#: the coordinates as given; outside it they are scaled into [1, 2) first.
SAFE_EXTENT = (2.0 ** -64, 2.0 ** 64)


def _power_of_two_scale(local):
    """1.0 for a cloud of safe extent, else the power of two taking it into [1, 2).

    The geometry multiplies up to six coordinates together (circumradii,
    orientation and in-sphere determinants), so below ~1e-50 products
    underflow to zero or to subnormals and above ~1e50 they overflow: a unit
    sphere scaled to 1e-55 lost 153 of its 2000 points (issue 21). Scaling by
    a power of two is exact (no rounding, until subnormals), every later
    product and ratio is the same up to that power, and every tolerance in
    the geometry is relative, so the results (indices) are those of the
    scaled cloud. Clouds of ordinary extent are left untouched, so their
    results stay bit-for-bit those of earlier versions.
    """
    extent = float(np.abs(local).max()) if local.size else 0.0
    if extent == 0.0 or SAFE_EXTENT[0] <= extent <= SAFE_EXTENT[1]:
        return 1.0
    return float(np.ldexp(1.0, -np.frexp(extent)[1] + 1))


def _fits_engine(n_simplices, n_points):
    """Whether the engine's int32 stages can take the arrays (indices < 2**31 - 1)."""
    return max(n_simplices, n_points) < 2**31 - 2


class Reconstructor:
    """Delaunay complex of a point cloud, with its triangle order, kept for reuse.

    Parameters
    ----------
    points : (n, 3) float64
        Finite coordinates. They are copied, translated to their centroid
        (numerical robustness for scans far from the origin), scaled by a
        power of two when their extent is tiny or huge (:attr:`scale`,
        outside :data:`SAFE_EXTENT`; exact) and renumbered
        along a space-filling curve before triangulating (memory locality:
        :func:`lexfilter.geometry.spatial_order`); results (faces,
        boundaries, dropped points) index the original rows.
    backend : {"auto", "cgal", "qhull"}
        Delaunay backend, see :func:`lexfilter.geometry.delaunay_3d`.
    progress : callable, optional
        ``progress(stage, seconds)`` is called before a stage starts
        (``seconds=None``) and when it ends, e.g. to drive a progress bar.
        Stages computed ahead (:meth:`prefetch`) call it from their worker
        thread; calls never overlap.
    max_memory : int or str, optional
        Memory limit checked before the Delaunay stage (bytes, or ``"8G"``);
        default: :func:`lexfilter._memory.memory_budget`'s setting,
        ``LEXFILTER_MAX_MEMORY``, else ``MemAvailable``. See docs/memory.md.
    check_memory : bool, optional
        False skips the memory guard (the override); default: the process
        setting, then ``LEXFILTER_IGNORE_MEMORY_LIMIT``.
    reuse : bool, default True
        Prepare for many reconstructions: the first :meth:`closed` also
        builds the dual graph's maximum spanning forest (one seed-free
        union-find pass, kept), so every later call with new seeds reruns
        the greedy pass on the forest only (same result; the cut costs about
        half, 0.3 s instead of 0.65 s at 1M points). ``False`` for a single
        reconstruction (what :func:`lexfilter.reconstruct_closed` does).

    Raises
    ------
    MemoryBudgetError
        When the Delaunay stage starts (first access of a stage) and the
        estimated peak of the reconstruction exceeds the limit.

    Notes
    -----
    The stages (:attr:`tetrahedralization`, :attr:`dual`,
    :attr:`local_points`, :attr:`vertex_tetrahedra`, tetrahedron labels)
    use the internal numbering of the points: internal vertex ``i`` is input
    row ``point_ids[i]``, input row ``j`` is internal vertex
    ``internal_ids[j]``. The triangle order breaks its ties on the input
    numbering, so the results do not depend on the renumbering.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> p = rng.normal(size=(500, 3))
    >>> p /= np.linalg.norm(p, axis=1, keepdims=True)
    >>> rec = Reconstructor(p, backend="qhull")
    >>> r = rec.closed(inside=[[0, 0, 0]])
    >>> r.topology.watertight, r.topology.genus
    (True, 0)
    """

    def __init__(self, points, *, backend="auto", progress=None, max_memory=None,
                 check_memory=None, reuse=True):
        from ..geometry._spatial import spatial_order

        pts = as_points(points, "points")
        self.points = pts
        self.centroid = pts.mean(axis=0)
        self.point_ids = spatial_order(pts)  # internal vertex -> input row
        self.internal_ids = np.empty_like(self.point_ids)
        self.internal_ids[self.point_ids] = np.arange(pts.shape[0])
        self._local = pts[self.point_ids] - self.centroid
        self.scale = _power_of_two_scale(self._local)
        if self.scale != 1.0:
            self._local *= self.scale  # exact: a power of two
        self.backend_requested = backend
        self.timings = {}
        self._cache = {}
        self.progress = progress
        self.max_memory = max_memory
        self.check_memory = check_memory
        self.reuse = as_flag(reuse, "reuse")
        self._locks = {}  # one per stage: a stage is computed once, whichever thread asks
        self._locks_lock = threading.Lock()
        self._progress_lock = threading.Lock()

    def __getstate__(self):  # picklable (joblib caches, worker processes): no locks
        state = self.__dict__.copy()
        for k in ("_locks", "_locks_lock", "_progress_lock"):
            del state[k]
        # the open patches' kept arrays (open_from_reconstructor) are redone, not pickled
        state["_cache"] = {k: v for k, v in self._cache.items() if k != "open_complex"}
        if "engine" in self._cache:  # the engine's complex travels as its triangulation
            cache = dict(state["_cache"])
            del cache["engine"]
            state["_cache"] = cache
            state["_engine_arrays"] = self._engine_arrays()
        return state

    def __setstate__(self, state):
        arrays = state.pop("_engine_arrays", None)
        self.__dict__.update(state)
        self._locks, self._locks_lock = {}, threading.Lock()
        self._progress_lock = threading.Lock()
        if arrays is not None:  # the triangulation as it was; the engine's stages anew
            from .. import _engine
            self._cache["engine"] = _engine.ClosedComplex.adopt(**arrays)

    def _report(self, name, seconds):
        if self.progress is not None:
            with self._progress_lock:
                self.progress(name, seconds)

    def _stage(self, name, fn, needs=()):
        if name in self._cache:
            return self._cache[name]
        for dep in needs:  # computed (and timed) on their own first
            getattr(self, dep)
        with self._locks_lock:
            lock = self._locks.setdefault(name, threading.Lock())
        # a thread holding a stage's lock only waits for the stages it
        # needs, which come earlier in the dependency order: no deadlock
        with lock:
            if name not in self._cache:  # else another thread just computed it
                self._report(name, None)
                t0 = time.perf_counter()
                value = fn()
                self.timings[name] = time.perf_counter() - t0
                self._cache[name] = value
                self._report(name, self.timings[name])
        return self._cache[name]

    def prefetch(self, names):
        """Compute the named stages (attribute names) in a background thread, in order.

        For stages another branch of the pipeline does not need yet: while
        the caller computes, say, the automatic seeds, the thread computes
        the triangle order. A stage asked for meanwhile is waited for, not
        computed twice. Returns the thread (join it before returning), or
        ``None`` when only one thread is allowed (``LEXFILTER_THREADS=1``).
        Errors in the thread are dropped: the caller recomputes the stage
        and meets them itself.
        """
        from ..core._kernels import thread_count

        if thread_count() < 2:
            return None
        names = list(names)

        def run():
            try:
                for n in names:
                    getattr(self, n)
            except Exception:  # noqa: BLE001 - see the docstring
                pass

        thread = threading.Thread(target=run, name="lexfilter-prefetch", daemon=True)
        thread.start()
        return thread

    @property
    def n_points(self):
        return self.points.shape[0]

    @property
    def local_points(self):
        """The points translated to their centroid (and multiplied by :attr:`scale`), in the
        internal numbering (what the geometry sees)."""
        return self._local

    @property
    def dropped_points(self):
        """Input rows that are not vertices of the triangulation (sorted)."""
        return np.sort(self.to_input(self.tetrahedralization.dropped))

    def to_input(self, vertices):
        """Input rows of internal vertex indices (any shape)."""
        return self.point_ids[vertices]

    def to_internal(self, rows):
        """Internal vertex indices of input rows (any shape)."""
        return self.internal_ids[rows]

    def _engine_arrays(self):
        """What :meth:`ClosedComplex.adopt` needs: the triangulation in the internal numbering."""
        t = self.tetrahedralization
        vop = np.arange(self.n_points, dtype=np.int32)
        vop[t.dropped] = t.represented_by
        signs = None if t.backend == "cgal" else self.signs.astype(np.int8)
        return dict(points=self.points, local=self._local,
                    point_ids=self.point_ids.astype(np.int32), centroid=self.centroid,
                    scale=self.scale, tetrahedra=t.tetrahedra.astype(np.int32),
                    neighbors=t.neighbors.astype(np.int32), vertex_of_point=vop, signs=signs)

    def _adopted(self, arrays, stage):
        """An engine complex on `arrays` (timed and reported as `stage`)."""
        from .. import _engine
        self._report(stage, None)
        t0 = time.perf_counter()
        complex_ = _engine.ClosedComplex.adopt(**arrays)
        self.timings[stage] = time.perf_counter() - t0
        self._report(stage, self.timings[stage])
        return complex_

    @property
    def backend(self):
        """The Delaunay backend that runs: ``"cgal"`` or ``"qhull"`` (errors as
        :func:`lexfilter.geometry.delaunay_3d` raises them)."""
        from .._errors import BackendUnavailableError, InvalidInputError
        from ..geometry._delaunay import BACKENDS, _cgal_built
        b = self.backend_requested
        if not isinstance(b, str) or b not in BACKENDS:
            raise InvalidInputError(f"`backend` must be one of {BACKENDS}, got {b!r}")
        if b == "auto":
            return "cgal" if _cgal_built() else "qhull"
        if b == "cgal" and not _cgal_built():
            raise BackendUnavailableError(
                "backend='cgal' requested but the CGAL extension is not built; install "
                "libcgal-dev libgmp-dev libtbb-dev and reinstall lexfilter, or use backend='qhull'")
        return b

    @property
    def engine(self):
        """The C++ engine's :class:`ClosedComplex` of the cloud (seeds, voids, cut,
        faces), on its own CGAL triangulation (``backend="cgal"``) or on qhull's."""
        if "engine" in self._cache:
            return self._cache["engine"]
        if self.backend == "qhull":
            self.tetrahedralization, self.signs  # noqa: B018 - timed on their own
        with self._locks_lock:
            lock = self._locks.setdefault("engine", threading.Lock())
        with lock:
            if "engine" not in self._cache and self.backend == "qhull":
                self._cache["engine"] = self._adopted(self._engine_arrays(), "dual_graph")
        if "engine" in self._cache:
            return self._cache["engine"]
        with self._locks_lock:
            lock = self._locks.setdefault("engine", threading.Lock())
        with lock:
            if "engine" not in self._cache:
                from .. import _engine
                from .._memory import check_memory
                check_memory(self.n_points, "cgal", max_memory=self.max_memory,
                             check=self.check_memory)
                self._report("delaunay", None)
                complex_ = _engine.ClosedComplex(self.points)
                stages = dict(complex_.stage_timings())
                for name in ("delaunay", "dual_graph"):  # what the engine built
                    self.timings[name] = stages[name]
                self._report("delaunay", stages["delaunay"])
                n_dropped = complex_.dropped_points.size
                if n_dropped:  # as lexfilter.geometry.delaunay_3d warns
                    warnings.warn(
                        f"{n_dropped} of {self.n_points} points are not vertices of the "
                        f"Delaunay triangulation (duplicates or numerically coplanar); they are "
                        f"reported in info and absent from the mesh", LexfilterWarning,
                        stacklevel=4)
                self._cache["engine"] = complex_
        return self._cache["engine"]

    @property
    def tetrahedralization(self):
        def build():
            from ..geometry._delaunay import Tetrahedralization, delaunay_3d
            if self.backend == "cgal":  # the engine's triangulation, as int64 arrays
                tets, nbrs, vop = self.engine.tetrahedralization()
                dropped = np.flatnonzero(vop != np.arange(self.n_points))
                return Tetrahedralization(tets.astype(np.int64), nbrs.astype(np.int64),
                                          self.n_points, dropped, vop[dropped].astype(np.int64),
                                          "cgal", self.timings["delaunay"])
            from .._memory import check_memory
            check_memory(self.n_points, self.backend_requested, max_memory=self.max_memory,
                         check=self.check_memory)
            return delaunay_3d(self._local, backend="qhull")
        if "delaunay" in self._cache:
            return self._cache["delaunay"]
        if self.backend == "cgal":
            self.engine  # noqa: B018 - times the Delaunay stage itself
            value = build()
            self._cache.setdefault("delaunay", value)
            return self._cache["delaunay"]
        return self._stage("delaunay", build)

    @property
    def dual(self):
        def build():
            from ..geometry._dual import DualGraph, delaunay_dual_graph, engine_dual_graph
            if self.backend == "cgal" or "engine" in self._cache:
                tri, edges, opp, n_tets = self.engine.dual_graph()
                return DualGraph(tri, edges, opp, int(n_tets))
            t = self.tetrahedralization
            if _fits_engine(t.tetrahedra.shape[0], self.n_points):  # C++, same arrays
                return engine_dual_graph(t.tetrahedra, t.neighbors)
            return delaunay_dual_graph(t.tetrahedra, t.neighbors, check=False)  # ours: symmetric
        if ((self.backend == "cgal" or "engine" in self._cache)
                and "dual_graph" not in self._cache):
            self.engine  # noqa: B018 - the engine built (and timed and reported) it
            self._cache.setdefault("dual_graph", build())
        return self._stage("dual_graph", build, ("tetrahedralization",))

    @property
    def order(self):
        """Triangle order (indices into ``dual.triangles``, smallest first)."""
        def build():
            from ..geometry._order import engine_sorted_triangle_order, sorted_triangle_order
            if "engine" in self._cache or self.backend == "cgal":
                return self.engine.order().astype(np.int64)  # the engine keeps it too
            tri = self.dual.triangles
            if _fits_engine(tri.shape[0], self.n_points):  # C++, the same permutation
                return engine_sorted_triangle_order(self._local, tri, self.point_ids)
            return sorted_triangle_order(self._local, tri, vertex_ids=self.point_ids)
        return self._stage("order", build, ("dual",))

    @property
    def order_rank(self):
        """Inverse of :attr:`order`: the rank of every triangle (int32 when it fits)."""
        def build():
            o = self.order
            m = o.shape[0]
            rank = np.empty(m, dtype=np.int32 if m < 2 ** 31 else np.int64)
            rank[o] = np.arange(m, dtype=rank.dtype)
            return rank
        return self._stage("order_rank", build, ("order",))

    @property
    def faces_outward(self):
        """Per triangle: does its sorted triple face out of its first tetrahedron?"""
        from ..geometry._orientation import sorted_faces_outward
        return self._stage("faces_outward", lambda: sorted_faces_outward(
            self.tetrahedralization.tetrahedra, self.signs, self.dual), ("signs", "dual"))

    @property
    def forest(self):
        """Maximum spanning forest of the dual graph for the triangle order (kept for reseeding)."""
        from ..core._lexmincut import maximum_spanning_forest
        return self._stage("forest", lambda: maximum_spanning_forest(
            self.dual.n_dual_vertices, self.dual.dual_edges, self.order), ("order",))

    @property
    def signs(self):
        def build():
            t = self.tetrahedralization
            if t.backend == "cgal":  # CGAL's cells are positively oriented (exact predicate)
                return np.ones(t.tetrahedra.shape[0], dtype=np.int8)
            from ..geometry._orientation import tetrahedron_signs
            return tetrahedron_signs(self._local, t.tetrahedra, t.neighbors)
        return self._stage("orientation", build, ("tetrahedralization",))

    @property
    def filtration_values(self):
        """``(tet_values, triangle_values)``: the Delaunay-radius filtration (DESIGN §5)."""
        return self._stage("filtration_values", lambda: self.engine.filtration_values(),
                           ("engine",))

    def voids(self, top=16):
        """The `top` most persistent enclosed voids (:class:`Void`, most persistent first)."""
        from ._autoseeds import voids_from_engine
        return self._stage(f"voids_{top}", lambda: voids_from_engine(self.engine, top),
                           ("engine",))

    @property
    def locator(self):
        def build():
            from ..geometry._locate import PointLocator
            t = self.tetrahedralization
            return PointLocator(self._local, t.tetrahedra, t.neighbors)
        return self._stage("locator", build, ("tetrahedralization",))

    @property
    def vertex_tetrahedra(self):
        """CSR ``(indptr, tets)``: tetrahedra around each point."""
        def build():
            return _incidence(self.tetrahedralization.tetrahedra, self.n_points)
        return self._stage("vertex_tetrahedra", build, ("tetrahedralization",))

    def locate(self, queries):
        """Tetrahedron containing each query point (original coordinates); -1 outside."""
        q = as_points(queries, "queries", min_points=0)
        if "engine" in self._cache or self.backend == "cgal":  # the engine's exact walk
            return self.engine.locate(q).astype(np.int64)
        local = q - self.centroid
        if self.scale != 1.0:
            local *= self.scale
        return self.locator(local)

    def closed(self, inside=None, outside=None, **kwargs):
        """Watertight reconstruction; see :func:`lexfilter.reconstruct_closed`."""
        from ._closed import closed_from_reconstructor
        return closed_from_reconstructor(self, inside=inside, outside=outside, **kwargs)

    def open(self, boundary=None, **kwargs):
        """Open patch spanning `boundary`; see :func:`lexfilter.reconstruct_open`."""
        from ._open import open_from_reconstructor
        return open_from_reconstructor(self, boundary, **kwargs)
