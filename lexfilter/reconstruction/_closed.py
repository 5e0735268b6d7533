"""Watertight reconstruction: lexicographic min cut of the completed Delaunay complex.

Pipeline (DESIGN §3): Delaunay → dual graph with one infinite vertex →
triangle order → seeds → lexicographic min cut (union-find, §4 Fact 1) →
the cut triangles, each oriented from its inside tetrahedron outwards.
"""

import dataclasses
import time
import warnings
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

from .._errors import InvalidInputError, LexfilterWarning, SeedError
from ..core._kernels import argsort_nonnegative, thread_count
from ..core._lexmincut import lexicographic_partition, partition_on_forest
from ..core._validation import as_array, as_flag, as_points, as_real
from ._topology import SurfaceTopology, surface_topology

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
        labelling), ``"persistence"`` (automatic voids) or ``"regions"``
        (k-label partition).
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
    """

    source: str
    tetrahedra: np.ndarray
    labels: np.ndarray
    voids: tuple = ()
    n_conflicts: int = 0
    message: str = ""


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
        computed for this call. Some stages run side by side on two cores
        (the triangle order while the seeds are found), so their sum may
        exceed `seconds`.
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
    topology: SurfaceTopology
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
                 seed_message=self.seeds.message,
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


def _located(rec, pts, name, *, outside_ok):
    tets = rec.locate(pts)
    miss = np.flatnonzero(tets < 0)
    if miss.size and not outside_ok:
        i = int(miss[0])
        raise SeedError(
            f"`{name}` seed {i} at {pts[i].tolist()} lies outside the convex hull of the "
            f"cloud, so it cannot be inside the object; move it inside or drop it")
    tets[miss] = rec.dual.infinite  # outside the hull means the outside vertex
    return tets


def _normal_seeds(rec, normals, max_seeds):
    from scipy.spatial import cKDTree

    n = rec.n_points
    nrm = as_points(normals, "normals")
    if nrm.shape[0] != n:
        raise InvalidInputError(
            f"`normals` must have one row per point ({n}), got {nrm.shape[0]}")
    length = np.linalg.norm(nrm, axis=1)
    ok = length > 0
    if not ok.any():
        raise SeedError("`normals` are all zero; cannot derive inside/outside seeds")
    idx = np.flatnonzero(ok)
    idx = idx[np.linspace(0, idx.size - 1, min(max_seeds, idx.size)).astype(np.int64)]
    # offset by half the distance to the nearest other point: stays in the
    # first tetrahedron layer on each side of the sample
    dist, _ = cKDTree(rec.local_points).query(rec.local_points[rec.to_internal(idx)], k=2)
    eps = 0.5 * dist[:, 1] / rec.scale  # local lengths are in scaled units
    unit = nrm[idx] / length[idx, None]
    inside = rec.points[idx] - eps[:, None] * unit
    outside = rec.points[idx] + eps[:, None] * unit
    t_in = rec.locate(inside)
    t_out = rec.locate(outside)
    t_out[t_out < 0] = rec.dual.infinite
    t_in = t_in[t_in >= 0]
    clash = np.intersect1d(t_in, t_out)
    t_in = np.setdiff1d(t_in, clash)
    t_out = np.union1d(np.setdiff1d(t_out, clash), [rec.dual.infinite])
    return t_in, t_out, int(clash.size)


def _resolve_seeds(rec, inside, outside, normals, regions, seeds, min_persistence,
                   max_normal_seeds):
    inf = rec.dual.infinite
    if seeds not in SEED_SOURCES:
        raise InvalidInputError(f"`seeds` must be one of {SEED_SOURCES}, got {seeds!r}")
    inside = _points_or_none(inside, "inside")
    outside = _points_or_none(outside, "outside")
    out_tets = np.array([inf], dtype=np.int64)
    if outside is not None and outside.shape[0]:
        out_tets = np.union1d(out_tets, _located(rec, outside, "outside", outside_ok=True))

    if regions is not None:
        if inside is not None:
            raise InvalidInputError("give either `inside` or `regions`, not both")
        regions = list(regions)
        if not regions:
            raise SeedError("`regions` is empty: give at least one group of seed points")
        tets, labels = [out_tets], [np.zeros(out_tets.size, dtype=np.int64)]
        for k, group in enumerate(regions):
            g = _points_or_none(group, f"regions[{k}]")
            if g is None or g.shape[0] == 0:
                raise SeedError(f"`regions[{k}]` has no points")
            t = np.unique(_located(rec, g, f"regions[{k}]", outside_ok=False))
            tets.append(t)
            labels.append(np.full(t.size, k + 1, dtype=np.int64))
        tets, labels = np.concatenate(tets), np.concatenate(labels)
        _check_disjoint(tets, labels, inf)
        return SeedReport("regions", tets, labels,
                          message=f"{len(regions)} regions plus the outside")

    if seeds == "auto":
        if inside is None:  # issue 19: the inside/outside labelling (_autolabel.py); normals
            from ._autolabel import labelling_seeds  # are only its hint there
            return labelling_seeds(rec, out_tets, normals, min_persistence)
        seeds = "explicit"
    if seeds == "explicit":
        if inside is None or inside.shape[0] == 0:
            raise SeedError("`seeds='explicit'` needs at least one `inside` point")
        in_tets = np.unique(_located(rec, inside, "inside", outside_ok=False))
        tets = np.concatenate([in_tets, out_tets])
        labels = np.r_[np.ones(in_tets.size, dtype=np.int64), np.zeros(out_tets.size, dtype=np.int64)]
        _check_disjoint(tets, labels, inf)
        return SeedReport("explicit", tets, labels,
                          message=f"{inside.shape[0]} inside point(s) in {in_tets.size} "
                                  f"tetrahedra; outside = infinity + {out_tets.size - 1}")
    if seeds == "normals":
        if normals is None:
            raise SeedError("`seeds='normals'` needs `normals` (one oriented normal per point)")
        in_tets, n_out, clash = _normal_seeds(rec, normals, max_normal_seeds)
        if in_tets.size == 0:
            raise SeedError("no inside seed survived from the normals (all offsets fell "
                            "outside the hull or clashed); are the normals oriented outwards?")
        tets = np.concatenate([in_tets, np.union1d(n_out, out_tets)])
        labels = np.r_[np.ones(in_tets.size, dtype=np.int64),
                       np.zeros(tets.size - in_tets.size, dtype=np.int64)]
        return SeedReport("normals", tets, labels, n_conflicts=clash,
                          message=f"{in_tets.size} inside / {tets.size - in_tets.size} outside "
                                  f"tetrahedra from normal offsets; {clash} conflicting dropped")
    # persistence
    voids = rec.voids()
    chosen = [v for v in voids if v.persistence >= min_persistence]
    if not chosen:
        best = voids[0].persistence if voids else 1.0
        raise SeedError(
            f"no enclosed volume found: the most persistent void has persistence "
            f"{best:.3g} (< min_persistence={min_persistence:g}); the cloud is probably an "
            f"open surface — use the open patch (reconstruct_open / 'Lexicographic open "
            f"patch') or give inside seeds")
    inside_mask = np.zeros(inf + 1, dtype=bool)  # union minus the outside, without sorting
    for v in chosen:
        inside_mask[v.members()] = True
    inside_mask[out_tets] = False
    in_tets = np.flatnonzero(inside_mask)
    tets = np.concatenate([in_tets, out_tets])
    labels = np.r_[np.ones(in_tets.size, dtype=np.int64), np.zeros(out_tets.size, dtype=np.int64)]
    shown = ", ".join(f"{v.persistence:.3g}" for v in voids[:len(chosen) + 2])
    return SeedReport("persistence", tets, labels, voids=tuple(voids[:len(chosen) + 3]),
                      message=f"{len(chosen)} void(s) with persistence >= {min_persistence:g} "
                              f"used as inside seeds (top persistences: {shown})")


def _check_disjoint(tets, labels, inf):
    order = np.lexsort((labels, tets))
    t, l = tets[order], labels[order]
    clash = np.flatnonzero((t[1:] == t[:-1]) & (l[1:] != l[:-1]))
    if clash.size:
        where = "the outside (beyond the hull)" if t[clash[0]] == inf else \
            f"tetrahedron {int(t[clash[0]])}"
        raise SeedError(
            f"seeds with different labels ({int(l[clash[0]])} and {int(l[clash[0] + 1])}) "
            f"fall in the same place, {where}; move one of them")


@numba.njit(cache=True, nogil=True)
def _cut_faces_kernel(cut, edges, triangles, outward_of_first, labels, out):
    for i in range(cut.shape[0]):
        e = cut[i]
        # face out of the higher label (always a finite tetrahedron)
        first_out = labels[edges[e, 0]] > labels[edges[e, 1]]
        a, b, c = triangles[e, 0], triangles[e, 1], triangles[e, 2]
        if first_out != outward_of_first[e]:
            b, c = c, b
        out[i, 0], out[i, 1], out[i, 2] = a, b, c


def _oriented_cut(rec, partition):
    """The cut triangles in storage order, each facing out of its higher-labelled
    side, and their ranks in the triangle order.

    Faces are built walking the cut in storage order (sequential reads) from
    the kept per-triangle orientation.
    """
    dual = rec.dual
    cut = np.flatnonzero(partition.cut)
    faces = np.empty((cut.shape[0], 3), dtype=np.int64)
    _cut_faces_kernel(cut, dual.dual_edges, dual.triangles, rec.faces_outward,
                      partition.labels, faces)
    return faces, rec.order_rank[cut]


@numba.njit(cache=True, nogil=True)
def _to_input_rows(faces, ids, out):
    """``ids[faces]`` rotated so each row starts at its smallest entry (orientation kept)."""
    for i in range(faces.shape[0]):
        a, b, c = ids[faces[i, 0]], ids[faces[i, 1]], ids[faces[i, 2]]
        if b < a and b < c:
            a, b, c = b, c, a
        elif c < a and c < b:
            a, b, c = c, a, b
        out[i, 0], out[i, 1], out[i, 2] = a, b, c


def _in_triangle_order(faces, ranks):
    return faces[argsort_nonnegative(ranks.astype(np.float64))]  # ranks are exact


def _cut_faces(rec, partition):
    """The cut triangles in increasing order, each facing out of its higher-labelled side."""
    return _in_triangle_order(*_oriented_cut(rec, partition))


def _faces_and_topology(rec, partition, timings):
    """Output faces in triangle order, and their topology, side by side on two threads.

    The topology does not depend on the order of the faces, so it is computed
    from the storage-order faces while they are being sorted.
    """
    t0 = time.perf_counter()
    faces, ranks = _oriented_cut(rec, partition)

    def topology():
        t = time.perf_counter()
        topo = surface_topology(faces, rec.n_points)
        return topo, time.perf_counter() - t

    def output():  # in the input numbering, smallest vertex first as before
        out = np.empty_like(faces)
        _to_input_rows(_in_triangle_order(faces, ranks), rec.point_ids, out)
        return out

    if thread_count() < 2:
        out = output()
        timings["output"] = time.perf_counter() - t0
        topo, timings["topology"] = topology()
        return out, topo
    with ThreadPoolExecutor(1) as pool:
        beside = pool.submit(topology)
        out = output()
        timings["output"] = time.perf_counter() - t0
        topo, timings["topology"] = beside.result()  # re-raises its error here
    return out, topo


# stage names (timings keys) of what closed_from_reconstructor prefetches
_AHEAD = frozenset(("order", "forest", "orientation", "faces_outward", "order_rank"))


def closed_from_reconstructor(rec, inside=None, outside=None, *, normals=None, regions=None,
                              seeds="auto", min_persistence=2.0, make_manifold=False,
                              insert_skipped_points=False, min_point_share=0.5,
                              max_normal_seeds=4096):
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
    tt = rec.tetrahedralization
    dual = rec.dual
    # what the cut and the output need but the seeds (automatic voids: the
    # longest stage) do not, computed meanwhile on the other core
    ahead = rec.prefetch(["order"] + (["forest"] if rec.reuse else [])
                         + ["signs", "faces_outward", "order_rank"])  # see _AHEAD
    try:
        return _closed_after_dual(rec, tt, dual, inside, outside, normals, regions, seeds,
                                  min_persistence, make_manifold, insert_skipped_points,
                                  min_point_share, max_normal_seeds, t_call, t_start)
    finally:
        if ahead is not None:
            ahead.join()


def _closed_after_dual(rec, tt, dual, inside, outside, normals, regions, seeds, min_persistence,
                       make_manifold, insert_skipped_points, min_point_share, max_normal_seeds,
                       t_call, t_start):
    timings = {}
    t0 = time.perf_counter()
    before = dict(rec.timings)
    report = _resolve_seeds(rec, inside, outside, normals, regions, seeds, min_persistence,
                            max_normal_seeds)
    # stages first computed inside (locator, voids, ...) are reported on their
    # own; those of the prefetch thread ran beside, not inside
    nested = sum(v for k, v in rec.timings.items() if k not in before and k not in _AHEAD)
    timings["seeds"] = time.perf_counter() - t0 - nested
    order = rec.order
    t0 = time.perf_counter()
    if rec.reuse:  # later calls rerun the greedy pass on the kept forest only
        forest = rec.forest
        t0 = time.perf_counter()
        part = partition_on_forest(forest, report.tetrahedra, report.labels)
    else:
        part = lexicographic_partition(dual.n_dual_vertices, dual.dual_edges, order,
                                       report.tetrahedra, report.labels)
    timings["cut"] = time.perf_counter() - t0
    labels = part.labels
    repair = None
    if make_manifold:
        from ._manifold import make_manifold_labels
        t0 = time.perf_counter()
        labels, repair = make_manifold_labels(rec, labels)
        timings["repair"] = time.perf_counter() - t0
    insertion = None
    if insert_skipped_points:  # after the repair: its moves keep a 2-manifold one
        from ._interpolate import insert_skipped_points as insert
        t0 = time.perf_counter()
        # the labelling's seeds are guesses, not the user's: only the outside stays fixed
        fixed = report.tetrahedra if report.source != "labelling" else [rec.dual.infinite]
        labels, insertion = insert(rec, labels, np.asarray(fixed, dtype=np.int64))
        timings["insertion"] = time.perf_counter() - t0
    if labels is not part.labels:
        cut = labels[dual.dual_edges[:, 0]] != labels[dual.dual_edges[:, 1]]
        part = type(part)(labels, cut, int(np.count_nonzero(cut)))
    faces, topo = _faces_and_topology(rec, part, timings)
    # stages computed for this call (cached ones cost nothing now)
    stage = {k: v for k, v in rec.timings.items() if k not in t_start}
    stage.update(timings)
    used = int(np.count_nonzero(np.bincount(faces.ravel(), minlength=rec.n_points)))
    share = used / rec.n_points
    notes = []
    if share < min_point_share:
        msg = (f"only {used} of {rec.n_points} points ({100 * share:.1f}%) lie on the "
               f"reconstructed surface: the seeds probably do not match the object (an open "
               f"scan closed into a blob?); try the open patch or better inside seeds")
        warnings.warn(msg, LexfilterWarning, stacklevel=3)
        notes.append(msg)
    info = ReconstructionInfo(tt.backend, rec.n_points, int(tt.tetrahedra.shape[0]),
                              int(dual.triangles.shape[0]), rec.dropped_points, used, share, stage,
                              rec.centroid.copy(), repair, tuple(notes),
                              time.perf_counter() - t_call, insertion)
    return ClosedReconstruction(faces, labels[:dual.n_tets].copy(), report, topo, info)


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
        trusted; :mod:`lexfilter.reconstruction._autolabel`, issue 19).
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
