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
    r = Reconstructor(p, backend=backend).closed(seeds="persistence")  # "auto" before issue 19
    assert r.seeds.source == "persistence" and r.seeds.message.startswith("2 void(s)")
    assert r.topology.watertight and r.topology.components == 1 and r.topology.genus == 0
    assert r.faces.min() >= 1500 and r.info.points_used == 3000


def _reference_deaths(edges, edge_values, tet_values, fatness):
    """The elder rule written out plainly: components as Python sets.

    Returns per death ``(dying birth tetrahedron, birth, death value, killing
    edge or -1, sorted members)``."""
    t = len(tet_values)
    birth = {v: (-np.inf if not np.isfinite(tet_values[v]) else tet_values[v]) for v in range(t)}
    birth[t] = np.inf
    fat = dict(enumerate(fatness))
    fat[t] = np.inf
    comp = {v: v for v in range(t + 1)}  # vertex -> component id (its birth tetrahedron)
    members = {v: [v] for v in range(t + 1)}
    steps = [(v, t, np.inf, -1) for v in range(t) if not np.isfinite(tet_values[v])]
    rank = sorted(range(len(edges)), key=lambda e: (edge_values[e], e), reverse=True)
    steps += [(edges[e][0], edges[e][1], edge_values[e], e) for e in rank]
    deaths = []
    for u, v, value, e in steps:
        a, b = comp[u], comp[v]
        if a == b:
            continue
        key = lambda c: (birth[c], fat[c], -c)  # the larger key is the elder
        old, young = (a, b) if key(a) > key(b) else (b, a)
        deaths.append((young, birth[young], value, e, sorted(members[young])))
        members[old] += members.pop(young)
        for x in members[old]:
            comp[x] = old
    return deaths


def _volumes(points, tets):
    u, v, w = (points[tets[:, k]] - points[tets[:, 0]] for k in (1, 2, 3))
    return np.abs(np.einsum("ij,ij->i", u, np.cross(v, w))) / 6.0


@pytest.mark.parametrize("seed", range(40))
def test_elder_rule_matches_a_plain_reference(seed):
    from lexfilter.reconstruction._autoseeds import _deaths

    rng = np.random.default_rng(seed)
    t = int(rng.integers(1, 40))
    m = int(rng.integers(0, 3 * t + 3))
    edges = np.sort(rng.integers(0, t + 1, size=(m, 2)), axis=1)  # loops and parallels too
    # few distinct values: ties in births, fatness and edge values
    tet_values = rng.integers(1, 6, t).astype(float)
    tet_values[rng.random(t) < 0.1] = np.inf
    # tetrahedra on a small integer lattice: exact volumes, many equal (flat ones too)
    points = rng.integers(0, 3, size=(12, 3)).astype(float)
    tets = rng.integers(0, 12, size=(t, 4))
    edge_values = rng.integers(0, 6, m).astype(float)
    edge_values[rng.random(m) < 0.05] = np.inf
    dt, db, dd, de = _deaths(edges, edge_values, tet_values, points, tets)
    ref = _reference_deaths(edges.tolist(), edge_values, tet_values, _volumes(points, tets))
    assert [(int(a), b, c, int(e)) for a, b, c, e in zip(dt, db, dd, de)] == \
        [r[:4] for r in ref]


def _grid(k, jitter, seed):
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(*[np.arange(k)] * 3, indexing="ij"), -1).reshape(-1, 3)
    g = g[np.linalg.norm(g - (k - 1) / 2, axis=1) > (k - 1) / 2 - 1.5].astype(float)  # a shell
    return g + jitter * rng.standard_normal(g.shape)


@pytest.mark.parametrize("cloud", ["nested spheres", "grid shell", "jittered grid shell"])
def test_void_members_match_the_plain_reference(cloud, backend):
    # every death's component, found by walking the tetrahedra, equals the
    # reference's member list; the grid shell ties births and triangle values
    from lexfilter.reconstruction._autoseeds import _VoidMembers, _deaths

    p = {"nested spheres": lambda: np.vstack([sphere(150, radius=0.5, seed=4),
                                              sphere(300, radius=1.0, seed=5)]),
         "grid shell": lambda: _grid(7, 0.0, 0),
         "jittered grid shell": lambda: _grid(7, 1e-3, 1)}[cloud]()
    rec = Reconstructor(p, backend=backend)
    tt, d = rec.tetrahedralization, rec.dual
    tv, fv = rec.filtration_values
    dt, db, dd, de = _deaths(d.dual_edges, fv, tv, rec.local_points, tt.tetrahedra)
    ref = _reference_deaths(d.dual_edges.tolist(), fv, tv, _volumes(rec.local_points,
                                                                    tt.tetrahedra))
    assert [(int(a), int(e)) for a, e in zip(dt, de)] == [(r[0], r[3]) for r in ref]
    members = _VoidMembers(tt.neighbors, fv)
    checked = 0
    for a, e, r in zip(dt, de, ref):
        if e >= 0:  # the flat tetrahedra joined to infinity up front have no void
            assert members(int(a), int(e)).tolist() == r[4]
            checked += 1
    assert checked >= d.n_tets // 2
