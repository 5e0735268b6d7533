"""Automatic seeds: persistence of enclosed voids, and the void's tetrahedra."""

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from lexfilter import Reconstructor

from _clouds import sphere


def _component(n, edges, keep, seed):
    e = edges[keep]
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    _, lab = connected_components(g, directed=False)
    return set(np.flatnonzero(lab == lab[seed]).tolist())


@pytest.mark.parametrize("seed", range(3))
def test_void_members_are_the_component_before_it_fills(seed, backend):
    # two nested noisy spheres: two enclosed voids (the ball and the shell between)
    p = np.vstack([sphere(1500, radius=0.5, seed=seed), sphere(3000, radius=1.0, seed=seed + 9)])
    rec = Reconstructor(p, backend=backend)
    voids = rec.voids()
    assert voids[0].persistence >= 2 and voids[1].persistence >= 2 > voids[2].persistence
    d = rec.dual
    _, fv = rec.filtration_values
    for v in voids[:2]:
        got = set(v.members().tolist())
        assert v.tetrahedron in got
        # between the edges strictly above the death value and those at or above it
        inner = _component(d.n_dual_vertices, d.dual_edges, fv > v.death, v.tetrahedron)
        outer = _component(d.n_dual_vertices, d.dual_edges, fv >= v.death, v.tetrahedron)
        assert inner <= got <= outer
        assert d.infinite not in got


def test_every_standing_void_is_inside(backend):
    # both voids (the inner ball and the shell) stand out and are both seeded inside,
    # so the two-label cut is the outer sphere alone (nested surfaces need `regions`)
    p = np.vstack([sphere(1500, radius=0.5, seed=1), sphere(3000, radius=1.0, seed=2)])
    r = Reconstructor(p, backend=backend).closed()
    assert r.seeds.source == "persistence" and r.seeds.message.startswith("2 void(s)")
    assert r.topology.watertight and r.topology.components == 1 and r.topology.genus == 0
    assert r.faces.min() >= 1500 and r.info.points_used == 3000
