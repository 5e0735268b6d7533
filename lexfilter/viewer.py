"""Interactive seeding viewer: click seeds on a cloud, see the surface (issue 6).

Two layers:

- :class:`SeedingSession` holds the cloud, one :class:`~lexfilter.Reconstructor`
  (Delaunay, dual graph, triangle order computed once), the seeds and the last
  result. It knows nothing of polyscope and is what the tests drive.
- :class:`SeedingViewer` is the polyscope front: it draws the session and
  forwards clicks and buttons to it; runs go to a background thread so the
  status line keeps moving.

Seed kinds:

``"inside"``
    A point inside the object. A click on a cloud point places it halfway
    between that point and the next cloud point along the view ray (where the
    ray leaves the object), so clicking the front of a closed scan seeds its
    interior; refused when the ray meets no other point.
``"outside"``
    A point outside the object, half the local point spacing in front of the
    clicked point (towards the camera). Everything beyond the convex hull is
    always outside.
``"boundary"``
    A cloud vertex; clicked in order, they form the closed polyline bounding
    the open patch (the last one joins the first).

Launch with ``lexfilter view INPUT`` or ``python -m lexfilter.viewer INPUT``
(needs the ``viewer`` extra: ``pip install lexfilter[viewer]``).
"""

import argparse
import contextlib
import os
import sys
import threading
import time
import warnings

import numpy as np

from ._errors import InvalidInputError, LexfilterError
from .core._validation import as_points

__all__ = ["SeedingSession", "SeedingViewer", "SEED_KINDS", "RUN_MODES", "main"]

SEED_KINDS = ("inside", "outside", "boundary")
RUN_MODES = ("closed", "open")

_POLYSCOPE_HINT = ("the viewer needs polyscope: pip install 'lexfilter[viewer]' "
                   "(or pip install polyscope)")


class SeedingSession:
    """Seeds on one point cloud and reconstructions from them, reusing one Delaunay.

    Parameters
    ----------
    points : (n, 3) float64
    backend : {"auto", "cgal", "qhull"}
        Delaunay backend of the :class:`~lexfilter.Reconstructor`.
    path : str, optional
        Where the cloud came from; default names of saved files derive from it.

    Attributes
    ----------
    points : (n, 3) float64
    reconstructor : lexfilter.Reconstructor
    inside, outside : (k, 3) float64
        Seed points, in the order they were added.
    boundary : (k,) int64
        Boundary vertices, in click order.
    result : ClosedReconstruction or OpenReconstruction or None
        Last successful run.
    status : str
        One line for people: what is running or what the last run gave.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> p = rng.normal(size=(400, 3))
    >>> p /= np.linalg.norm(p, axis=1, keepdims=True)
    >>> s = SeedingSession(p, backend="qhull")
    >>> s.add_seed("inside", [0.0, 0.0, 0.0])
    >>> s.run("closed").topology.watertight
    True
    """

    def __init__(self, points, *, backend="auto", path=None):
        from .reconstruction._reconstructor import Reconstructor

        self.points = as_points(points, "points")
        self.reconstructor = Reconstructor(self.points, backend=backend)
        self.path = path
        self._seeds = {k: [] for k in SEED_KINDS}
        self._history = []  # kinds, in the order seeds were added
        self.result = None
        self.mode = None
        self.status = f"{self.points.shape[0]} points; add seeds, then run"
        self.last_seconds = None
        self._spacing = None

    # -- seeds -----------------------------------------------------------------------------

    @property
    def inside(self):
        return np.array(self._seeds["inside"], dtype=np.float64).reshape(-1, 3)

    @property
    def outside(self):
        return np.array(self._seeds["outside"], dtype=np.float64).reshape(-1, 3)

    @property
    def boundary(self):
        return np.array(self._seeds["boundary"], dtype=np.int64)

    def seed_points(self, kind):
        """Coordinates of the seeds of one kind, ``(k, 3) float64``."""
        _check_kind(kind)
        return self.points[self.boundary] if kind == "boundary" else getattr(self, kind)

    @property
    def spacing(self):
        """Median distance from a point to its nearest neighbour (on a sample)."""
        if self._spacing is None:
            from scipy.spatial import cKDTree

            n = self.points.shape[0]
            sample = np.random.default_rng(0).choice(n, size=min(n, 4000), replace=False)
            d, _ = cKDTree(self.points).query(self.points[sample], k=2)
            self._spacing = float(np.median(d[:, 1])) or 1e-9
        return self._spacing

    def seed_from_click(self, kind, vertex, view_dir):
        """Where a click on cloud vertex `vertex`, looking along `view_dir`, puts a seed.

        Returns
        -------
        (3,) float64 for ``"inside"`` / ``"outside"``; the vertex index for
        ``"boundary"``.
        """
        _check_kind(kind)
        v = self._vertex(vertex)
        if kind == "boundary":
            return v
        d = np.asarray(view_dir, dtype=np.float64).reshape(3)
        norm = np.linalg.norm(d)
        if not np.isfinite(norm) or norm == 0:
            raise InvalidInputError(f"`view_dir` must be a non-zero finite vector, got {d}")
        d = d / norm
        p = self.points[v]
        h = self.spacing
        if kind == "outside":
            return p - 0.5 * h * d
        rel = self.points - p
        t = rel @ d
        perp = np.linalg.norm(rel - t[:, None] * d, axis=1)
        beyond = (t > 3 * h) & (perp < 2 * h)
        if not beyond.any():
            raise InvalidInputError(
                f"the view ray through vertex {v} does not meet the cloud again behind it, so "
                f"there is no inside to seed there (a silhouette point, or an open scan); "
                f"click a point facing the camera")
        return p + 0.5 * float(t[beyond].min()) * d

    def add_seed(self, kind, point_or_vertex, view_dir=None):
        """Add a seed.

        Parameters
        ----------
        kind : {"inside", "outside", "boundary"}
        point_or_vertex : (3,) float64 or int
            Coordinates, or a cloud vertex index. For inside/outside seeds a
            vertex needs `view_dir` (see :meth:`seed_from_click`); for
            boundary seeds coordinates snap to the nearest vertex.
        view_dir : (3,) float64, optional
            Direction from the camera to the clicked vertex.
        """
        _check_kind(kind)
        is_vertex = np.ndim(point_or_vertex) == 0
        if kind == "boundary":
            v = self._vertex(point_or_vertex) if is_vertex else self._nearest(point_or_vertex)
            if v in self._seeds["boundary"]:
                raise InvalidInputError(
                    f"vertex {v} is already a boundary vertex; a boundary is a simple "
                    f"polyline (undo to remove the last one)")
            self._seeds["boundary"].append(v)
        else:
            if is_vertex:
                if view_dir is None:
                    raise InvalidInputError(
                        f"an {kind} seed on vertex {int(point_or_vertex)} needs `view_dir` "
                        f"(a seed exactly on a cloud point is ambiguous); or give coordinates")
                xyz = self.seed_from_click(kind, point_or_vertex, view_dir)
            else:
                xyz = np.asarray(point_or_vertex, dtype=np.float64).reshape(-1)
                if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
                    raise InvalidInputError(
                        f"a seed point must be 3 finite coordinates, got {point_or_vertex!r}")
            self._seeds[kind].append(np.array(xyz, dtype=np.float64))
        self._history.append(kind)
        self.status = self._counts()

    def undo(self):
        """Remove the last seed added (of any kind); returns its kind or None."""
        if not self._history:
            return None
        kind = self._history.pop()
        self._seeds[kind].pop()
        self.status = self._counts()
        return kind

    def clear(self, kind=None):
        """Remove all seeds (or all of one kind)."""
        kinds = SEED_KINDS if kind is None else (_check_kind(kind),)
        for k in kinds:
            self._seeds[k].clear()
        self._history = [k for k in self._history if k not in kinds]
        self.status = self._counts()

    def _counts(self):
        s = self._seeds
        return (f"{len(s['inside'])} inside, {len(s['outside'])} outside, "
                f"{len(s['boundary'])} boundary")

    def _vertex(self, v):
        v = int(v)
        if not 0 <= v < self.points.shape[0]:
            raise InvalidInputError(f"vertex {v} out of range [0, {self.points.shape[0]})")
        return v

    def _nearest(self, xyz):
        xyz = np.asarray(xyz, dtype=np.float64).reshape(3)
        return int(np.argmin(np.einsum("ij,ij->i", self.points - xyz, self.points - xyz)))

    # -- running ---------------------------------------------------------------------------

    def run(self, mode="closed", progress=None, **kwargs):
        """Reconstruct from the current seeds; only the cut / the filling reruns.

        Parameters
        ----------
        mode : {"closed", "open"}
            ``"closed"``: watertight surface from the inside/outside seeds
            (``seeds="auto"``, the inside/outside labelling, when there is no
            inside seed).
            ``"open"``: patch bounded by the boundary polyline.
        progress : callable(str), optional
            Called with a line before each stage.
        **kwargs
            Passed to :meth:`Reconstructor.closed` / :meth:`Reconstructor.open`.

        Returns
        -------
        ClosedReconstruction or OpenReconstruction

        Raises
        ------
        LexfilterError
            Bad seeds or boundary (the message says which); the previous
            result is kept.
        """
        if mode not in RUN_MODES:
            raise InvalidInputError(f"`mode` must be one of {RUN_MODES}, got {mode!r}")
        rec = self.reconstructor
        boundary = self.boundary
        if mode == "open" and boundary.size < 3:
            raise InvalidInputError(f"the open patch needs at least 3 boundary vertices, "
                                    f"got {boundary.size}")
        inside, outside = self.inside, self.outside

        def say(msg):
            self.status = msg
            if progress is not None:
                progress(msg)

        t0 = time.perf_counter()
        stages = [("delaunay", "Delaunay triangulation", lambda: rec.tetrahedralization),
                  ("dual_graph", "dual graph", lambda: rec.dual),
                  ("order", "sorting the triangles", lambda: rec.order)]
        if mode == "closed":
            stages += [("orientation", "orienting tetrahedra", lambda: rec.signs),
                       ("forest", "spanning forest (kept for reseeding)", lambda: rec.forest)]
        for key, label, build in stages:
            if key not in rec.timings:
                say(f"{label} ({self.points.shape[0]} points)... "
                    f"{time.perf_counter() - t0:.1f} s")
                build()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            if mode == "closed":
                say("lexicographic min cut (union-find)...")
                if inside.shape[0]:
                    kwargs.setdefault("seeds", "explicit")
                    result = rec.closed(inside=inside, outside=outside, **kwargs)
                else:
                    kwargs.setdefault("seeds", "persistence")
                    result = rec.closed(outside=outside, **kwargs)
            else:
                say("co-tree filling...")
                result = rec.open(np.r_[boundary, boundary[:1]], **kwargs)
        self.last_seconds = time.perf_counter() - t0
        self.result, self.mode = result, mode
        topo = result.topology
        shape = ("watertight" if topo.watertight else
                 f"{topo.boundary_loops} boundary loop(s)")
        self.status = (f"{mode}: {result.faces.shape[0]} faces, {shape}, "
                       f"genus {topo.genus}, in {self.last_seconds:.2f} s")
        if caught:
            self.status += " | " + str(caught[-1].message)
        return result

    @property
    def faces(self):
        """Faces of the last result, ``(m, 3) int64`` indexing :attr:`points`."""
        return np.zeros((0, 3), dtype=np.int64) if self.result is None else self.result.faces

    # -- files -----------------------------------------------------------------------------

    def default_path(self, what):
        """Default file names next to the input: ``<scan>_picked_points.pp`` (the closed
        filter's default), ``<scan>_boundary.pp``, ``<scan>_lexicographic_<mode>.ply``."""
        root = os.path.splitext(self.path or "cloud")[0]
        return {"seeds": f"{root}_picked_points.pp", "boundary": f"{root}_boundary.pp",
                "mesh": f"{root}_lexicographic_{self.mode or 'closed'}.ply"}[what]

    def save_pp(self, path=None, which="seeds"):
        """Write the seeds as a MeshLab PickPoints file; returns the path.

        ``which="seeds"``: inside seeds named ``in1, in2, ...`` and outside
        seeds ``out1, ...`` (the closed filter's ``seedsource="pickpoints"``).
        ``which="boundary"``: the boundary vertices in click order, named
        ``1, 2, ...`` (the open filter's ``boundarysource="pickpoints"``).
        """
        from .io._pickpoints import write_pickpoints

        if which not in ("seeds", "boundary"):
            raise InvalidInputError(f"`which` must be 'seeds' or 'boundary', got {which!r}")
        path = path or self.default_path(which)
        if which == "seeds":
            pts = np.r_[self.inside, self.outside]
            names = [f"in{i + 1}" for i in range(len(self.inside))] + \
                    [f"out{i + 1}" for i in range(len(self.outside))]
        else:
            pts = self.points[self.boundary]
            names = [str(i + 1) for i in range(len(pts))]
        write_pickpoints(path, pts, names, data_file=self.path or "")
        return path

    def load_pp(self, path, which="seeds"):
        """Add the points of a PickPoints file as seeds (``out*`` names outside) or as
        boundary vertices (snapped to the nearest cloud vertex, in file order)."""
        from .io._pickpoints import read_pickpoints, split_seeds

        picked = read_pickpoints(path)
        if which == "boundary":
            for p in picked.points:
                self.add_seed("boundary", p)
        else:
            inside, outside = split_seeds(picked)
            for p in inside:
                self.add_seed("inside", p)
            for p in outside:
                self.add_seed("outside", p)

    def save_mesh(self, path=None):
        """Write the last result as PLY through PyMeshLab (all cloud points kept, so
        vertex indices match the input); returns the path."""
        import pymeshlab

        if self.result is None:
            raise InvalidInputError("nothing to save yet: run a reconstruction first")
        path = path or self.default_path("mesh")
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(vertex_matrix=self.points,
                                   face_matrix=np.ascontiguousarray(self.faces, dtype=np.int32)),
                    mesh_name=f"lexicographic {self.mode}")
        ms.save_current_mesh(path)
        return path


def _check_kind(kind):
    if kind not in SEED_KINDS:
        raise InvalidInputError(f"seed kind must be one of {SEED_KINDS}, got {kind!r}")
    return kind


_COLORS = {"inside": (0.1, 0.75, 0.2), "outside": (0.9, 0.15, 0.1), "boundary": (0.1, 0.35, 0.95)}


class SeedingViewer:
    """Polyscope front of a :class:`SeedingSession`; every widget forwards to it.

    Clicking a cloud point (a click without drag: polyscope's selection) adds
    a seed of the current kind. The ``on_*`` methods are what the widgets
    call; tests call them directly.
    """

    CLOUD = "cloud"
    MESH = "reconstruction"

    def __init__(self, session, *, point_radius=None):
        import polyscope as ps

        self.ps = ps
        self.session = session
        self.kind = "inside"
        self.run_mode = "closed"
        self.message = ""
        self._thread = None
        self._finished = None  # (result or None, error or None), set by the worker
        self._dirty = True
        self.point_radius = point_radius
        self.paths = {"seeds": session.default_path("seeds"),
                      "boundary": session.default_path("boundary"),
                      "mesh": session.default_path("mesh")}

    # -- setup -----------------------------------------------------------------------------

    def register(self):
        """Register the cloud and the callback (after ``ps.init``)."""
        ps = self.ps
        ps.set_up_dir("z_up")
        ps.set_ground_plane_mode("shadow_only")
        cloud = ps.register_point_cloud(self.CLOUD, self.session.points, color=(0.55, 0.55, 0.6))
        if self.point_radius is not None:
            cloud.set_radius(self.point_radius, relative=True)
        ps.set_user_callback(self.callback)
        self.refresh()

    # -- what the widgets call -------------------------------------------------------------

    def set_kind(self, kind):
        self.kind = _check_kind(kind)

    def view_dir_to(self, vertex):
        """Unit vector from the camera to a cloud vertex."""
        cam = np.asarray(self.ps.get_view_camera_parameters().get_position(), dtype=np.float64)
        d = self.session.points[int(vertex)] - cam
        n = np.linalg.norm(d)
        return d / n if n > 0 else np.asarray(
            self.ps.get_view_camera_parameters().get_look_dir(), dtype=np.float64)

    def on_cloud_click(self, vertex, view_dir=None):
        """A click on cloud vertex `vertex`: add a seed of the current kind there."""
        if view_dir is None:
            view_dir = self.view_dir_to(vertex)
        try:
            self.session.add_seed(self.kind, int(vertex), view_dir=view_dir)
            self.message = ""
        except LexfilterError as exc:
            self.message = str(exc)
        self._dirty = True

    def on_undo(self):
        self.session.undo()
        self._dirty = True

    def on_clear(self):
        self.session.clear()
        self._dirty = True

    def on_run(self, mode=None):
        """Start a run in a background thread (ignored while one is going)."""
        if self.running:
            return False
        mode = mode or self.run_mode
        self._finished = None

        def work():
            try:
                self._finished = (self.session.run(mode), None)
            except LexfilterError as exc:
                self._finished = (None, exc)
            except Exception as exc:  # shown in the status line, not lost in a thread
                self._finished = (None, exc)

        self.message = ""
        self._thread = threading.Thread(target=work, name="lexfilter-run", daemon=True)
        self._thread.start()
        return True

    @property
    def running(self):
        return self._thread is not None and self._thread.is_alive()

    def wait(self, timeout=None):
        """Block until the current run ends, then show its result (for scripts and tests)."""
        if self._thread is not None:
            self._thread.join(timeout)
        self.poll()

    def on_save_seeds(self, which="seeds"):
        try:
            self.message = f"saved {self.session.save_pp(self.paths[which], which)}"
        except (LexfilterError, OSError) as exc:
            self.message = str(exc)

    def on_save_mesh(self):
        try:
            self.message = f"saved {self.session.save_mesh(self.paths['mesh'])}"
        except (LexfilterError, OSError, RuntimeError) as exc:
            self.message = str(exc)

    # -- drawing ---------------------------------------------------------------------------

    def poll(self):
        """Pick up a finished run (main thread: polyscope is not thread-safe)."""
        if self._finished is None or self.running:
            return
        result, error = self._finished
        self._finished = None
        if error is not None:
            self.message = f"{type(error).__name__}: {error}"
            self.session.status = "run failed"
        self._dirty = True

    def refresh(self):
        """Redraw seeds and mesh from the session."""
        ps = self.ps
        s = self.session
        for kind in SEED_KINDS:
            name = f"{kind} seeds"
            pts = s.seed_points(kind)
            if pts.shape[0] == 0:
                if ps.has_point_cloud(name):
                    ps.remove_point_cloud(name)
                continue
            pc = ps.register_point_cloud(name, pts, color=_COLORS[kind])
            pc.set_radius(0.012, relative=True)
        if s.boundary.size >= 2:
            b = s.boundary
            edges = np.stack([np.arange(b.size), np.roll(np.arange(b.size), -1)], axis=1)
            if b.size == 2:
                edges = edges[:1]
            ps.register_curve_network("boundary polyline", s.points[b], edges,
                                      color=_COLORS["boundary"]).set_radius(0.004, relative=True)
        elif ps.has_curve_network("boundary polyline"):
            ps.remove_curve_network("boundary polyline")
        if s.result is not None:
            m = ps.register_surface_mesh(self.MESH, s.points, s.faces, color=(0.95, 0.75, 0.35),
                                         smooth_shade=False, back_face_policy="different")
            if s.faces.shape[0] < 200_000:
                m.set_edge_width(0.5)
        self._dirty = False

    def callback(self):
        """Polyscope's per-frame user callback: widgets, clicks, run status."""
        import polyscope.imgui as psim

        ps = self.ps
        self.poll()
        if ps.have_selection():
            pick = ps.get_selection()
            ps.reset_selection()
            if pick.is_hit and pick.structure_name == self.CLOUD:
                self.on_cloud_click(int(pick.structure_data.get("index", pick.local_index)))
        psim.TextUnformatted("Click a cloud point to add a seed:")
        for kind in SEED_KINDS:
            if psim.RadioButton(kind, self.kind == kind):
                self.set_kind(kind)
            if kind != SEED_KINDS[-1]:
                psim.SameLine()
        if psim.Button("Undo"):
            self.on_undo()
        psim.SameLine()
        if psim.Button("Clear"):
            self.on_clear()
        psim.Separator()
        for mode in RUN_MODES:
            if psim.RadioButton(f"{mode}##mode", self.run_mode == mode):
                self.run_mode = mode
            psim.SameLine()
        if psim.Button("Run" if not self.running else "Running..."):
            self.on_run()
        psim.TextUnformatted(self.session.status)
        if self.message:
            psim.TextColored((1.0, 0.45, 0.3, 1.0), self.message)
        psim.Separator()
        for what, label in (("seeds", "Save seeds (.pp)"), ("boundary", "Save boundary (.pp)"),
                            ("mesh", "Save mesh (.ply)")):
            _, self.paths[what] = psim.InputText(f"##{what}", self.paths[what])
            psim.SameLine()
            if psim.Button(label):
                self.on_save_mesh() if what == "mesh" else self.on_save_seeds(what)
        if self._dirty:
            self.refresh()


def _load_points(path):
    """The points of a scan (anything :func:`lexfilter.batch._load` reads, ``.npy`` included).

    Raises FileFormatError (a LexfilterError) naming the file and the problem.
    """
    import pymeshlab

    from .batch import _load

    ms = pymeshlab.MeshSet()
    _load(ms, path)
    return np.array(ms.current_mesh().vertex_matrix(), dtype=np.float64)


def _import_polyscope():
    try:
        import polyscope  # noqa: F401
    except ImportError as exc:
        raise ImportError(_POLYSCOPE_HINT) from exc


#: --polyscope-backend values; polyscope 2.6 refuses anything else (an empty string too)
POLYSCOPE_BACKENDS = ("auto", "openGL3_glfw", "openGL3_egl", "openGL_mock")


def _no_display_reason(backend):
    """Why `backend` cannot open a window here (None when it may): on Linux, glfw needs
    an X11 or Wayland display; EGL and the mock backend need none."""
    if backend not in ("auto", "openGL3_glfw") or not sys.platform.startswith("linux"):
        return None
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"):
        return None
    return ("no display to open the viewer's window on (DISPLAY and WAYLAND_DISPLAY are "
            "unset); run it in a desktop session, over ssh -X, or under xvfb-run")


def _init_polyscope(ps, backend):
    """``ps.init(backend)`` with polyscope's own messages kept off the terminal; returns
    None, or the one line that says why it failed."""
    from .io._mlx import captured_native_stdout

    try:
        with captured_native_stdout() as said:
            ps.init(backend)
    except RuntimeError:
        # polyscope's exit handler raises again unless something was initialised
        with contextlib.suppress(Exception), captured_native_stdout():
            ps.init("openGL_mock")
        lines = [ln.strip() for ln in "".join(said).splitlines() if "EXCEPTION" in ln]
        detail = lines[-1].split("]")[-1].strip() if lines else "no backend could start"
        return f"polyscope could not open a window with backend {backend!r}: {detail}"
    return None


class _ViewParser(argparse.ArgumentParser):
    """Bad arguments exit with 1, the code ``lexfilter`` documents for usage errors."""

    def error(self, message):
        from .cli import EXIT_USAGE

        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def main(argv=None):
    """``lexfilter view INPUT``: the seeding viewer. Returns an exit status.

    0 when the window was closed; 1 when nothing could be shown (bad
    arguments, a missing input, polyscope not installed, no display);
    3 when the scan could not be read. Errors print one line.
    """
    from .cli import EXIT_FAILED, EXIT_OK, EXIT_USAGE

    ap = _ViewParser(
        prog="lexfilter view", description="Interactive seeding viewer: click inside/outside "
        "seeds or boundary vertices on a point cloud and run the lexicographic closed "
        "reconstruction or open patch (polyscope).",
        epilog="exit codes: 0 window closed; 1 usage error, nothing shown (bad arguments, "
               "missing input, polyscope not installed, no display); 3 the scan could not "
               "be read.")
    ap.add_argument("input", help="point cloud (anything PyMeshLab reads, or .npy)")
    ap.add_argument("--pp", help="PickPoints file of seeds to start from (out* = outside)")
    ap.add_argument("--boundary-pp", help="PickPoints file of boundary vertices, in order")
    ap.add_argument("--mode", choices=RUN_MODES, default="closed", help="what Run does first")
    ap.add_argument("--backend", choices=("auto", "cgal", "qhull"), default="auto")
    ap.add_argument("--point-radius", type=float, default=None,
                    help="point radius relative to the scene size")
    ap.add_argument("--polyscope-backend", choices=POLYSCOPE_BACKENDS, default="auto",
                    help="polyscope's rendering backend: auto (a window through glfw), "
                         "openGL3_glfw, openGL3_egl (headless), openGL_mock (no drawing) "
                         "(default: auto)")
    ap.add_argument("--run", action="store_true", help="run once before showing")
    args = ap.parse_args(argv)

    def fail(message, code):
        print(f"lexfilter view: error: {message}", file=sys.stderr)
        return code

    try:
        _import_polyscope()
    except ImportError as exc:
        return fail(exc, EXIT_USAGE)
    for path in (args.input, args.pp, args.boundary_pp):
        if path is not None and not os.path.isfile(path):
            return fail(f"{path!r} " + ("is a folder, not a scan" if os.path.isdir(path)
                                        else "does not exist"), EXIT_USAGE)
    reason = _no_display_reason(args.polyscope_backend)
    if reason:
        return fail(reason, EXIT_USAGE)
    import polyscope as ps

    try:
        session = SeedingSession(_load_points(args.input), backend=args.backend, path=args.input)
        if args.pp:
            session.load_pp(args.pp, "seeds")
        if args.boundary_pp:
            session.load_pp(args.boundary_pp, "boundary")
    except (LexfilterError, OSError) as exc:
        return fail(" ".join(str(exc).split()), EXIT_FAILED)
    viewer = SeedingViewer(session, point_radius=args.point_radius)
    viewer.run_mode = args.mode
    ps.set_program_name("lexfilter view")
    reason = _init_polyscope(ps, args.polyscope_backend)
    if reason:
        return fail(reason, EXIT_USAGE)
    viewer.register()
    if args.run:
        viewer.on_run()
    ps.show()
    return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
