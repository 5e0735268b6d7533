"""Watertight reconstruction: lexicographic min cut of the completed Delaunay complex.

Pipeline (DESIGN §3): Delaunay → dual graph with one infinite vertex →
triangle order → seeds → lexicographic min cut (union-find, §4 Fact 1) →
the cut triangles, each oriented from its inside tetrahedron outwards.
Every stage after the triangulation runs in the C++ engine
(engine/include/lexfilter/closed.hpp, :class:`ClosedComplex`); this module
checks the arguments, calls it and wraps its answer in the public types.
"""

import dataclasses
import functools
import time
import warnings

import numpy as np

from .._errors import InvalidInputError, LexfilterWarning, SeedError
from ..core._validation import as_array, as_flag, as_points, as_real

__all__ = ["SeedReport", "ReconstructionInfo", "ClosedReconstruction", "reconstruct_closed",
           "SEED_SOURCES"]

SEED_SOURCES = ("auto", "explicit", "normals", "persistence")


@dataclasses.dataclass(frozen=True)
class SeedReport:
    """Which seeds were used and where they came from.

    Attributes
    ----------
    source : str
        ``"explicit"`` (points given), ``"normals"`` (points offset along
        oriented normals), ``"labelling"`` (the automatic inside/outside
        labelling; its message says so when it fell back on the voids, which
        the source then names: ``"persistence"``), ``"persistence"``
        (automatic voids) or ``"regions"`` (k-label partition).
    tetrahedra : (s,) int64
        Seed dual vertices; ``n_tetrahedra`` stands for the infinite vertex.
    labels : (s,) int64
        Label of each seed: 0 outside, 1 inside (or the region label + 1).
    voids : tuple of Void
        With ``source="persistence"``: the voids used, then the next few
        that did not stand out, for the record.
    n_conflicts : int
        Normal-offset seeds dropped because inside and outside seeds fell
        in the same tetrahedron.
    message : str
        One line for people.
    warnings : tuple of str
        The labelling used although unsure (also in `message`, warned as
        :class:`~lexfilter.LexfilterWarning`).
    """

    source: str
    tetrahedra: np.ndarray
    labels: np.ndarray
    voids: tuple = ()
    n_conflicts: int = 0
    message: str = ""
    warnings: tuple = ()


@dataclasses.dataclass(frozen=True)
class ReconstructionInfo:
    """Measures of a reconstruction run.

    Attributes
    ----------
    backend : str
        Delaunay backend that ran.
    n_points, n_tetrahedra, n_triangles : int
    dropped_points : (k,) int64
        Input points that are not Delaunay vertices (duplicates, or qhull's
        numerically coplanar points); they cannot be on the surface.
    points_used : int
        Input points that are vertices of the output.
    point_share : float
        ``points_used / n_points``.
    timings : dict
        Seconds per stage (``delaunay``, ``dual_graph``, ``order``, ...)
        computed for this call; ``seeds`` includes the stages it needed
        first (``locator``, ``filtration_values``, ``voids_16``), so the sum
        may exceed `seconds`. On two threads the cut builds its faces on the
        second one as it goes: ``cut`` then holds most of the faces' work and
        ``output`` what is left after it.
    translation : (3,) float64
        The centroid subtracted before triangulating.
    repair : dict or None
        What ``make_manifold=True`` changed.
    insertion : dict or None
        What ``insert_skipped_points=True`` changed (see
        :func:`lexfilter.reconstruction.insert_skipped_points`), else None.
    warnings : tuple of str
    seconds : float
        Wall time of the call, the stages it computed included.
    """

    backend: str
    n_points: int
    n_tetrahedra: int
    n_triangles: int
    dropped_points: np.ndarray
    points_used: int
    point_share: float
    timings: dict
    translation: np.ndarray
    repair: "dict | None" = None
    warnings: tuple = ()
    seconds: float = float("nan")
    insertion: "dict | None" = None


@dataclasses.dataclass(frozen=True)
class ClosedReconstruction:
    """Result of :func:`reconstruct_closed`.

    Attributes
    ----------
    faces : (m, 3) int64
        Triangles indexing the input points, normals pointing outwards
        (from a higher label towards a lower one for k labels), listed in
        increasing triangle order.
    tet_labels : (t,) int64
        Label of every Delaunay tetrahedron (0 outside, 1 inside, or
        region labels).
    seeds : SeedReport
    topology : SurfaceTopology
    info : ReconstructionInfo
    """

    faces: np.ndarray
    tet_labels: np.ndarray
    seeds: SeedReport
    topology: "SurfaceTopology"
    info: ReconstructionInfo

    def measures(self):
        """Flat dict of scalar measures (what the PyMeshLab filter returns).

        Topology under PyMeshLab's names (:meth:`SurfaceTopology.measures`),
        then the run: points used, seeds, ``seconds_<stage>`` per stage.
        """
        d = self.topology.measures(self.info.n_points)
        d.update(points_used=self.info.points_used, point_share=self.info.point_share,
                 n_dropped_points=int(self.info.dropped_points.size), backend=self.info.backend,
                 seed_source=self.seeds.source, n_seeds=int(self.seeds.tetrahedra.size),
                 seed_message=self.seeds.message, seed_warnings=len(self.seeds.warnings),
                 points_inserted=int((self.info.insertion or {}).get("points_inserted", 0)),
                 total_seconds=float(self.info.seconds))
        d.update(stage_seconds(self.info.timings))
        return d


def stage_seconds(timings):
    """``seconds_<stage>`` measures; a stage cached per argument (``voids_16``: the 16
    most persistent voids) is reported under its plain name."""
    out = {}
    for k, v in timings.items():
        name = "voids" if k.startswith("voids_") else k
        out[f"seconds_{name}"] = out.get(f"seconds_{name}", 0.0) + v
    return out


def _points_or_none(value, name):
    if value is None:
        return None
    arr = as_array(value, name)
    if arr.ndim == 1 and arr.size == 3:
        arr = arr.reshape(1, 3)
    return as_points(arr, name, min_points=0)


def _normals(rec, normals):
    nrm = as_points(normals, "normals")
    if nrm.shape[0] != rec.n_points:
        raise InvalidInputError(
            f"`normals` must have one row per point ({rec.n_points}), got {nrm.shape[0]}")
    return nrm


def _engine_arguments(rec, inside, outside, normals, regions, seeds, min_persistence):
    """The engine's seed arguments: checked here with the messages of the Python API,
    the source resolved (``"auto"``: `inside` when given, even empty, else the
    engine's ``"labelling"``: the inside/outside labelling with its trust checks and
    persistence fallbacks, engine/src/seeds.cpp)."""
    inside = _points_or_none(inside, "inside")
    outside = _points_or_none(outside, "outside")
    kwargs = dict(inside=inside, outside=outside)
    if regions is not None:
        if inside is not None:
            raise InvalidInputError("give either `inside` or `regions`, not both")
        regions = list(regions)
        if not regions:
            raise SeedError("`regions` is empty: give at least one group of seed points")
        groups = []
        for k, group in enumerate(regions):
            g = _points_or_none(group, f"regions[{k}]")
            if g is None or g.shape[0] == 0:
                raise SeedError(f"`regions[{k}]` has no points")
            groups.append(g)
        return dict(kwargs, regions=groups, seeds="auto")
    if seeds == "auto":
        if inside is None:  # issue 19: the engine's labelling, with its persistence fallbacks
            if normals is not None:  # only a hint to the labelling
                kwargs["normals"] = _normals(rec, normals)
            return dict(kwargs, inside=None, seeds="labelling")
        seeds = "explicit"
    if seeds == "explicit" and (inside is None or inside.shape[0] == 0):
        raise SeedError("`seeds='explicit'` needs at least one `inside` point")
    if seeds == "normals":
        if normals is None:
            raise SeedError("`seeds='normals'` needs `normals` (one oriented normal per point)")
        kwargs["normals"] = _normals(rec, normals)
    if seeds != "explicit":
        kwargs["inside"] = None  # the engine reads inside markers for explicit seeds only
    return dict(kwargs, seeds=seeds)


def _seed_report(seeds):
    """SeedReport of the engine's seed dict."""
    from ._autoseeds import Void, _copy_of

    voids = tuple(Void(int(v[0]), float(v[1]), float(v[2]), float(v[3]),
                       functools.partial(_copy_of, members)) for v, members in seeds["voids"])
    return SeedReport(seeds["source"], seeds["tetrahedra"].astype(np.int64),
                      seeds["labels"].astype(np.int64), voids, int(seeds["n_conflicts"]),
                      seeds["message"], tuple(seeds["warnings"]))


# stages the engine runs at every call; the others it computes once and keeps
_PER_CALL = frozenset(("seeds", "labelling", "cut", "repair", "insertion", "output",
                       "topology"))


def _cut_faces(rec, partition):
    """The cut triangles of a labelling in increasing order, each facing out of its
    higher-labelled side, in the internal numbering (for the clean-ups)."""
    faces = rec.engine.oriented_faces(np.asarray(partition.labels, dtype=np.int32))
    return rec.to_internal(faces.astype(np.int64))


def closed_from_reconstructor(rec, inside=None, outside=None, *, normals=None, regions=None,
                              seeds="auto", min_persistence=2.0, make_manifold=False,
                              insert_skipped_points=False, min_point_share=0.5,
                              max_normal_seeds=4096):
    from ._topology import SurfaceTopology

    if not isinstance(seeds, str) or seeds not in SEED_SOURCES:  # before any geometry is computed
        raise InvalidInputError(f"`seeds` must be one of {SEED_SOURCES}, got {seeds!r}")
    # persistence is a ratio birth / death >= 1; below 1 every void qualifies
    min_persistence = as_real(min_persistence, "min_persistence", low=1.0)
    min_point_share = as_real(min_point_share, "min_point_share", low=0.0, high=1.0)
    make_manifold = as_flag(make_manifold, "make_manifold")
    insert_skipped_points = as_flag(insert_skipped_points, "insert_skipped_points")
    if isinstance(max_normal_seeds, (bool, np.bool_)) or not isinstance(
            max_normal_seeds, (int, np.integer)) or max_normal_seeds < 1:
        raise InvalidInputError(
            f"`max_normal_seeds` must be a positive integer, got {max_normal_seeds!r}")
    t_call = time.perf_counter()
    t_start = dict(rec.timings)
    engine = rec.engine
    args = _engine_arguments(rec, inside, outside, normals, regions, seeds, min_persistence)
    def progress(stage, seconds):  # the engine's kept stages, as the Reconstructor's own
        if stage not in _PER_CALL:
            rec._report(stage, seconds)

    r = engine.reconstruct(**args, min_persistence=min_persistence,
                           make_manifold=make_manifold, insert_skipped_points=insert_skipped_points,
                           max_normal_seeds=int(max_normal_seeds), reuse=rec.reuse,
                           progress=None if rec.progress is None else progress)
    for name, seconds in r["timings"].items():  # the engine's kept stages, as the Reconstructor's
        if name not in _PER_CALL:
            rec.timings.setdefault(name, seconds)
    report = _seed_report(r["seeds"])
    faces, topology = r["faces"], r["topology"]
    # the clean-ups ran in the engine (cleanups.hpp), after the cut
    repair, insertion = r.get("repair"), r.get("insertion")
    faces = faces.astype(np.int64)
    topo = SurfaceTopology(**topology)
    # stages computed for this call (cached ones cost nothing now)
    stage = {k: v for k, v in rec.timings.items() if k not in t_start and k != "engine"}
    stage.update(r["timings"])
    used = topo.n_vertices  # the points on a face (faces index the points)
    share = used / rec.n_points
    notes = list(report.warnings)  # the labelling used although unsure
    for msg in notes:
        warnings.warn(msg, LexfilterWarning, stacklevel=3)
    if share < min_point_share:
        msg = (f"only {used} of {rec.n_points} points ({100 * share:.1f}%) lie on the "
               f"reconstructed surface: the seeds probably do not match the object (an open "
               f"scan closed into a blob?); try the open patch or better inside seeds")
        warnings.warn(msg, LexfilterWarning, stacklevel=3)
        notes.append(msg)
    dropped = r["dropped_points"].astype(np.int64)
    info = ReconstructionInfo(rec.backend, rec.n_points, int(r["n_tetrahedra"]),
                              int(r["n_triangles"]), dropped, used, share, stage,
                              np.array(rec.centroid, dtype=np.float64), repair, tuple(notes),
                              time.perf_counter() - t_call, insertion)
    return ClosedReconstruction(faces, r["tet_labels"].astype(np.int64), report, topo, info)


def reconstruct_closed(points, *, inside=None, outside=None, normals=None, seeds="auto",
                       regions=None, backend="auto", min_persistence=2.0, make_manifold=False,
                       insert_skipped_points=False, min_point_share=0.5):
    """Watertight triangle mesh through the points: lexicographic min cut (paper §6.1).

    Parameters
    ----------
    points : (n, 3) float64
        The cloud. Output faces index its rows.
    inside : (a, 3) float64, optional
        Points inside the object; each selects the tetrahedron containing it.
    outside : (b, 3) float64, optional
        Points outside the object, in addition to everything beyond the
        convex hull (always outside).
    normals : (n, 3) float64, optional
        Outward normals; with ``seeds="normals"`` points offset by half the
        local spacing along ``-n`` and ``+n`` become inside and outside seeds
        (at most 4096 of each); a tetrahedron receiving both is dropped and
        counted. With ``"auto"`` only a hint to the labelling.
    seeds : {"auto", "explicit", "normals", "persistence"}
        ``"auto"`` (default): `inside` if given, else the inside/outside
        labelling of the Delaunay tetrahedra (confident tetrahedra on both
        sides, `normals` only a hint; the persistence voids where it is not
        trusted, a :class:`~lexfilter.LexfilterWarning` where it is unsure and
        no void stands out, a :class:`~lexfilter.SeedError` pointing to the
        open patch on an open scan; the engine's seed source ``"labelling"``,
        engine/src/seeds.cpp, issue 19).
        ``"persistence"``: the enclosed voids of the Delaunay filtration
        whose persistence ratio is at least `min_persistence` (no input
        needed, DESIGN §5; the ``"auto"`` of earlier versions).
    regions : sequence of (k_i, 3) float64, optional
        k-label partition: region ``i`` gets label ``i + 1``, the outside 0;
        one surface separates every pair of differently labelled regions.
    backend : {"auto", "cgal", "qhull"}
    min_persistence : float
        Threshold of the automatic seeds (birth / death ratio).
    make_manifold : bool
        Relabel tetrahedra around non-manifold edges and vertices until the
        surface is a 2-manifold (reported in ``info.repair``). Off by default
        so that the lexicographic optimum stays visible.
    insert_skipped_points : bool
        Put on the surface the points the optimum passes by (noise outliers),
        each by relabelling one tetrahedron: a triangle ``abc`` over the
        point ``p`` becomes ``pab, pbc, pca``. Watertightness, manifoldness
        and genus are unchanged (reported in ``info.insertion``; applied
        after `make_manifold`). Off by default: the result is then no longer
        the lexicographic optimum.
    min_point_share : float
        Warn when fewer than this share of the points end up on the surface.

    Returns
    -------
    ClosedReconstruction

    Raises
    ------
    InvalidInputError
        Bad shapes, NaN/inf coordinates.
    DegenerateInputError
        Fewer than 4 points, or coplanar cloud.
    SeedError
        Inside seed outside the hull or in the same tetrahedron as an outside
        seed; no enclosed void found with ``seeds="persistence"``.

    Warns
    -----
    LexfilterWarning
        Points left out of the triangulation (duplicates); few points used.

    Notes
    -----
    The cut is the lexicographically minimal set of triangles separating the
    inside from the outside seeds for the order ``(R_B asc, R_C desc, sorted
    vertex triple)``; it equals the lex-minimal 2-chain homologous to the
    boundary of the inside seeds in the completed Delaunay complex minus the
    seeds (paper Alg. 5), computed by one union-find pass.

    References
    ----------
    D. Cohen-Steiner, A. Lieutier, J. Vuillamy, *Lexicographic optimal
    homologous chains and applications to point cloud triangulations*,
    SoCG 2020.
    """
    from ._reconstructor import Reconstructor

    rec = Reconstructor(points, backend=backend, reuse=False)
    return rec.closed(inside=inside, outside=outside, normals=normals, seeds=seeds,
                      regions=regions, min_persistence=min_persistence,
                      make_manifold=make_manifold, insert_skipped_points=insert_skipped_points,
                      min_point_share=min_point_share)
