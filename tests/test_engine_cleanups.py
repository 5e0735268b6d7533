"""The clean-ups in the engine: make_manifold and insert_skipped_points.

``lexfilter.reconstruction._manifold.make_manifold_labels`` and
``_interpolate.insert_skipped_points`` run in C++ (engine/src/manifold.cpp,
interpolate.cpp). They are checked here against references spelled out on
vertex sets (no dual-graph layout, no compiled pass), and the engine's closed
pipeline with the clean-ups against the Python pipeline face for face.
"""

import warnings
from collections import defaultdict

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lexfilter import InvalidInputError, Reconstructor, reconstruct_closed
from lexfilter._errors import LexfilterWarning
from lexfilter.reconstruction._manifold import make_manifold_labels

from _clouds import sphere, torus
from test_engine_closed import CASES
from test_interpolate import reference_insertion

_engine = pytest.importorskip("lexfilter._engine")


# ---------------------------------------------------------------- references


def reference_pinches(faces):
    """Edges in three or more faces, and vertices whose faces form two fans or more.

    A fan: faces around the vertex joined across edges in exactly two faces.
    """
    faces = [tuple(int(v) for v in f) for f in faces]
    on_edge = defaultdict(list)
    for i, (a, b, c) in enumerate(faces):
        for e in ((a, b), (b, c), (a, c)):
            on_edge[tuple(sorted(e))].append(i)
    nm = sorted(e for e, fs in on_edge.items() if len(fs) >= 3)
    on_nm = {v for e in nm for v in e}
    around = defaultdict(set)
    for i, f in enumerate(faces):
        for v in f:
            around[v].add(i)
    pinched = []
    for v, fs in around.items():
        if v in on_nm:
            continue
        parent = {i: i for i in fs}

        def find(x):
            while parent[x] != x:
                x = parent[x]
            return x

        for e, ef in on_edge.items():
            if v in e and len(ef) == 2:
                parent[find(ef[0])] = find(ef[1])
        if len({find(i) for i in fs}) > 1:
            pinched.append(v)
    return nm, sorted(pinched)


def reference_make_manifold(rec, labels, max_rounds=50):
    """_manifold.py's rounds on vertex sets: flip the minority around every pinch."""
    tets = rec.tetrahedralization.tetrahedra
    star = defaultdict(set)
    for i, t in enumerate(tets):
        for v in t:
            star[int(v)].add(i)
    tri, de = rec.dual.triangles, rec.dual.dual_edges

    def pinches_of(lab):
        return reference_pinches(tri[lab[de[:, 0]] != lab[de[:, 1]]])

    lab = np.array(labels, dtype=np.int64)
    changed = set()

    def minority(ring):
        inside = [t for t in ring if lab[t] == 1]
        outside = [t for t in ring if lab[t] == 0]
        small = inside if len(inside) < len(outside) else outside
        return {t for t in small if t not in changed}

    edges, verts = pinches_of(lab)
    before = (len(edges), len(verts))
    best = (len(edges) + len(verts), lab.copy(), edges, verts)
    rounds = 0
    while (edges or verts) and rounds < max_rounds:
        rounds += 1
        flip = set()
        for a, b in edges:
            flip |= minority(star[a] & star[b])
        for v in verts:
            flip |= minority(star[v])
        if not flip:
            break
        flip = sorted(flip)
        lab[flip] = 1 - lab[flip]
        changed.update(flip)
        edges, verts = pinches_of(lab)
        if len(edges) + len(verts) < best[0]:
            best = (len(edges) + len(verts), lab.copy(), edges, verts)
    _, lab, edges, verts = best
    report = dict(rounds=rounds, tetrahedra_relabelled=int((lab[:-1] != labels[:-1]).sum()),
                  nonmanifold_edges_before=before[0], nonmanifold_vertices_before=before[1],
                  nonmanifold_edges_after=len(edges), nonmanifold_vertices_after=len(verts))
    return lab, report


def _optimum(points, backend="cgal", **seeds):
    rec = Reconstructor(points, backend=backend)
    r = rec.closed(**seeds)
    return rec, r, np.r_[r.tet_labels, 0]


# ---------------------------------------------------------------- make_manifold


def _check_make_manifold(points, backend="cgal", **seeds):
    rec, r, labels = _optimum(points, backend, **seeds)
    got, report = make_manifold_labels(rec, labels)
    ref, ref_report = reference_make_manifold(rec, labels)
    np.testing.assert_array_equal(got, ref)
    assert got.dtype == np.int64
    assert report == ref_report
    assert np.array_equal(labels, np.r_[r.tet_labels, 0])  # the input is not changed
    return report


@pytest.mark.parametrize("seed", range(12))
def test_make_manifold_equals_reference(backend, seed):
    p = sphere(800 + 150 * seed, sigma=[0.01, 0.02, 0.04][seed % 3], seed=seed)
    report = _check_make_manifold(p, backend)
    if seed in (5, 7, 8, 11):  # these pinch (with both backends): the rounds are exercised
        assert report["nonmanifold_edges_before"] + report["nonmanifold_vertices_before"] > 0


@pytest.mark.parametrize("seed", range(4))
def test_make_manifold_equals_reference_on_tori(seed):
    _check_make_manifold(torus(2500, sigma=0.01 * (seed + 1), seed=seed),
                         inside=[[1.0, 0, 0], [-1.0, 0, 0]], outside=[[0.0, 0, 0]])


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), sigma=st.sampled_from([0.005, 0.02, 0.05]),
       n=st.integers(300, 1200))
def test_make_manifold_equals_reference_on_random_clouds(seed, sigma, n):
    _check_make_manifold(sphere(n, sigma=sigma, seed=seed))


def test_make_manifold_rejects_k_labels():
    rec, _, labels = _optimum(sphere(500, seed=0))
    labels = labels.copy()
    labels[0] = 2
    with pytest.raises(InvalidInputError, match="two labels .inside/outside. only, not a k-label"):
        make_manifold_labels(rec, labels)
    labels[0] = 2**32 + 1  # would read as 1 once cast to int32
    with pytest.raises(InvalidInputError, match="not a k-label partition"):
        make_manifold_labels(rec, labels)


# ---------------------------------------------------------------- insert_skipped_points


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), sigma=st.sampled_from([0.01, 0.03]),
       n=st.integers(300, 900))
def test_insertion_equals_reference_on_random_clouds(seed, sigma, n):
    from lexfilter.reconstruction import insert_skipped_points

    rec, r, labels = _optimum(sphere(n, sigma=sigma, seed=seed))
    got, report = insert_skipped_points(rec, labels, r.seeds.tetrahedra)
    ref, inserted = reference_insertion(rec, labels, r.seeds.tetrahedra)
    np.testing.assert_array_equal(got, ref)
    assert report["points_inserted"] == inserted


def test_insertion_keeps_labels_beyond_int32():
    """Labels are only compared and copied: names that do not fit int32 come back as given."""
    from lexfilter.reconstruction import insert_skipped_points

    rec, r, labels = _optimum(sphere(800, sigma=0.03, seed=4))
    big = np.where(labels == 1, 2**40, -(2**35))
    got, report = insert_skipped_points(rec, big, r.seeds.tetrahedra)
    plain, plain_report = insert_skipped_points(rec, labels, r.seeds.tetrahedra)
    assert report == plain_report and report["points_inserted"] > 0
    np.testing.assert_array_equal(got, np.where(plain == 1, 2**40, -(2**35)))


# ---------------------------------------------------------------- the engine's closed pipeline

NOISY = [c for c in CASES if c[0].startswith(("sphere-", "torus-", "random-markers-",
                                              "duplicates-", "two-spheres-"))]


@pytest.mark.parametrize("make_manifold, insert", [(True, False), (False, True), (True, True)],
                         ids=["manifold", "insert", "both"])
@pytest.mark.parametrize("name, points, inside, outside", NOISY, ids=[c[0] for c in NOISY])
def test_engine_closed_cleanups_equal_python(name, points, inside, outside, make_manifold,
                                             insert):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LexfilterWarning)
        ref = reconstruct_closed(points, inside=inside, outside=outside, backend="cgal",
                                 make_manifold=make_manifold, insert_skipped_points=insert)
    got = _engine.reconstruct_closed(points, np.asarray(inside, dtype=float),
                                     None if outside is None else np.asarray(outside, float),
                                     make_manifold=make_manifold, insert_skipped_points=insert)
    np.testing.assert_array_equal(got["faces"].astype(np.int64), ref.faces)
    assert got["topology"] == ref.topology.as_dict()
    assert got["points_used"] == ref.info.points_used
    if make_manifold:
        assert got["repair"] == ref.info.repair
    if insert:
        assert got["insertion"] == ref.info.insertion
    assert ("repair" in got) == make_manifold and ("insertion" in got) == insert


def test_engine_closed_cleanups_do_something():
    """On a noisy sphere both clean-ups change the result (so the equality above means more)."""
    p = sphere(4000, sigma=0.02, seed=3)
    plain = _engine.reconstruct_closed(p, np.zeros(3))
    full = _engine.reconstruct_closed(p, np.zeros(3), make_manifold=True,
                                      insert_skipped_points=True)
    assert full["repair"]["tetrahedra_relabelled"] > 0
    assert full["insertion"]["points_inserted"] > 0
    assert full["points_used"] > plain["points_used"]
    t = full["topology"]
    assert t["watertight"] and t["manifold"] and t["genus"] == 0
    assert not plain["topology"]["manifold"]
    assert {"repair", "insertion"} <= set(full["timings"])
