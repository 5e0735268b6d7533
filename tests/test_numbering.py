"""The Reconstructor numbers the points along a space-filling curve internally;
what the user sees (order, faces, boundaries, dropped points) is in the input numbering."""

import numpy as np
import pytest

from lexfilter import LexfilterWarning, Reconstructor, reconstruct_closed, reconstruct_open
from lexfilter.geometry import simplex_order
from lexfilter.geometry import spatial_order
from lexfilter.geometry._orientation import smallest_first

from _clouds import sphere


def _grid(k):
    g = np.stack(np.meshgrid(*[np.arange(float(k))] * 3, indexing="ij"), -1).reshape(-1, 3)
    return g[np.random.default_rng(0).permutation(len(g))]  # rows shuffled: ids carry no order


@pytest.mark.parametrize("cloud", ["random", "grid"])
def test_order_is_the_documented_order_on_the_input_numbering(cloud, backend):
    # the grid ties R_B and R_C everywhere: the vertex tuples decide, in the input numbering
    p = sphere(3000, seed=5) if cloud == "random" else _grid(6)
    rec = Reconstructor(p, backend=backend)
    assert not np.array_equal(rec.point_ids, np.arange(len(p)))  # really renumbered
    local_in_input_order = rec.local_points[rec.internal_ids]
    triangles = np.sort(rec.to_input(rec.dual.triangles), axis=1)
    np.testing.assert_array_equal(rec.order, simplex_order(local_in_input_order, triangles))


def test_results_follow_the_input_rows(backend):
    # a shuffled cloud gives the same surfaces on the shuffled rows
    p = sphere(4000, sigma=0.002, seed=6)
    perm = np.random.default_rng(1).permutation(len(p))
    inverse = np.argsort(perm)
    a = reconstruct_closed(p, inside=[0, 0, 0], backend=backend)
    b = reconstruct_closed(p[perm], inside=[0, 0, 0], backend=backend)
    np.testing.assert_array_equal(smallest_first(perm[b.faces]), a.faces)
    ring = np.flatnonzero(np.abs(p[:, 2]) < 0.05)
    ring = ring[np.argsort(np.arctan2(p[ring, 1], p[ring, 0]))][::8]
    loop = np.r_[ring, ring[:1]]
    c = reconstruct_open(p, loop, backend=backend)
    d = reconstruct_open(p[perm], inverse[loop], backend=backend)
    np.testing.assert_array_equal(smallest_first(perm[d.faces]), c.faces)
    np.testing.assert_array_equal(perm[d.boundary_edges], c.boundary_edges)
    assert c.topology.boundary_loops == 1 and c.faces.max() < len(p)


def test_duplicates_are_represented_by_their_first_copy(backend):
    p = sphere(500, seed=2)
    q = np.vstack([p, p[[7, 300, 42]]])  # rows 500, 501, 502 repeat earlier rows
    rec = Reconstructor(q, backend=backend)
    with pytest.warns(LexfilterWarning, match="3 of 503 points"):
        np.testing.assert_array_equal(rec.dropped_points, [500, 501, 502])
    r = rec.closed(inside=[0, 0, 0])
    assert r.faces.max() < 500 and r.info.dropped_points.tolist() == [500, 501, 502]


def test_spatial_order_is_a_stable_permutation():
    rng = np.random.default_rng(3)
    p = rng.random((2000, 3))
    p[1000:1100] = p[5]  # many exact copies: kept in input order
    o = spatial_order(p)
    assert np.array_equal(np.sort(o), np.arange(len(p)))
    copies = o[np.isin(o, np.r_[5, np.arange(1000, 1100)])]
    assert np.all(np.diff(copies) > 0)
    # neighbours along the curve are close: far closer than random pairs
    step = np.linalg.norm(np.diff(p[o], axis=0), axis=1).mean()
    assert step < 0.25 * np.linalg.norm(np.diff(p, axis=0), axis=1).mean()
    assert spatial_order(np.zeros((0, 3))).size == 0
    assert np.array_equal(spatial_order(np.zeros((4, 3))), np.arange(4))  # one point, repeated
