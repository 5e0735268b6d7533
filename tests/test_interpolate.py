"""insert_skipped_points: the points the optimum passes by join the surface, topology unchanged."""

import numpy as np
import pytest

from lexfilter import InvalidInputError, Reconstructor, reconstruct_closed
from lexfilter.reconstruction import insert_skipped_points

from _clouds import sphere


def _full_labels(result):
    return np.r_[result.tet_labels, 0]  # the infinite vertex is outside


def reference_insertion(rec, labels, seeds):
    """The moves of the module docstring, spelled out on vertex sets.

    Tetrahedra and their faces come from the tetrahedra alone (no dual-graph
    layout); a point is skipped when no face through it separates two labels.
    """
    tets = [tuple(int(v) for v in t) for t in rec.tetrahedralization.tetrahedra]
    inf = len(tets)
    rank = {tuple(int(v) for v in tri): int(r)
            for tri, r in zip(rec.dual.triangles, rec.order_rank)}
    sides = {}  # sorted face -> the tetrahedra on it
    for i, t in enumerate(tets):
        for k in range(4):
            sides.setdefault(tuple(sorted(t[:k] + t[k + 1:])), []).append(i)
    across = {}
    for face, ts in sides.items():
        if len(ts) == 1:
            ts = ts + [inf]
        across[(ts[0], face)], across[(ts[1], face)] = ts[1], ts[0]
    star = {}
    for i, t in enumerate(tets):
        for v in t:
            star.setdefault(v, []).append(i)
    lab = list(int(x) for x in labels)
    fixed = set(int(s) for s in seeds)

    def skipped(p):
        for t in star.get(p, ()):
            for k in range(4):
                face = tuple(sorted(tets[t][:k] + tets[t][k + 1:]))
                if p in face and lab[across[(t, face)]] != lab[t]:
                    return False
        return p in star

    inserted = 0
    while True:
        moves = 0
        for row in range(rec.n_points):
            p = int(rec.to_internal(row))
            if not skipped(p):
                continue
            best = None
            for t in star[p]:
                opposite = tuple(sorted(v for v in tets[t] if v != p))
                other = across[(t, opposite)]
                if t in fixed or lab[other] == lab[t]:
                    continue
                new = [tuple(sorted(f + (p,))) for f in
                       ((opposite[0], opposite[1]), (opposite[0], opposite[2]),
                        (opposite[1], opposite[2]))]
                cost = tuple(sorted((rank[f] for f in new), reverse=True))
                if best is None or cost < best[0]:
                    best = (cost, t, other)
            if best is not None:
                lab[best[1]] = lab[best[2]]
                moves += 1
        inserted += moves
        if moves == 0:
            return np.array(lab, dtype=np.int64), inserted


@pytest.mark.parametrize("seed", range(3))
def test_kernel_equals_reference(backend, seed):
    p = sphere(1500, sigma=0.03, seed=seed)
    rec = Reconstructor(p, backend=backend)
    r = rec.closed()
    labels = _full_labels(r)
    fast, report = insert_skipped_points(rec, labels, r.seeds.tetrahedra)
    slow, inserted = reference_insertion(rec, labels, r.seeds.tetrahedra)
    assert report["points_inserted"] > 10  # the noise makes the optimum skip points
    assert report["points_inserted"] == inserted
    assert np.array_equal(fast, slow)
    assert np.array_equal(labels, _full_labels(r))  # the input is not changed


@pytest.mark.parametrize("make_manifold", [False, True])
def test_topology_kept_and_points_added(backend, make_manifold):
    p = sphere(4000, sigma=0.02, seed=3)
    plain = reconstruct_closed(p, backend=backend, make_manifold=make_manifold)
    full = reconstruct_closed(p, backend=backend, make_manifold=make_manifold,
                              insert_skipped_points=True)
    k = full.info.insertion["points_inserted"]
    assert k > 0 and full.info.insertion["points_skipped_before"] == (
        p.shape[0] - plain.info.points_used - plain.info.dropped_points.size)
    a, b = plain.topology.as_dict(), full.topology.as_dict()
    # one triangle becomes three through a new vertex: +1 vertex, +3 edges, +2 faces
    assert (b.pop("n_vertices"), b.pop("n_edges"), b.pop("n_faces")) == (
        a.pop("n_vertices") + k, a.pop("n_edges") + 3 * k, a.pop("n_faces") + 2 * k)
    assert a == b  # watertight, pinches, components, Euler characteristic, genus, orientation
    assert full.info.points_used == plain.info.points_used + k
    assert set(np.unique(plain.faces)) < set(np.unique(full.faces))
    assert full.measures()["points_inserted"] == k
    # every skipped point left has no move: reference on the final labels finds none
    rec = Reconstructor(p, backend=backend)
    _, more = reference_insertion(rec, _full_labels(full), full.seeds.tetrahedra)
    assert more == 0


def test_seeds_keep_their_labels(backend):
    p = sphere(3000, sigma=0.03, seed=5)
    r = reconstruct_closed(p, inside=[0, 0, 0], backend=backend, insert_skipped_points=True)
    lab = _full_labels(r)
    assert np.array_equal(lab[r.seeds.tetrahedra], r.seeds.labels)
    assert r.topology.watertight and r.info.insertion["points_inserted"] > 0


def test_seed_tetrahedra_are_never_moved(backend):
    p = sphere(1500, sigma=0.03, seed=7)
    rec = Reconstructor(p, backend=backend)
    r = rec.closed()
    labels = _full_labels(r)
    free, _ = insert_skipped_points(rec, labels, r.seeds.tetrahedra)
    moved = np.flatnonzero(free != labels)
    assert moved.size > 10
    seeds = np.r_[r.seeds.tetrahedra, moved[::2]]
    kept, report = insert_skipped_points(rec, labels, seeds)
    assert np.array_equal(kept[seeds], labels[seeds])
    assert np.array_equal(kept, reference_insertion(rec, labels, seeds)[0])


def test_peeling_from_the_hull(backend):
    """Surface = convex hull (every finite tetrahedron inside): hull vertices are on the
    surface through the infinite vertex, interior ones join it pass after pass."""
    from lexfilter.reconstruction import surface_topology

    rng = np.random.default_rng(4)
    p = rng.normal(size=(700, 3))
    rec = Reconstructor(p, backend=backend)
    labels = np.ones(rec.dual.n_dual_vertices, dtype=np.int64)
    labels[rec.dual.infinite] = 0
    fast, report = insert_skipped_points(rec, labels, [rec.dual.infinite])
    slow, inserted = reference_insertion(rec, labels, [rec.dual.infinite])
    assert np.array_equal(fast, slow) and report["points_inserted"] == inserted
    assert report["passes"] > 2 and inserted > 100
    cut = fast[rec.dual.dual_edges[:, 0]] != fast[rec.dual.dual_edges[:, 1]]
    t = surface_topology(rec.dual.triangles[cut].astype(np.int64))
    assert t.watertight and t.euler_characteristic == 2 and t.components == 1
    assert t.n_vertices == rec.n_points - report["points_left"]


def test_a_point_on_the_hull_is_on_the_surface(backend):
    """Bipyramid (two tetrahedra): apex d's only tetrahedron is inside, apex e's outside.
    d is on the surface through its hull faces and must not move (that would empty
    the surface); e is skipped and joins it: the surface becomes the hull."""
    ring = [[np.cos(a), np.sin(a), 0.0] for a in (0.1, 2.2, 4.3)]
    rec = Reconstructor(np.array(ring + [[0.0, 0.0, 2.0], [0.0, 0.0, -2.0]]), backend=backend)
    tets = rec.tetrahedralization.tetrahedra
    assert tets.shape[0] == 2
    labels = np.zeros(3, dtype=np.int64)
    labels[np.flatnonzero((tets == rec.to_internal(3)).any(axis=1))] = 1
    out, report = insert_skipped_points(rec, labels, [rec.dual.infinite])
    assert report["points_skipped_before"] == 1 and report["points_inserted"] == 1
    assert out.tolist() == [1, 1, 0]


def test_noisy_sphere_uses_every_point(fast_backend):
    """The #3 target on a smaller sphere of the same noise-to-spacing ratio."""
    p = sphere(20000, sigma=0.0063, seed=0)  # spacing ~ sqrt(4 pi / n): sigma / spacing as 200k at 0.2 %
    plain = reconstruct_closed(p, backend=fast_backend, make_manifold=True)
    r = reconstruct_closed(p, backend=fast_backend, make_manifold=True, insert_skipped_points=True)
    assert plain.info.point_share < 0.99
    assert r.info.point_share >= 0.999
    t = r.topology
    assert t.watertight and t.manifold and t.genus == 0 and t.boundary_edges == 0


def test_k_labels(backend):
    outer = sphere(3000, sigma=0.03, seed=1)
    inner = sphere(1500, sigma=0.03, seed=2, radius=0.4)
    p = np.r_[outer, inner]
    plain = reconstruct_closed(p, regions=[[[0.7, 0, 0]], [[0, 0, 0]]], backend=backend)
    full = reconstruct_closed(p, regions=[[[0.7, 0, 0]], [[0, 0, 0]]], backend=backend,
                              insert_skipped_points=True)
    k = full.info.insertion["points_inserted"]
    assert k > 0 and set(np.unique(full.tet_labels)) == {0, 1, 2}
    assert full.topology.n_faces == plain.topology.n_faces + 2 * k
    assert full.topology.euler_characteristic == plain.topology.euler_characteristic == 4


def test_default_is_the_optimum():
    p = sphere(2000, sigma=0.03, seed=0)
    r = reconstruct_closed(p)
    assert r.info.insertion is None and r.measures()["points_inserted"] == 0
    assert r.info.point_share < 1.0


@pytest.mark.parametrize("value", ["yes", None, 2])
def test_flag_checked(value):
    with pytest.raises(InvalidInputError, match="`insert_skipped_points` must be True or False"):
        reconstruct_closed(sphere(200), insert_skipped_points=value)
