"""Plain NumPy references for the engine's geometry passes (the oracles of the tests).

Each evaluates the documented arithmetic, expression for expression, so the
engine must agree bit for bit:

- :func:`triangle_order` -- shared/DESIGN.md §1, key ``(R_B asc, R_C desc,
  sorted vertex triple asc)``, exact ties by index;
- :func:`dual_graph` -- the layout of :func:`lexfilter.geometry._dual.delaunay_dual_graph`,
  the opposite vertex found where the neighbour lists the tetrahedron back.
"""

import numpy as np


def _sqdist(p, i, j):
    """|p_i - p_j|^2 summed coordinate by coordinate, from 0.0 (i < j)."""
    s = np.zeros(i.shape[0])
    for k in range(p.shape[1]):
        d = p[i, k] - p[j, k]
        s = s + d * d
    return s


def triangle_radii(points, triangles):
    """(R_B, R_C) of each triangle: R_C = inf when flat; R_B = half the longest
    edge for a right, obtuse or flat triangle, else R_C."""
    p = np.asarray(points, dtype=np.float64)
    t = np.sort(np.asarray(triangles, dtype=np.int64), axis=1)
    a, b, c = t[:, 0], t[:, 1], t[:, 2]
    eab, eac, ebc = _sqdist(p, a, b), _sqdist(p, a, c), _sqdist(p, b, c)
    uv = np.zeros(t.shape[0])
    for k in range(p.shape[1]):
        uv = uv + (p[b, k] - p[a, k]) * (p[c, k] - p[a, k])
    cross2 = eab * eac - uv * uv
    longest = np.maximum(np.maximum(eab, eac), ebc)
    with np.errstate(divide="ignore", invalid="ignore"):
        r_c = np.where(cross2 > 0.0, np.sqrt(eab * eac * ebc / cross2) * 0.5, np.inf)
    on_edge = (2.0 * longest >= eab + eac + ebc) | ~np.isfinite(r_c)
    r_b = np.where(on_edge, np.sqrt(longest) * 0.5, r_c)
    return r_b, r_c


def triangle_order(points, triangles):
    """Indices of `triangles` from the smallest to the largest in the §1 order."""
    r_b, r_c = triangle_radii(points, triangles)
    t = np.sort(np.asarray(triangles, dtype=np.int64), axis=1)
    return np.lexsort((t[:, 2], t[:, 1], t[:, 0], -r_c, r_b))


def dual_graph(tetrahedra, neighbors):
    """(triangles, dual_edges, opposite, n_tets) of a tetrahedralisation plus infinity:
    face k of tetrahedron i is listed, in (i, k) order, when its neighbour j is
    -1 (then the edge goes to n_tets) or larger than i."""
    tets = np.asarray(tetrahedra, dtype=np.int64)
    nbrs = np.asarray(neighbors, dtype=np.int64)
    t = tets.shape[0]
    i, k = np.nonzero((nbrs < 0) | (nbrs > np.arange(t)[:, None]))
    j = nbrs[i, k]
    rest = (k[:, None] + np.arange(1, 4)) % 4
    tri = np.sort(tets[i[:, None], rest], axis=1)
    hull = j < 0
    edges = np.stack([i, np.where(hull, t, j)], axis=1)
    back = np.argmax(nbrs[np.where(hull, 0, j)] == i[:, None], axis=1)
    opp = np.stack([tets[i, k], np.where(hull, -1, tets[np.where(hull, 0, j), back])], axis=1)
    return tri, edges, opp, t
