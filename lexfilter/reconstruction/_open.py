"""Open patch: the lexicographically minimal surface spanning a given boundary.

Delaunay variant (default): the lex-min 2-chain Γ with ∂Γ = A in the
Delaunay complex, which is a triangulated 3-ball, so every 1-cycle bounds;
computed by co-tree filling (DESIGN §4 Fact 2) in O(F log F).
Čech variant (paper §6.2): triangles whose smallest enclosing ball has radius
at most `radius`, solved exactly by Alg 4 then Alg 3.
"""

import dataclasses
import time

import numba
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from .._errors import BoundaryError, InvalidInputError, NotABoundaryError
from ..core._kernels import _sort_in_threads
from ..core._validation import as_flag, as_index_array, as_points
from ..geometry._orientation import smallest_first
from ._closed import ReconstructionInfo
from ._topology import SurfaceTopology, surface_topology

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

    Returns
    -------
    list of (k,) int64
        Closed polylines, first vertex repeated at the end.
    """
    v = np.unique(as_index_array(vertices, "boundary_vertices", upper=points.shape[0]))
    if v.size < 3:
        raise BoundaryError(f"the boundary needs at least 3 vertices, got {v.size}")
    _, nn = cKDTree(points[v]).query(points[v], k=3)
    a = np.repeat(np.arange(v.size), 2)
    b = nn[:, 1:].ravel()
    key = np.minimum(a, b) * v.size + np.maximum(a, b)
    uniq, cnt = np.unique(key, return_counts=True)
    mutual = uniq[cnt == 2]
    ea, eb = mutual // v.size, mutual % v.size
    deg = np.bincount(np.r_[ea, eb], minlength=v.size)
    bad = np.flatnonzero(deg != 2)
    if bad.size:
        raise BoundaryError(
            f"the {v.size} boundary vertices cannot be ordered into a cycle unambiguously: "
            f"vertex {int(v[bad[0]])} has {int(deg[bad[0]])} mutual nearest neighbours in the "
            f"set instead of 2; give the boundary in order instead: a PickPoints .pp file "
            f"(command line: --boundary FILE.pp), a polyline layer or file with edges, or "
            f"from Python an ordered list of vertex indices")
    adj = [[] for _ in range(v.size)]
    for x, y in zip(ea.tolist(), eb.tolist()):
        adj[x].append(y)
        adj[y].append(x)
    seen = np.zeros(v.size, dtype=bool)
    loops = []
    for s in range(v.size):
        if seen[s]:
            continue
        loop, prev, cur = [s], -1, s
        seen[s] = True
        while True:
            nxt = adj[cur][0] if adj[cur][0] != prev else adj[cur][1]
            if nxt == s:
                break
            loop.append(nxt)
            seen[nxt] = True
            prev, cur = cur, nxt
        loops.append(np.r_[v[loop], v[loop[0]]].astype(np.int64))
    return loops


def _polylines(points, boundary, boundary_vertices, boundary_edges):
    given = [x is not None for x in (boundary, boundary_vertices, boundary_edges)]
    if sum(given) != 1:
        raise InvalidInputError(
            "give exactly one of `boundary` (ordered closed polyline(s)), `boundary_vertices` "
            "(unordered set) or `boundary_edges` ((r, 2) edges)")
    n = points.shape[0]
    if boundary_edges is not None:
        e = as_index_array(boundary_edges, "boundary_edges", ndim=2, width=2, upper=n,
                           allow_empty=False)
        if np.any(e[:, 0] == e[:, 1]):
            raise BoundaryError("`boundary_edges` has an edge from a vertex to itself")
        return [e]
    if boundary_vertices is not None:
        lines = order_boundary_vertices(points, boundary_vertices)
    else:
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
        lines = []
        for k, line in enumerate(seq):
            arr = as_index_array(line, f"boundary[{k}]", upper=n)
            if arr.size < 4 or arr[0] != arr[-1]:
                if arr.size and arr[0] != arr[-1]:
                    raise BoundaryError(
                        f"boundary polyline {k} is not closed: it starts at {int(arr[0])} and "
                        f"ends at {int(arr[-1])}; repeat the first vertex at the end")
                raise BoundaryError(
                    f"boundary polyline {k} needs at least 3 distinct vertices, got "
                    f"{max(arr.size - 1, 0)}")
            body = arr[:-1]
            if np.unique(body).size != body.size:
                dup = np.flatnonzero(np.bincount(body) > 1)[0]  # the vertex id itself
                raise BoundaryError(
                    f"boundary polyline {k} visits vertex {int(dup)} twice; a boundary must be "
                    f"a simple closed polyline (split it into several)")
            lines.append(arr)
    return [np.stack([ln[:-1], ln[1:]], axis=1) for ln in lines]


def _edge_graph(points, edges, vertices=None):
    """Sparse symmetric graph of `edges` weighted by length, on `vertices` (local ids)."""
    if vertices is None:
        vertices = np.arange(points.shape[0])
        local = edges
    else:
        renumber = np.empty(points.shape[0], dtype=np.int64)
        renumber[vertices] = np.arange(vertices.size)
        local = renumber[edges]
    w = np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)
    k = vertices.size
    g = coo_matrix((w, (local[:, 0], local[:, 1])), shape=(k, k)).tocsr()
    return g + g.T


def _route(points, segs, is_edge, graph_near, path_bound=None, ids=None):
    """Replace segments that are not complex edges by shortest paths.

    ``ids`` maps the vertices to the input rows, for error messages.

    A detour longer than 4x the segment is not what the user drew, so the
    search is limited to that length. ``path_bound(a, b)``, if given, is the
    length of some path from a to b (inf if none known): the shortest one is
    no longer, so the search stops there too. A path of length L from a to b
    stays within L / 2 of the midpoint (|x - a| + |x - b| <= L), which bounds
    the subgraph searched (with a margin). The path found is the same either
    way: Dijkstra settles the vertices closer than the limit in the same order.
    """
    out, routed = [], []
    for a, b in segs.tolist():
        if is_edge(a, b):
            out.append((a, b))
            continue
        reach = 4.0 * float(np.linalg.norm(points[a] - points[b]))
        if path_bound is not None:
            reach = min(reach, path_bound(a, b) * (1.0 + 1e-9))  # rounding of the sum
        vertices, graph = graph_near(a, b, 0.625 * reach)
        ia, ib = np.searchsorted(vertices, [a, b])
        dist, pred = dijkstra(graph, indices=ia, return_predecessors=True, limit=reach)
        if not np.isfinite(dist[ib]):
            if ids is not None:
                a, b = int(ids[a]), int(ids[b])
            raise NotABoundaryError(
                f"boundary segment ({a}, {b}) is not an edge of the complex and no path through "
                f"its edges is shorter than 4x the segment; add intermediate boundary vertices "
                f"(or increase the radius)")
        path = [ib]
        while path[-1] != ia:
            path.append(int(pred[path[-1]]))
        path = [int(vertices[i]) for i in path[::-1]]
        routed.append((a, b, tuple(path)))
        out.extend(zip(path[:-1], path[1:]))
    return np.array(out, dtype=np.int64).reshape(-1, 2), tuple(routed)


@numba.njit(cache=True, nogil=True)
def _greedy_path_length(p, tets, indptr, incident, a, b):
    """Length of the greedy walk from a to b along Delaunay edges (always to the
    neighbour nearest b); inf if it gets stuck.

    Greedy routing towards a vertex never gets stuck in a Delaunay
    triangulation (some neighbour is always closer to the target), so this is
    a cheap upper bound of the shortest path; the check is kept for points
    that are not vertices (duplicates).
    """
    v = a
    length = 0.0
    dv = 0.0
    for k in range(p.shape[1]):
        dv += (p[v, k] - p[b, k]) ** 2
    while v != b:
        best, bd = v, dv
        for i in range(indptr[v], indptr[v + 1]):
            t = incident[i]
            for c in range(4):
                w = tets[t, c]
                d = 0.0
                for k in range(p.shape[1]):
                    d += (p[w, k] - p[b, k]) ** 2
                if d < bd:
                    best, bd = w, d
        if best == v:
            return np.inf
        step = 0.0
        for k in range(p.shape[1]):
            step += (p[v, k] - p[best, k]) ** 2
        length += np.sqrt(step)
        v, dv = best, bd
    return length


def _delaunay_edges_near(rec, pts):
    """`is_edge`, `graph_near` and `path_bound` for the Delaunay 1-skeleton, local
    and cached-structure based."""
    tets = rec.tetrahedralization.tetrahedra
    indptr, incident = rec.vertex_tetrahedra

    def is_edge(a, b):
        return bool(np.any(tets[incident[indptr[a]:indptr[a + 1]]] == b))

    n = pts.shape[0]

    def edges_of(t):
        e = np.concatenate([t[:, [0, 1]], t[:, [0, 2]], t[:, [0, 3]], t[:, [1, 2]],
                            t[:, [1, 3]], t[:, [2, 3]]])
        code = np.minimum(e[:, 0], e[:, 1]) * n + np.maximum(e[:, 0], e[:, 1])  # >= 0
        code = _sort_in_threads(code.view(np.uint64)).view(np.int64)
        code = code[np.r_[True, code[1:] != code[:-1]]]
        return np.stack([code // n, code % n], axis=1)

    def whole_graph():
        return np.arange(n), _edge_graph(pts, edges_of(tets))

    spent = [0.0]  # local graphs built so far in this call, in wholes

    def graph_near(a, b, radius):
        loc = rec.locator  # built only when a segment needs routing
        ball = loc.vertices[loc.tree.query_ball_point(0.5 * (pts[a] + pts[b]), radius)]
        # a local graph costs about its share of the whole one: build (once, kept)
        # the whole graph when the local ones of this call would add up to more
        spent[0] += ball.size / n
        if "edge_graph" in rec.timings or spent[0] > 1.0:
            return rec._stage("edge_graph", whole_graph, ("tetrahedralization",))
        # masks, not np.unique: sorted and linear; the tetrahedra at those
        # vertices come from the incidence lists (no pass over all of them)
        mask = np.zeros(n, dtype=bool)
        mask[ball] = True
        mask[[a, b]] = True
        near = np.flatnonzero(mask)
        start, count = indptr[near], indptr[near + 1] - indptr[near]
        at = np.repeat(start - np.cumsum(count) + count, count) + np.arange(count.sum())
        tmask = np.zeros(tets.shape[0], dtype=bool)
        tmask[incident[at]] = True
        e = edges_of(tets[tmask])
        mask[:] = False
        mask[e.ravel()] = True
        return np.flatnonzero(mask), _edge_graph(pts, e, np.flatnonzero(mask))

    def path_bound(a, b):
        return _greedy_path_length(pts, tets, indptr, incident, a, b)

    return is_edge, graph_near, path_bound


def _pair_edges(pts, pairs):
    """`is_edge` and `graph_near` for an explicit edge list (the Čech 1-skeleton)."""
    n = pts.shape[0]
    codes = np.unique(np.minimum(pairs[:, 0], pairs[:, 1]) * n + np.maximum(pairs[:, 0], pairs[:, 1]))
    graph = []

    def is_edge(a, b):
        c = min(a, b) * n + max(a, b)
        i = np.searchsorted(codes, c)
        return bool(i < codes.size and codes[i] == c)

    def graph_near(a, b, radius):
        if not graph:
            graph.append(_edge_graph(pts, np.stack([codes // n, codes % n], axis=1)))
        return np.arange(n), graph[0]

    return is_edge, graph_near


def _cycle_mod2(edges, n):
    """Undirected edges with odd multiplicity (the Z/2 chain of the polyline)."""
    code = np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1])
    uniq, cnt = np.unique(code, return_counts=True)
    odd = uniq[cnt % 2 == 1]
    return np.stack([odd // n, odd % n], axis=1)


@numba.njit(cache=True, nogil=True)
def _face_pairs(faces, n):
    """Pairs of faces across every edge in exactly two faces, in (min, max) edge order.

    Returns ``(fa, fb, same_dir)``: the faces listing the edge first and
    second (by directed-edge index ``3 * face + k``), and whether they run
    it the same way. Directed edges are bucketed by their smaller vertex
    (counting sort), then each bucket is ordered by the larger one.
    """
    f = faces.shape[0]
    m = 3 * f
    count = np.zeros(n + 1, dtype=np.int64)
    for d in range(m):
        i, k = d // 3, d % 3
        count[min(faces[i, k], faces[i, (k + 1) % 3]) + 1] += 1
    for v in range(n):
        count[v + 1] += count[v]
    fill = count[:-1].copy()
    bucket = np.empty(m, dtype=np.int64)
    other = np.empty(m, dtype=np.int64)
    for d in range(m):
        i, k = d // 3, d % 3
        a, b = faces[i, k], faces[i, (k + 1) % 3]
        lo, hi = min(a, b), max(a, b)
        j = fill[lo]
        # insertion by (larger vertex, d): buckets hold a few edges each
        while j > count[lo] and other[j - 1] > hi:
            bucket[j], other[j] = bucket[j - 1], other[j - 1]
            j -= 1
        bucket[j], other[j] = d, hi
        fill[lo] += 1
    fa = np.empty(m // 2, dtype=np.int64)
    fb = np.empty(m // 2, dtype=np.int64)
    same = np.empty(m // 2, dtype=np.bool_)
    p = 0
    s = 0
    while s < m:
        e = s + 1
        while e < m and other[e] == other[s] and _edge_low(faces, bucket[e]) == _edge_low(
                faces, bucket[s]):
            e += 1
        if e - s == 2:
            d0, d1 = bucket[s], bucket[s + 1]
            fa[p], fb[p] = d0 // 3, d1 // 3
            same[p] = faces[d0 // 3, d0 % 3] == faces[d1 // 3, d1 % 3]
            p += 1
        s = e
    return fa[:p], fb[:p], same[:p]


@numba.njit(cache=True, inline="always")
def _edge_low(faces, d):
    i, k = d // 3, d % 3
    return min(faces[i, k], faces[i, (k + 1) % 3])


@numba.njit(cache=True, nogil=True)
def _adjacency(fa, fb, same, f):
    """CSR face adjacency (both directions), each row sorted by neighbour; weight 2 = same way."""
    indptr = np.zeros(f + 1, dtype=np.int64)
    for p in range(fa.shape[0]):
        indptr[fa[p] + 1] += 1
        indptr[fb[p] + 1] += 1
    for i in range(f):
        indptr[i + 1] += indptr[i]
    fill = indptr[:-1].copy()
    nbr = np.empty(indptr[f], dtype=np.int64)
    w = np.empty(indptr[f], dtype=np.int8)
    for p in range(fa.shape[0]):
        for x, y in ((fa[p], fb[p]), (fb[p], fa[p])):
            j = fill[x]
            while j > indptr[x] and nbr[j - 1] > y:  # rows have at most 3 entries
                nbr[j], w[j] = nbr[j - 1], w[j - 1]
                j -= 1
            nbr[j], w[j] = y, 2 if same[p] else 1
            fill[x] += 1
    return indptr, nbr, w


@numba.njit(cache=True, nogil=True)
def _coherent_components(indptr, nbr, w, f):
    """Face components and flip bits making neighbours coherent, in one traversal.

    Across a weight-2 edge (both faces run it the same way) the flip bit
    changes. Returns ``(n_components, component, flip)``.
    """
    comp = np.full(f, -1, dtype=np.int64)
    flip = np.zeros(f, dtype=np.int8)
    stack = np.empty(f, dtype=np.int64)
    c = 0
    for seed in range(f):
        if comp[seed] >= 0:
            continue
        comp[seed] = c
        top = 0
        stack[0] = seed
        while top >= 0:
            x = stack[top]
            top -= 1
            for k in range(indptr[x], indptr[x + 1]):
                y = nbr[k]
                if comp[y] < 0:
                    comp[y] = c
                    flip[y] = flip[x] ^ (1 if w[k] == 2 else 0)
                    top += 1
                    stack[top] = y
        c += 1
    return c, comp, flip


@numba.njit(cache=True, nogil=True)
def _boundary_votes(out, comp, n_comp, bfrom, bto, n):
    """Per component: faces running a requested boundary edge forwards, and backwards."""
    on = np.zeros(n, dtype=np.bool_)
    for i in range(bfrom.shape[0]):
        on[bfrom[i]] = True
        on[bto[i]] = True
    # the few boundary edges as sorted codes, searched by bisection
    want = np.sort(bfrom * n + bto)
    rev = np.sort(bto * n + bfrom)
    agree = np.zeros(n_comp, dtype=np.int64)
    disagree = np.zeros(n_comp, dtype=np.int64)
    for k in range(3):
        for i in range(out.shape[0]):
            a, b = out[i, k], out[i, (k + 1) % 3]
            if not (on[a] and on[b]):
                continue
            code = a * n + b
            j = np.searchsorted(want, code)
            if j < want.shape[0] and want[j] == code:
                agree[comp[i]] += 1
            j = np.searchsorted(rev, code)
            if j < rev.shape[0] and rev[j] == code:
                disagree[comp[i]] += 1
    return agree, disagree


def _orient_patch(faces, directed_boundary, n):
    """Orient each face-connected component coherently, matching the boundary direction.

    Faces are joined across the edges they share with exactly one other face;
    a parity BFS makes each component coherent, then each component is
    flipped if more of its faces run the requested boundary backwards than
    forwards.
    """
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    f = faces.shape[0]
    if f == 0:
        return faces
    fa, fb, same = _face_pairs(faces, n)
    indptr, nbr, w = _adjacency(fa, fb, same, f)
    n_comp, comp, flip = _coherent_components(indptr, nbr, w, f)
    out = faces.copy()
    out[flip == 1] = out[flip == 1][:, ::-1]
    db = np.ascontiguousarray(directed_boundary, dtype=np.int64).reshape(-1, 2)
    agree, disagree = _boundary_votes(out, comp, n_comp, db[:, 0].copy(), db[:, 1].copy(), n)
    flipc = disagree > agree
    out[flipc[comp]] = out[flipc[comp]][:, ::-1]
    return smallest_first(out)


def _cech_complex(points, radius):
    from ..geometry._order import triangle_radii

    tree = cKDTree(points)
    pairs = tree.query_pairs(2 * radius, output_type="ndarray").astype(np.int64)
    if pairs.size == 0:
        raise NotABoundaryError(
            f"the Cech complex of radius {radius:.4g} has no edge; increase the radius")
    n = points.shape[0]
    # triangles: a < b < c with all three pairs present
    nbr = coo_matrix((np.ones(pairs.shape[0], dtype=bool), (pairs[:, 0], pairs[:, 1])),
                     shape=(n, n)).tocsr()
    tris = []
    for a in range(n):
        nb = nbr.indices[nbr.indptr[a]:nbr.indptr[a + 1]]
        if nb.size < 2:
            continue
        sub = nbr[nb][:, nb].tocoo()
        if sub.nnz:
            tris.append(np.stack([np.full(sub.nnz, a), nb[sub.row], nb[sub.col]], axis=1))
    tri = np.concatenate(tris) if tris else np.zeros((0, 3), dtype=np.int64)
    if tri.shape[0]:
        r_b, _ = triangle_radii(points, tri)
        tri = tri[r_b <= radius]
    return np.sort(tri, axis=1), pairs


def open_from_reconstructor(rec, boundary=None, *, boundary_vertices=None, boundary_edges=None,
                            complex="delaunay", radius=None, make_manifold=False):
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
    if make_manifold and complex != "delaunay":
        raise InvalidInputError("make_manifold is available with complex='delaunay' only")
    t_call = time.perf_counter()
    t_before = dict(rec.timings)
    timings = {}
    segs = np.concatenate(_polylines(rec.points, boundary, boundary_vertices, boundary_edges))
    if complex == "cech":  # in the input numbering throughout
        pts, ids = rec.local_points[rec.internal_ids], None
        t0 = time.perf_counter()
        tri, pairs = _cech_complex(pts, radius * rec.scale)  # in the scaled local units
        timings["cech_complex"] = time.perf_counter() - t0
    else:  # in the Reconstructor's numbering, mapped back at the end
        pts, ids = rec.local_points, rec.point_ids
        segs = rec.to_internal(segs)
        tri, pairs = rec.dual.triangles, None
    # the triangle order (the filling's) is computed on the other core while
    # the boundary is routed (incidence lists, KD-tree, shortest paths)
    ahead = rec.prefetch(["order"]) if complex == "delaunay" else None
    try:
        return _open_after_complex(rec, pts, ids, tri, segs, complex, radius, make_manifold,
                                   t_call, t_before, timings, pairs)
    finally:
        if ahead is not None:
            ahead.join()


def _open_after_complex(rec, pts, ids, tri, segs, complex, radius, make_manifold, t_call,
                        t_before, timings, edge_list):
    """The open patch in the numbering of `pts` (`ids` maps it to the input rows, or None)."""
    from ..core._cotree import cotree_filling

    repair = None
    n = rec.n_points
    t0 = time.perf_counter()
    before = dict(rec.timings)
    if complex == "cech":
        is_edge, graph_near = _pair_edges(pts, edge_list)
        path_bound = None
    else:
        is_edge, graph_near, path_bound = _delaunay_edges_near(rec, pts)
    directed, routed = _route(pts, segs, is_edge, graph_near, path_bound, ids)
    cycle = _cycle_mod2(directed, n)
    # stages computed inside (edge_graph, ...) count on their own; the
    # prefetched order ran beside, not inside
    nested = sum(v for k, v in rec.timings.items() if k not in before and k != "order")
    timings["boundary"] = time.perf_counter() - t0 - nested
    order = rec.order if complex == "delaunay" else None  # waits for the prefetch if needed
    t0 = time.perf_counter()
    if complex == "cech":
        from ..core._chains import lexicographic_minimal_filling
        from ..geometry._order import triangle_order

        if tri.shape[0] == 0:
            raise NotABoundaryError(f"the Cech complex of radius {radius:.4g} has no triangle; "
                                    f"increase the radius")
        order = triangle_order(pts, tri)
        try:
            mask = lexicographic_minimal_filling(tri, order, cycle)
        except NotABoundaryError as exc:
            raise NotABoundaryError(
                f"the boundary does not bound in the Cech complex of radius {radius:.4g}: "
                f"{exc}; increase the radius") from None
        chosen = np.flatnonzero(mask)
        chosen = chosen[np.argsort(np.argsort(order)[chosen])]
        timings["filling"] = time.perf_counter() - t0
    else:
        mask = cotree_filling(rec.dual.n_dual_vertices, rec.dual.dual_edges, tri, order, cycle)
        timings["filling"] = time.perf_counter() - t0
        if make_manifold:
            from ._manifold import make_manifold_chain
            t0 = time.perf_counter()
            mask, repair = make_manifold_chain(rec, mask)
            timings["repair"] = time.perf_counter() - t0
        chosen = order[mask[order]]
    t0 = time.perf_counter()
    faces = tri[chosen]
    if ids is not None:  # back to the input numbering, where the orientation is chosen
        faces = np.sort(ids[faces], axis=1)
        directed = ids[directed]
        routed = tuple((int(ids[a]), int(ids[b]), tuple(int(v) for v in ids[list(path)]))
                       for a, b, path in routed)
    faces = _orient_patch(faces, directed, n)
    timings["output"] = time.perf_counter() - t0
    topo = surface_topology(faces, n)
    stage = {k: v for k, v in rec.timings.items() if k not in t_before}
    stage.update(timings)
    used = int(np.count_nonzero(np.bincount(faces.ravel(), minlength=n)))
    tt = rec.tetrahedralization
    info = ReconstructionInfo(tt.backend, n, int(tt.tetrahedra.shape[0]), int(tri.shape[0]),
                              rec.dropped_points, used, used / n, stage, rec.centroid.copy(),
                              repair, seconds=time.perf_counter() - t_call)
    return OpenReconstruction(faces, directed, routed, topo, info, complex)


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
    rec = Reconstructor(points, backend=backend, reuse=False, progress=progress)
    return rec.open(boundary, boundary_vertices=boundary_vertices,
                    boundary_edges=boundary_edges, complex=complex, radius=radius,
                    make_manifold=make_manifold)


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
