"""The co-tree filling on complexes that are not convex, given as tetrahedra.

- A thick bowl (a 3-ball) and a ring on its outer wall: the cone from the ring's
  centroid crosses the bowl's hollow, outside the complex, so the region the engine
  first fills in (cotree.cpp, boundary_chain) does not hold a filling and has to grow.
  Both engine routes give the matrix route's lex-minimal filling (Alg 4 + 3).
- The whole thick shell (a cavity, H2 != 0): the fillings of a ring differ by more
  than boundaries of tetrahedra. The dual-graph route (lexfilter.core.cotree_filling)
  takes the least of its solution plus the co-tree's 2-cycles and equals the matrix
  route for rings on the cavity's wall, whatever the triangles' numbering and also
  when nothing is peeled (before 88be845 its exact finish kept whichever solution
  the reduction met, which fails this test). The open patch's route, which searches
  the coset of one solution, refuses the shell instead (before b4ea84a it returned a
  larger, non-minimal patch).
- A hull edge on four hull faces: refused by name.
"""

import numpy as np
import pytest

from lexfilter import InvalidInputError, _engine
from lexfilter.core import cotree_filling, lexicographic_minimal_filling
from lexfilter.core._chains import facets
from lexfilter.geometry import triangle_order

from _clouds import fibonacci_sphere
from _open_reference import cycle_mod2, delaunay_edges, route

INNER, OUTER = 400, 800  # points on the spheres of radius 1 and 1.6


def _subcomplex(tets, nbrs, keep):
    """The kept tetrahedra, their neighbours renumbered (-1 across a dropped one)."""
    new = np.full(len(tets), -1, np.int64)
    new[keep] = np.arange(int(keep.sum()))
    kn = np.where(nbrs[keep] >= 0, new[np.maximum(nbrs[keep], 0)], -1)
    return tets[keep].astype(np.int32), kn.astype(np.int32)


@pytest.fixture(scope="module")
def shell():
    """Points, and the Delaunay tetrahedra between the two spheres (the hollow, whose
    tetrahedra have inner vertices only, dropped) with their neighbours; also whether
    each lies in the upper half (the bowl)."""
    p = np.vstack([fibonacci_sphere(INNER), 1.6 * fibonacci_sphere(OUTER)])
    tets, nbrs = _engine.delaunay_3d(p, threads=1)[:2]
    wall = ~(tets < INNER).all(axis=1)
    upper = p[tets].mean(axis=1)[:, 2] > 0.0
    return p, tets, nbrs, wall, upper


def _ring(p, kept_tets, theta=60, wall="outer"):
    """The 1-cycle along the outer (or inner) wall at theta degrees from the pole,
    routed through the complex's edges (SciPy's Dijkstra, tests/_open_reference.py)."""
    ids, radius = ((np.arange(INNER, INNER + OUTER), 1.6) if wall == "outer"
                   else (np.arange(INNER), 1.0))
    near = ids[np.abs(p[ids, 2] - radius * np.cos(np.radians(theta))) < 0.12]
    ring = near[np.argsort(np.arctan2(p[near, 1], p[near, 0]))][::2]
    loop = np.r_[ring, ring[0]]
    local = p - p.mean(axis=0)
    directed, _ = route(local, np.c_[loop[:-1], loop[1:]], delaunay_edges(kept_tets))
    return cycle_mod2(directed, len(p))


def test_bowl_filling_grows_past_the_hollow_and_equals_the_matrix_route(shell):
    p, tets, nbrs, wall, upper = shell
    kt, kn = _subcomplex(tets, nbrs, wall & upper)
    cycle = _ring(p, kt.astype(np.int64))
    local = p - p.mean(axis=0)
    tri = facets(kt)[0]
    order = triangle_order(local, tri)
    mask = lexicographic_minimal_filling(tri, order, cycle, method="reference")
    expected = tri[order[mask[order]]]  # in the triangle order
    assert len(expected) > 100

    r = _engine.reconstruct_open(p, boundary_edges=cycle, tetrahedra=kt, neighbors=kn)
    np.testing.assert_array_equal(np.sort(r["faces"], axis=1), expected)
    assert r["topology"]["boundary_loops"] == 1

    # the dual-graph route (lexfilter.core), on the same complex
    g_tri, dual_edges, _, n_tets = _engine.dual_graph(kt, kn)
    g_order = triangle_order(local, g_tri.astype(np.int64))
    chain = cotree_filling(int(n_tets) + 1, dual_edges, g_tri, g_order, cycle)
    np.testing.assert_array_equal(np.sort(g_tri[g_order[chain[g_order]]], axis=1), expected)


@pytest.mark.parametrize("theta", [30, 90, 150])
def test_shell_with_a_cavity_graph_route_equals_the_matrix_route(shell, theta):
    p, tets, nbrs, wall, _ = shell
    kt, kn = _subcomplex(tets, nbrs, wall)
    cycle = _ring(p, kt.astype(np.int64), theta, wall="inner")
    local = p - p.mean(axis=0)
    tri = facets(kt)[0]
    order = triangle_order(local, tri)
    mask = lexicographic_minimal_filling(tri, order, cycle, method="reference")
    expected = tri[order[mask[order]]]
    g_tri, dual_edges, _, n_tets = _engine.dual_graph(kt, kn)
    rng = np.random.default_rng(theta)
    for numbering in (np.arange(len(g_tri)), rng.permutation(len(g_tri))):
        t, d = g_tri[numbering], dual_edges[numbering]
        t_order = triangle_order(local, t.astype(np.int64))
        for peel in (None, 0):  # 0: the exact finish holds the whole co-tree
            chain, info = cotree_filling(int(n_tets) + 1, d, t, t_order, cycle,
                                         return_info=True, _max_peel_steps=peel)
            assert info.fallback  # the cavity's surface is never peeled
            np.testing.assert_array_equal(np.sort(t[t_order[chain[t_order]]], axis=1),
                                          expected)


def test_shell_with_a_cavity_is_refused_by_the_open_patch(shell):
    p, tets, nbrs, wall, _ = shell
    kt, kn = _subcomplex(tets, nbrs, wall)
    cycle = _ring(p, kt.astype(np.int64))
    with pytest.raises(InvalidInputError, match="2 separate closed surfaces"):
        _engine.reconstruct_open(p, boundary_edges=cycle, tetrahedra=kt, neighbors=kn)


def test_hull_edge_on_four_hull_faces_is_refused():
    # two tetrahedra that share only the edge (0, 1)
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, -1, 0], [1, 0, -1]],
                 dtype=float)
    tets = np.array([[0, 1, 2, 3], [0, 1, 4, 5]], dtype=np.int32)
    nbrs = np.full((2, 4), -1, dtype=np.int32)
    with pytest.raises(InvalidInputError, match=r"boundary edge \(0, 1\) lies on 4 boundary"):
        _engine.reconstruct_open(p, boundary_edges=np.array([[0, 2], [2, 3], [3, 0]]),
                                 tetrahedra=tets, neighbors=nbrs)
