"""Open patch: the lexicographically minimal surface spanning a given boundary.

Delaunay variant (default): the lex-min 2-chain Γ with ∂Γ = A in the
Delaunay complex, which is a triangulated 3-ball, so every 1-cycle bounds;
computed by co-tree filling (DESIGN §4 Fact 2) in O(F log F).
Čech variant (paper §6.2): triangles whose smallest enclosing ball has radius
at most `radius`, solved exactly by Alg 4 then Alg 3.

The pipeline runs in the C++ engine (engine/include/lexfilter/open.hpp:
boundary ordering and routing, filling, orientation, topology); this module
converts the arguments and wraps the result.
"""

import dataclasses
import time

import numpy as np

from .._errors import BoundaryError, InvalidInputError
from ..core._validation import as_flag, as_index_array, as_points
from ._closed import ReconstructionInfo
from ._topology import SurfaceTopology

__all__ = ["OpenReconstruction", "reconstruct_open", "order_boundary_vertices", "COMPLEXES"]

COMPLEXES = ("delaunay", "cech")


@dataclasses.dataclass(frozen=True)
class OpenReconstruction:
    """Result of :func:`reconstruct_open`.

    Attributes
    ----------
    faces : (m, 3) int64
        Triangles indexing the input points, oriented so that the patch's
        boundary runs in the direction of the given polyline(s).
    boundary_edges : (r, 2) int64
        The boundary cycle actually used (after routing), as directed edges.
    routed_segments : tuple of (int, int, tuple)
        Polyline segments ``(a, b)`` that were not edges of the complex, with
        the vertex path through its 1-skeleton that replaced each.
    topology : SurfaceTopology
    info : ReconstructionInfo
    complex : str
    """

    faces: np.ndarray
    boundary_edges: np.ndarray
    routed_segments: tuple
    topology: SurfaceTopology
    info: ReconstructionInfo
    complex: str

    def measures(self):
        """Flat dict of scalar measures (what the PyMeshLab filter returns); topology
        under PyMeshLab's names, see :meth:`SurfaceTopology.measures`."""
        from ._closed import stage_seconds

        d = self.topology.measures(self.info.n_points)
        d.update(points_used=self.info.points_used, point_share=self.info.point_share,
                 backend=self.info.backend, complex=self.complex,
                 boundary_cycle_edges=int(self.boundary_edges.shape[0]),
                 routed_segments=len(self.routed_segments),
                 total_seconds=float(self.info.seconds))
        d.update(stage_seconds(self.info.timings))
        return d


def order_boundary_vertices(points, vertices):
    """Order an unordered set of vertex indices into closed polylines.

    Each vertex is joined to its two nearest neighbours within the set, and
    only mutual choices are kept; the set is accepted when every vertex then
    has exactly two neighbours, i.e. the graph is a union of simple cycles.
    Anything else is ambiguous and refused: give an ordered polyline instead.

    Parameters
    ----------
    points : (n, 3) float64
    vertices : (k,) int64
        Indices into `points`, in any order (repeats count once).

    Returns
    -------
    list of (k_i,) int64
        Closed polylines, first vertex repeated at the end; each starts at
        its smallest vertex and goes on to the smaller of its neighbours.

    Raises
    ------
    BoundaryError
        Fewer than 3 vertices, or a vertex without exactly two mutual
        nearest neighbours in the set.

    Notes
    -----
    Runs in the engine (``lexfilter::order_boundary_vertices``, what the
    MeshLab plugin calls on a vertex selection).
    """
    from .. import _engine

    pts = as_points(points, "points", min_points=0)
    v = as_index_array(vertices, "boundary_vertices", upper=pts.shape[0])
    return [np.asarray(loop, dtype=np.int64) for loop in _engine.order_boundary_vertices(pts, v)]


def _boundary_arguments(n, boundary, boundary_vertices, boundary_edges):
    """The boundary as the engine takes it: (boundary, boundary_vertices, boundary_edges),
    one of them given, converted to int64 index arrays; the polylines' shape checks
    (closed, simple) are the engine's."""
    given = [x is not None for x in (boundary, boundary_vertices, boundary_edges)]
    if sum(given) != 1:
        raise InvalidInputError(
            "give exactly one of `boundary` (ordered closed polyline(s)), `boundary_vertices` "
            "(unordered set) or `boundary_edges` ((r, 2) edges)")
    if boundary_edges is not None:
        e = as_index_array(boundary_edges, "boundary_edges", ndim=2, width=2, upper=n,
                           allow_empty=False)
        return None, None, e
    if boundary_vertices is not None:
        v = as_index_array(boundary_vertices, "boundary_vertices", upper=n)
        if np.unique(v).size < 3:
            raise BoundaryError(f"the boundary needs at least 3 vertices, got {np.unique(v).size}")
        return None, v, None
    seq = boundary
    if isinstance(seq, (str, bytes, dict, set)) or not hasattr(seq, "__len__"):
        raise BoundaryError(
            f"`boundary` must be a closed polyline of point indices ([a, b, c, a]) or a "
            f"list of them, got {type(seq).__name__}")
    if isinstance(seq, np.ndarray):
        if seq.ndim == 1:
            seq = [seq]
        elif seq.ndim != 2:
            raise BoundaryError(
                f"`boundary` as an array must be one polyline (k,) or several (p, k), "
                f"got shape {seq.shape}")
    elif len(seq) and not hasattr(seq[0], "__len__"):  # one flat polyline
        seq = [seq]
    if len(seq) == 0:
        raise BoundaryError("`boundary` is empty: give a closed polyline [a, b, c, a]")
    return [as_index_array(line, f"boundary[{k}]", upper=n) for k, line in enumerate(seq)], \
        None, None


def _orient_patch(faces, directed_boundary, n):
    """Orient each face-connected component coherently, matching the boundary direction
    (the engine's ``orient_open_patch``; each row then starts at its smallest vertex)."""
    from .. import _engine

    faces = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
    if faces.shape[0] == 0:
        return faces
    db = np.ascontiguousarray(directed_boundary, dtype=np.int64).reshape(-1, 2)
    return _engine.orient_open_patch(faces.astype(np.int32), db, int(n)).astype(np.int64)


def _check_options(complex, radius, make_manifold):
    if not isinstance(complex, str) or complex not in COMPLEXES:
        raise InvalidInputError(f"`complex` must be one of {COMPLEXES}, got {complex!r}")
    make_manifold = as_flag(make_manifold, "make_manifold")
    if complex == "cech":
        ok = not isinstance(radius, (bool, np.bool_)) and isinstance(
            radius, (int, float, np.integer, np.floating)) and np.isfinite(radius) and radius > 0
        if not ok:
            raise InvalidInputError(f"`radius` must be a positive length for complex='cech', "
                                    f"got {radius!r}")
        radius = float(radius)
    else:
        radius = 0.0
    if make_manifold and complex != "delaunay":
        raise InvalidInputError("make_manifold is available with complex='delaunay' only")
    return radius, make_manifold


def _result(r, n, complex, backend, dropped, centroid, t_call, extra_timings=None,
            faces=None, repair=None):
    """OpenReconstruction from the engine's dict (faces replaced when given)."""
    if faces is None:
        faces = r["faces"].astype(np.int64)
        topo = SurfaceTopology(**r["topology"])
    else:
        from .. import _engine
        topo = SurfaceTopology(**_engine.surface_topology(faces.astype(np.int32)))
    timings = dict(extra_timings or {})
    timings.update(r["timings"])
    used = topo.n_vertices  # the points on a face (faces index the points)
    info = ReconstructionInfo(backend, n, int(r["n_tetrahedra"]), int(r["n_triangles"]),
                              dropped, used, used / n, timings, centroid, repair,
                              seconds=time.perf_counter() - t_call)
    routed = tuple((int(a), int(b), tuple(int(v) for v in path))
                   for a, b, path in r["routed_segments"])
    return OpenReconstruction(faces, r["boundary_edges"], routed, topo, info, complex)


def open_from_reconstructor(rec, boundary=None, *, boundary_vertices=None, boundary_edges=None,
                            complex="delaunay", radius=None, make_manifold=False):
    """:meth:`Reconstructor.open`: the engine's pipeline on the kept triangulation."""
    from .. import _engine

    radius, make_manifold = _check_options(complex, radius, make_manifold)
    t_call = time.perf_counter()
    t_before = dict(rec.timings)
    n = rec.n_points
    lines, vertices, edges = _boundary_arguments(n, boundary, boundary_vertices, boundary_edges)
    tt = rec.tetrahedralization
    # the engine works in the input numbering; the arrays and the triangle order
    # (face codes) are kept on the Reconstructor after the first Delaunay patch
    kept = rec._cache.get("open_complex")
    if kept is None:
        tets = rec.point_ids.astype(np.int32)[tt.tetrahedra]
        kept = (tets, np.ascontiguousarray(tt.neighbors, dtype=np.int32), None)
    tets, nbrs, order = kept
    delaunay = complex == "delaunay"
    r = _engine.reconstruct_open(rec.points, lines, vertices, edges, complex, radius, 0, tets,
                                 nbrs, make_manifold, rec.progress,
                                 order=order if delaunay else None,
                                 keep_order=delaunay and order is None)
    if delaunay and order is None:
        rec._cache["open_complex"] = (tets, nbrs, r["order"])
    stage = {k: v for k, v in rec.timings.items() if k not in t_before}
    faces = repair = None
    if make_manifold:
        from ._manifold import make_manifold_chain

        # the engine's dual graph lists the triangles as rec.dual does (tetrahedron by
        # tetrahedron, from the same tetrahedra and neighbours), so the chain is a mask
        # over rec.dual.triangles
        t0 = time.perf_counter()
        mask, repair = make_manifold_chain(rec, r["chain"].astype(bool))
        order = rec.order
        chosen = order[mask[order]]
        faces = np.sort(rec.point_ids[rec.dual.triangles[chosen]], axis=1)
        faces = _orient_patch(faces, r["boundary_edges"], n)
        stage["repair"] = time.perf_counter() - t0
    return _result(r, n, complex, tt.backend, rec.dropped_points, rec.centroid.copy(), t_call,
                   stage, faces, repair)


def reconstruct_open(points, boundary=None, *, boundary_vertices=None, boundary_edges=None,
                     region=None, complex="delaunay", radius=None, make_manifold=False,
                     backend="auto", progress=None):
    """Triangulated patch through the points, bounded exactly by a given cycle.

    Parameters
    ----------
    points : (n, 3) float64
    boundary : (k,) int64 or list of (k_i,) int64, optional
        Ordered closed polyline(s) of point indices, first vertex repeated
        at the end (``[a, b, c, a]``).
    boundary_vertices : (k,) int64, optional
        Unordered set of point indices, ordered into cycles by
        :func:`order_boundary_vertices` (refused when ambiguous).
    boundary_edges : (r, 2) int64, optional
        Boundary as edges (e.g. an edge layer); must form cycles.
    region : (n,) bool or (k,) int64, optional
        The patch region (e.g. a MeshLab vertex selection); instead of a
        boundary. Its outer ring (:func:`selected_region_ring`) is the
        boundary and the patch lives in the complex of the region's points
        only; faces still index `points` (``info`` counts the region's
        points).
    complex : {"delaunay", "cech"}
        ``"delaunay"``: co-tree filling in the Delaunay complex (always
        bounded). ``"cech"``: the paper's §6.2 variant, triangles of
        smallest-enclosing-ball radius at most `radius`, Alg 4 + Alg 3.
    radius : float, optional
        Čech radius (absolute length), required with ``complex="cech"``.
    make_manifold : bool
        Delaunay only: remove non-manifold edges of the optimum by adding
        boundaries of small tetrahedron wedges (the boundary is unchanged);
        reported in ``info.repair``. Off by default: the optimum as is.
    backend : {"auto", "cgal", "qhull"}
    progress : callable, optional
        ``progress(stage, seconds)`` before and after each stage (see
        :class:`~lexfilter.Reconstructor`).

    Returns
    -------
    OpenReconstruction

    Raises
    ------
    BoundaryError
        Polyline not closed, repeated vertex, fewer than 3 vertices,
        ambiguous vertex set.
    NotACycleError
        `boundary_edges` do not form cycles (a vertex of odd degree).
    NotABoundaryError
        Čech variant: the cycle does not bound at this radius.

    Notes
    -----
    Polyline segments that are not edges of the complex are replaced by the
    shortest path (Euclidean length) through its edges; they are listed in
    ``routed_segments``. The output is the unique lexicographically minimal
    2-chain with that boundary for the order ``(R_B asc, R_C desc, sorted
    vertex triple)``.

    References
    ----------
    D. Cohen-Steiner, A. Lieutier, J. Vuillamy, SoCG 2020, §6.2.
    """
    from ._reconstructor import Reconstructor

    if region is not None:
        if boundary is not None or boundary_vertices is not None or boundary_edges is not None:
            raise BoundaryError("give either `region` or a boundary, not both")
        return _open_on_region(points, region, complex=complex, radius=radius,
                               make_manifold=make_manifold, backend=backend, progress=progress)
    if backend not in ("auto", "cgal") or as_flag(make_manifold, "make_manifold"):
        # qhull's triangulation, or the clean-up (which needs the Reconstructor's stages)
        rec = Reconstructor(points, backend=backend, reuse=False, progress=progress)
        return rec.open(boundary, boundary_vertices=boundary_vertices,
                        boundary_edges=boundary_edges, complex=complex, radius=radius,
                        make_manifold=make_manifold)
    from .. import _engine
    from .._memory import check_memory

    pts = as_points(points, "points")
    radius, _ = _check_options(complex, radius, make_manifold)
    t_call = time.perf_counter()
    n = pts.shape[0]
    lines, vertices, edges = _boundary_arguments(n, boundary, boundary_vertices, boundary_edges)
    check_memory(n, backend)
    r = _engine.reconstruct_open(pts, lines, vertices, edges, complex, radius, 0, None, None,
                                 False, progress)
    # (the engine's centroid: that of pts.mean(axis=0), without another pass over the points)
    return _result(r, n, complex, "cgal", r["dropped_points"].astype(np.int64),
                   r["centroid"], t_call)


def _open_on_region(points, region, **kwargs):
    """The patch of a selected region, bounded by its outer ring, in its own complex."""
    from ._selection import region_indices, selected_region_ring

    pts = as_points(points)
    idx = region_indices(region, pts.shape[0], "region").astype(np.int64)
    ring = selected_region_ring(pts, idx)
    local = reconstruct_open(pts[idx], np.searchsorted(idx, ring), **kwargs)
    return dataclasses.replace(
        local, faces=idx[local.faces], boundary_edges=idx[local.boundary_edges],
        routed_segments=tuple((int(idx[a]), int(idx[b]), tuple(int(idx[v]) for v in path))
                              for a, b, path in local.routed_segments))
