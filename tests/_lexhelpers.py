"""Shared helpers for test_lexmincut.py and test_cotree.py (not fixtures: plain functions).

- brute-force enumeration of lex-minimal separating edge sets on tiny graphs;
- cached random Delaunay complexes with their dual graph and triangle order;
- Z/2 boundaries of triangle sets and random cycles of the 1-skeleton.
"""

import functools

import numpy as np

from lexfilter.geometry import triangle_order
from lexfilter.geometry._delaunay import delaunay_3d
from lexfilter.geometry._dual import delaunay_dual_graph


# --------------------------------------------------------------- tiny graphs
def random_small_graph(seed, *, max_edges=14):
    """(n, edges, order) with 2..8 vertices, 1..max_edges edges, some parallel edges and loops."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 9))
    m = int(rng.integers(1, max_edges + 1))
    edges = rng.integers(0, n, size=(m, 2))
    if m >= 3 and rng.random() < 0.5:  # force a parallel edge
        edges[-1] = edges[0][::-1]
    order = rng.permutation(m)
    return n, edges.astype(np.int64), order.astype(np.int64), rng


def _reach_all_subsets(n, edges, order, seeds):
    """reach[S, v]: v reachable from `seeds` after removing the edge set S.

    S is an integer whose bit r stands for the edge of rank r (``order[r]``),
    so the integer order of S *is* the lexicographic order of the sets.
    """
    m = edges.shape[0]
    subsets = np.arange(2 ** m, dtype=np.int64)
    kept = ((subsets[:, None] >> np.arange(m)) & 1) == 0  # (2^m, m) by rank
    reach = np.zeros((2 ** m, n), dtype=bool)
    reach[:, np.asarray(seeds)] = True
    for _ in range(n):
        before = reach.copy()
        for r in range(m):
            u, v = edges[order[r]]
            k = kept[:, r]
            reach[:, v] |= reach[:, u] & k
            reach[:, u] |= reach[:, v] & k
        if np.array_equal(before, reach):
            break
    return reach


def brute_force_partition(n, edges, order, seeds, labels):
    """Lex-minimal edge set leaving no path between differently labelled seeds.

    Returns (cut mask over edges, labels per vertex with -1 for unreached).
    """
    seeds = np.asarray(seeds)
    labels = np.asarray(labels)
    valid = np.ones(2 ** edges.shape[0], dtype=bool)
    for lab in np.unique(labels):
        reach = _reach_all_subsets(n, edges, order, seeds[labels == lab])
        others = seeds[labels != lab]
        if others.size:
            valid &= ~reach[:, others].any(axis=1)
    best = int(np.flatnonzero(valid)[0])  # smallest integer = lex-minimal set
    cut = np.zeros(edges.shape[0], dtype=bool)
    for r in range(edges.shape[0]):
        if best >> r & 1:
            cut[order[r]] = True
    return cut, labels_after_cut(n, edges, cut, seeds, labels)


def labels_after_cut(n, edges, cut, seeds, labels):
    """Label of the component (in the graph minus `cut`) of every vertex, by BFS."""
    adj = [[] for _ in range(n)]
    for (u, v), c in zip(edges.tolist(), cut.tolist()):
        if not c:
            adj[u].append(v)
            adj[v].append(u)
    out = np.full(n, -1, dtype=np.int64)
    for s, lab in zip(np.asarray(seeds).tolist(), np.asarray(labels).tolist()):
        stack = [s]
        while stack:
            x = stack.pop()
            if out[x] == lab:
                continue
            assert out[x] == -1, "a path joins two labels: not a separating set"
            out[x] = lab
            stack.extend(adj[x])
    return out


# ---------------------------------------------------------- Delaunay clouds
@functools.lru_cache(maxsize=None)
def delaunay_cloud(n_points, seed, kind="cube"):
    """(points, tets, dual, order) for a random cloud; cached, treat as read-only."""
    rng = np.random.default_rng(seed)
    if kind == "cube":
        pts = rng.random((n_points, 3))
    else:
        pts = rng.normal(size=(n_points, 3))
        pts /= np.linalg.norm(pts, axis=1)[:, None]
        pts *= 1 + 0.05 * rng.normal(size=(n_points, 1))
    tz = delaunay_3d(pts, backend="qhull")
    dual = delaunay_dual_graph(tz.tetrahedra, tz.neighbors)
    order = triangle_order(pts, dual.triangles)
    for a in (pts, tz.tetrahedra, dual.triangles, dual.dual_edges, order):
        a.setflags(write=False)
    return pts, tz.tetrahedra, dual, order


def triangle_edges(triangles):
    """(3f, 2) sorted vertex pairs of the triangles' edges (with repetitions)."""
    t = np.sort(np.asarray(triangles), axis=1)
    return np.concatenate([t[:, [0, 1]], t[:, [0, 2]], t[:, [1, 2]]])


def boundary_edges(triangles):
    """Z/2 boundary of a set of triangles: (r, 2) sorted pairs, rows sorted."""
    e = triangle_edges(triangles)
    if e.shape[0] == 0:
        return np.zeros((0, 2), dtype=np.int64)
    u, c = np.unique(e, axis=0, return_counts=True)
    return u[c % 2 == 1]


def same_edge_set(a, b):
    a = np.unique(np.sort(np.asarray(a).reshape(-1, 2), axis=1), axis=0)
    b = np.unique(np.sort(np.asarray(b).reshape(-1, 2), axis=1), axis=0)
    return a.shape == b.shape and np.array_equal(a, b)


def random_loop(triangles, rng):
    """A simple closed edge loop of the 1-skeleton: a BFS tree plus one non-tree edge."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_order

    edges = np.unique(triangle_edges(triangles), axis=0)
    nv = int(edges.max()) + 1
    g = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(nv, nv))
    root = int(rng.choice(np.unique(edges)))
    _, pred = breadth_first_order(g, root, directed=False)
    tree = {(min(v, int(p)), max(v, int(p))) for v, p in enumerate(pred) if p >= 0}
    non_tree = [tuple(e) for e in edges.tolist() if tuple(e) not in tree]
    a, b = non_tree[int(rng.integers(len(non_tree)))]

    def path_to_root(v):
        out = []
        while pred[v] >= 0:
            out.append((min(v, int(pred[v])), max(v, int(pred[v]))))
            v = int(pred[v])
        return out

    loop = set(path_to_root(a)) ^ set(path_to_root(b)) ^ {(a, b)}
    return np.array(sorted(loop), dtype=np.int64)
