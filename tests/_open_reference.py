"""The open pipeline as it was in Python (before the engine), kept as the reference the
engine's reconstruct_open is tested against: the Čech complex by a KD-tree, boundary
routing by SciPy's Dijkstra on the whole 1-skeleton, the filling by the matrix route
(Alg 4 + 3, lexfilter.core) and the SciPy orientation of tests/test_open.py."""

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree


def cech_complex(points, radius):
    """Triangles (rows ascending) of smallest enclosing ball <= radius, and the pairs
    at distance <= 2 radius."""
    from lexfilter.geometry import triangle_radii

    tree = cKDTree(points)
    pairs = tree.query_pairs(2 * radius, output_type="ndarray").astype(np.int64)
    n = points.shape[0]
    if pairs.size == 0:
        return np.zeros((0, 3), dtype=np.int64), pairs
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


def delaunay_edges(tets):
    e = np.concatenate([tets[:, [i, j]] for i in range(4) for j in range(i + 1, 4)])
    return np.unique(np.sort(e, axis=1), axis=0)


def route(points, segs, edges):
    """Segments that are not `edges` replaced by shortest paths (Euclidean lengths),
    searched within 4x the segment; (directed edges, routed segments)."""
    n = points.shape[0]
    w = np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)
    g = coo_matrix((w, (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    g = g + g.T
    codes = set((edges[:, 0] * n + edges[:, 1]).tolist())
    out, routed = [], []
    for a, b in segs.tolist():
        if min(a, b) * n + max(a, b) in codes:
            out.append((a, b))
            continue
        reach = 4.0 * float(np.linalg.norm(points[a] - points[b]))
        dist, pred = dijkstra(g, indices=a, return_predecessors=True, limit=reach)
        if not np.isfinite(dist[b]):
            raise ValueError(f"no path for ({a}, {b})")
        path = [b]
        while path[-1] != a:
            path.append(int(pred[path[-1]]))
        path = path[::-1]
        routed.append((a, b, tuple(path)))
        out.extend(zip(path[:-1], path[1:]))
    return np.array(out, dtype=np.int64).reshape(-1, 2), tuple(routed)


def cycle_mod2(edges, n):
    code = np.minimum(edges[:, 0], edges[:, 1]) * n + np.maximum(edges[:, 0], edges[:, 1])
    uniq, cnt = np.unique(code, return_counts=True)
    odd = uniq[cnt % 2 == 1]
    return np.stack([odd // n, odd % n], axis=1)


def reference_open(points, loop, *, complex="delaunay", radius=None, backend="cgal"):
    """(faces oriented and in the triangle order, directed boundary, routed segments) of
    the open patch spanning the closed polyline `loop`, by the reference route."""
    from lexfilter import Reconstructor
    from lexfilter.core import lexicographic_minimal_filling
    from lexfilter.geometry import triangle_order

    from test_open import _reference_orient_patch

    rec = Reconstructor(points, backend=backend)
    local = points - points.mean(axis=0)
    if complex == "cech":
        tri, edges = cech_complex(local, radius)
    else:
        tets = rec.point_ids[rec.tetrahedralization.tetrahedra]
        edges = delaunay_edges(tets)
        tri = np.sort(rec.point_ids[rec.dual.triangles], axis=1)
    loop = np.asarray(loop)
    directed, routed = route(local, np.c_[loop[:-1], loop[1:]], edges)
    order = triangle_order(local, tri)
    mask = lexicographic_minimal_filling(tri, order, cycle_mod2(directed, len(points)))
    chosen = order[mask[order]]
    faces = _reference_orient_patch(tri[chosen], directed, len(points))
    return faces, directed, routed
