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
from lexfilter.reconstruction._manifold import make_manifold_chain, make_manifold_labels

from _clouds import hemisphere_with_clutter, sphere, torus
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
    parent = {}  # (vertex, face) -> its parent in the vertex's fans

    def find(x):
        while parent.setdefault(x, x) != x:
            x = parent[x]
        return x

    for (a, b), fs in on_edge.items():
        if len(fs) == 2:
            for v in (a, b):
                parent[find((v, fs[0]))] = find((v, fs[1]))
    fans = defaultdict(set)
    for i, f in enumerate(faces):
        for v in f:
            fans[v].add(find((v, i)))
    return nm, sorted(v for v, roots in fans.items() if len(roots) > 1 and v not in on_nm)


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


@pytest.mark.parametrize("seed", range(6))
def test_cleanups_keep_a_manifold_result(seed):
    """Issue 19: the clean-ups never change the genus of a result that is already right.

    Where the optimum is a 2-manifold, make_manifold changes nothing and the
    insertion's 1-3 moves add one vertex, three edges and two faces each:
    every other measure, genus included, stays.
    """
    p = torus(3000, sigma=0.002, seed=seed) if seed % 2 else sphere(3000, sigma=0.002, seed=seed)
    seeds = dict(inside=[[1.0, 0, 0], [-1.0, 0, 0]], outside=[[0.0, 0, 0]]) if seed % 2 else {}
    plain = reconstruct_closed(p, backend="cgal", **seeds)
    assert plain.topology.manifold and plain.topology.genus == seed % 2
    full = reconstruct_closed(p, backend="cgal", make_manifold=True, insert_skipped_points=True,
                              **seeds)
    assert full.info.repair["tetrahedra_relabelled"] == 0
    k = full.info.insertion["points_inserted"]
    a, b = plain.topology.as_dict(), full.topology.as_dict()
    assert (b.pop("n_vertices"), b.pop("n_edges"), b.pop("n_faces")) == (
        a.pop("n_vertices") + k, a.pop("n_edges") + 3 * k, a.pop("n_faces") + 2 * k)
    assert a == b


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


@pytest.mark.parametrize("seed", range(6))
def test_make_manifold_chain_equals_reference(backend, seed, monkeypatch):
    """On the patches reconstruct_open hands to the repair (caught on their way in)."""
    from lexfilter import reconstruct_open
    from lexfilter.reconstruction import _manifold

    n = [12000, 20000][seed % 2]
    p, rim_n, _ = hemisphere_with_clutter(n, rim_n=[48, 96][seed % 2], seed=seed,
                                          sigma=[0.002, 0.005, 0.01][seed % 3])
    seen = []

    def catch(rec, mask, **kw):
        out = make_manifold_chain(rec, mask, **kw)
        seen.append((rec, mask.copy(), out))
        return out

    monkeypatch.setattr(_manifold, "make_manifold_chain", catch)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LexfilterWarning)
        reconstruct_open(p, np.r_[np.arange(rim_n), 0], backend=backend, make_manifold=True)
    (rec, mask, (got, report)), = seen
    ref, ref_report = reference_make_manifold_chain(rec, mask)
    np.testing.assert_array_equal(got, ref)
    assert got.dtype == np.bool_ and report == ref_report
    if seed in (1, 2, 5):  # these pinch (7, 13 and 23 edges with CGAL): wedges are toggled
        assert report["nonmanifold_edges_before"] > 0


# ---------------------------------------------------------------- reference of the open repair
def _ref_counts(faces):
    """(non-manifold edges, pinched vertices, Euler characteristic) on vertex sets."""
    nm, pinched = reference_pinches(faces)
    edges = {tuple(sorted(e)) for f in faces.tolist() for e in ((f[0], f[1]), (f[1], f[2]),
                                                                 (f[0], f[2]))}
    return len(nm), len(pinched), len(set(faces.ravel().tolist())) - len(edges) + len(faces)


def _ref_tet_face_triangles(dual, tets):
    """(t, 4) index of the dual triangle opposite each vertex of each tetrahedron."""
    tf = np.full(tets.shape, -1, dtype=np.int64)
    e = np.arange(dual.triangles.shape[0])
    for side in (0, 1):
        tet = dual.dual_edges[:, side]
        fin = tet < dual.n_tets
        k = np.argmax(tets[tet[fin]] == dual.opposite[fin, side][:, None], axis=1)
        tf[tet[fin], k] = e[fin]
    return tf


def _ref_ring(tets, nbrs, tf, start, a, b):
    """Tetrahedra around edge (a, b) in cyclic order, with the triangles between them.

    Returns ``(ring, faces, closed)``. Closed ring (interior edge): ``faces[i]``
    lies between ``ring[i - 1]`` and ``ring[i]``, so tetrahedron ``ring[i]``
    is between ``faces[i]`` and ``faces[(i + 1) % m]``. Open ring (hull
    edge): ``len(faces) == m + 1``, ``faces[0]`` and ``faces[m]`` are the hull
    triangles at its ends and ``ring[i]`` is between ``faces[i]`` and
    ``faces[i + 1]``.
    """
    def sides(t):
        return [k for k in range(4) if tets[t, k] != a and tets[t, k] != b]

    def walk(k):
        seq, prev, cur = [], start, nbrs[start, k]
        while cur >= 0 and cur != start:
            seq.append(cur)
            ks = sides(cur)
            nxt = nbrs[cur, ks[0]] if nbrs[cur, ks[1]] == prev else nbrs[cur, ks[1]]
            prev, cur = cur, nxt
        return seq, cur == start

    def between(x, y):
        return tf[x, int(np.flatnonzero(nbrs[x] == y)[0])]

    def hull_face(t):
        return tf[t, [k for k in sides(t) if nbrs[t, k] < 0][0]]

    k0, k1 = sides(start)
    fwd, closed = walk(k0)
    if closed:
        ring = [start] + fwd
        return ring, [between(ring[i - 1], ring[i]) for i in range(len(ring))], True
    bwd, _ = walk(k1)
    ring = bwd[::-1] + [start] + fwd
    if len(ring) == 1:  # one tetrahedron on the hull edge: both its faces are hull faces
        return ring, [tf[start, k1], tf[start, k0]], False
    faces = [hull_face(ring[0])]
    faces += [between(ring[i - 1], ring[i]) for i in range(1, len(ring))]
    faces.append(hull_face(ring[-1]))
    return ring, faces, False


def _ref_local_ok(triangles, mask, flip, wedge_tets):
    """Would toggling `flip` keep the patch around the wedge free of new pinches and handles?

    Compares the topology of the patch triangles touching the wedge's vertices
    before and after: fewer non-manifold edges, no more pinched vertices, and
    an Euler characteristic that does not drop (a drop is a new handle).
    """
    verts = np.unique(wedge_tets)
    pool = np.union1d(np.flatnonzero(mask), flip)
    pool = pool[np.isin(triangles[pool], verts).any(axis=1)]
    after_mask = mask[pool].copy()
    after_mask[np.isin(pool, flip)] ^= True
    tb = _ref_counts(triangles[pool[mask[pool]]])
    ta = _ref_counts(triangles[pool[after_mask]])
    return ta[0] < tb[0] and ta[1] <= tb[1] and ta[2] >= tb[2]


def reference_make_manifold_chain(rec, mask, *, max_rounds=20):
    """_manifold.py's make_manifold_chain as it was in Python (pinches and counts on vertex sets).

    Remove non-manifold edges of an open patch without changing its boundary.

    Around an edge in 2k >= 4 patch triangles the patch cuts the ring of
    tetrahedra into wedges; adding the boundary of the smallest finite wedge
    (a set B of tetrahedra: Γ + ∂B has the same boundary as Γ) removes two of
    those triangles. Rounds repeat while it helps; the best state is kept.

    Returns
    -------
    mask : (f,) bool
        New mask over ``rec.dual.triangles``.
    report : dict
    """
    dual = rec.dual
    tt = rec.tetrahedralization
    tets, nbrs = tt.tetrahedra, tt.neighbors
    tf = _ref_tet_face_triangles(dual, tets)
    indptr, incident = rec.vertex_tetrahedra

    def around(v):
        return incident[indptr[v]:indptr[v + 1]]

    def nm_edges(m):
        return np.array(reference_pinches(dual.triangles[m])[0], dtype=np.int64).reshape(-1, 2)

    cur = mask.copy()
    edges = nm_edges(cur)
    before = int(edges.shape[0])
    best = (before, cur.copy())
    rounds = 0
    toggled_tets = 0
    while edges.shape[0] and rounds < max_rounds:
        rounds += 1
        for a, b in edges.tolist():
            ab = np.intersect1d(around(a), around(b), assume_unique=True)
            if ab.size == 0:
                continue
            start = min(ab, key=lambda t: tuple(sorted(tets[t])))
            ring, faces, closed = _ref_ring(tets, nbrs, tf, start, a, b)
            on = [i for i, f in enumerate(faces) if cur[f]]
            if len(on) < 3:
                continue  # already fixed by an earlier change this round
            m = len(ring)
            # wedge between consecutive patch triangles on[j] and on[j + 1]: the
            # tetrahedra ring[on[j]] .. ring[on[j + 1] - 1] (cyclically if closed);
            # on an open ring the part through the hull is not a finite wedge
            pairs = list(zip(on, on[1:] + ([on[0] + m] if closed else [])))
            wedges = [[ring[i % m] for i in range(s, e)] for s, e in pairs]
            wedges = [w for w in wedges if w]
            if not wedges:
                continue
            # smallest wedge first (ties by vertex tuples, so the choice does not depend
            # on how the backend numbered its tetrahedra); take the first whose toggle
            # leaves the neighbourhood without a new pinch or handle
            for w in sorted(wedges, key=lambda w: (len(w), min(tuple(sorted(tets[t])) for t in w))):
                ids = tf[np.asarray(w)].ravel()
                u, c = np.unique(ids, return_counts=True)
                flip = u[c % 2 == 1]
                if _ref_local_ok(dual.triangles, cur, flip, tets[np.asarray(w)]):
                    cur[flip] ^= True
                    toggled_tets += len(w)
                    break
        edges = nm_edges(cur)
        if edges.shape[0] < best[0]:
            best = (int(edges.shape[0]), cur.copy())
    return best[1], dict(rounds=rounds, tetrahedra_toggled=toggled_tets,
                         nonmanifold_edges_before=before, nonmanifold_edges_after=best[0])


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
