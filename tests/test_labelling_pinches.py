"""The labelling's seeds around pinches of its cut (engine/src/closed.cpp,
drop_seeds_at_pinches; issue 19). Where the cut of ``seeds="auto"`` has an
edge in four or more faces or a pinched vertex, the seeds in the tetrahedra
around the pinch are dropped and the cut rerun, at most 8 rounds, while each
round at least halves the pinches. Checked here: the result is the
lexicographic optimum of the seeds it reports, and it stops only when no pinch
is left, when no seed is left around a pinch, after a round that did not
halve them, or after the 8 rounds."""

import re
import warnings

import numpy as np
import pytest

import lexfilter
from lexfilter.core import lexicographic_partition
from lexfilter.reconstruction._reconstructor import Reconstructor
from lexfilter.reconstruction._topology import pinches


def _noisy_torus(n, noise, seed):
    rng = np.random.default_rng(seed)
    u, v = rng.uniform(0, 2 * np.pi, size=(2, n))
    p = np.c_[(1 + 0.35 * np.cos(v)) * np.cos(u), (1 + 0.35 * np.cos(v)) * np.sin(u),
              0.35 * np.sin(v)]
    return p + rng.normal(scale=noise, size=p.shape)


def _two_spheres_touching(n, seed):
    """Two unit spheres 2.02 apart: the gap between them is thinner than the
    spacing, where a labelling tends to pinch."""
    rng = np.random.default_rng(seed)
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    p[: n // 2, 0] += 1.01
    p[n // 2:, 0] -= 1.01
    return p


CLOUDS = {
    "torus_noise1": lambda: _noisy_torus(4000, 0.01, 1),
    "torus_noise2": lambda: _noisy_torus(4000, 0.02, 2),
    "two_spheres": lambda: _two_spheres_touching(4000, 3),
}


def _run(points):
    rec = Reconstructor(points, backend="cgal", reuse=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = rec.closed()
    return rec, result


def _tets_around(tets, edges, vertices):
    has = lambda v: (tets == v).any(axis=1)  # noqa: E731
    near = np.zeros(len(tets), dtype=bool)
    for a, b in edges:
        near |= has(a) & has(b)
    for v in vertices:
        near |= has(v)
    return near


@pytest.mark.parametrize("name", sorted(CLOUDS))
def test_result_is_the_optimum_of_the_reported_seeds(name):
    rec, r = _run(CLOUDS[name]())
    assert r.seeds.source == "labelling"
    dual = rec.dual
    part = lexicographic_partition(dual.n_dual_vertices, dual.dual_edges, rec.order,
                                   r.seeds.tetrahedra, r.seeds.labels)
    np.testing.assert_array_equal(part.labels[:-1], r.tet_labels)


@pytest.mark.parametrize("name", sorted(CLOUDS))
def test_stops_only_without_seeds_at_its_pinches(name):
    rec, r = _run(CLOUDS[name]())
    # the input rows of the internal vertices the tetrahedra hold
    tets = rec.to_input(rec.tetrahedralization.tetrahedra)
    edges, vertices = pinches(r.faces)
    seeded = np.zeros(len(tets) + 1, dtype=bool)
    seeded[r.seeds.tetrahedra] = True
    around = _tets_around(tets, edges, vertices)
    rounds = re.search(r"left to it \(pinches (\d+(?: -> \d+)+)\)", r.seeds.message)
    counts = [int(c) for c in rounds.group(1).split(" -> ")] if rounds else []
    assert not counts or counts[-1] == len(edges) + len(vertices)
    if len(counts) == 9 or (len(counts) > 1 and 2 * counts[-1] > counts[-2]):
        return  # the cap, or a round that did not halve the pinches
    # no pinch left, or none of them has a seed around it
    assert not (around & seeded[:-1]).any(), r.seeds.message
    if rounds:  # seeds were dropped: the message says whether pinches remain
        remain = "remain (make_manifold repairs them)" in r.seeds.message
        assert remain == (len(edges) + len(vertices) > 0)


def test_some_cloud_here_pinches():
    """The clouds above exercise the rounds (else the tests above would only
    check the plain cut)."""
    messages = [_run(make())[1].seeds.message for make in CLOUDS.values()]
    assert any("around pinches of the cut" in m for m in messages), messages


def test_explicit_seeds_are_never_dropped():
    """The user's seeds are the user's: a pinch stays (make_manifold's job)."""
    points = CLOUDS["two_spheres"]()
    inside = np.array([[1.01, 0.0, 0.0], [-1.01, 0.0, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = lexfilter.reconstruct_closed(points, inside=inside)
    assert r.seeds.source == "explicit"
    assert "pinches" not in r.seeds.message
