"""Open patch with an imposed boundary: disks, caps, real scan, Cech variant, bad input."""

import functools
import os

import numpy as np
import pytest

from lexfilter import (BoundaryError, InvalidInputError, NotABoundaryError, NotACycleError,
                       Reconstructor, reconstruct_open)
from lexfilter.core import lexicographic_minimal_filling
from lexfilter.geometry import triangle_order

from _clouds import hemisphere_with_clutter, sample_vertices, sphere


def _boundary_edge_set(faces):
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    u, c = np.unique(e, axis=0, return_counts=True)
    return {tuple(x) for x in u[c % 2 == 1]}


def test_hemisphere_cap_is_a_disk_through_the_cap_points(fast_backend):
    p, rim_n, n_cap = hemisphere_with_clutter(50_000)
    loop = np.r_[np.arange(rim_n), 0]
    optimum = reconstruct_open(p, loop, backend=fast_backend)
    # the optimum pinches at a few edges (5 at this seed); the repair removes them
    # without touching the boundary
    assert 0 < optimum.topology.nonmanifold_edges <= 20
    r = reconstruct_open(p, loop, backend=fast_backend, make_manifold=True)
    assert r.info.repair["nonmanifold_edges_before"] == optimum.topology.nonmanifold_edges
    t = r.topology
    assert t.manifold and t.components == 1 and t.boundary_loops == 1
    assert t.euler_characteristic == 1
    want = {tuple(sorted((int(a), int(b)))) for a, b in zip(loop[:-1], loop[1:])}
    assert _boundary_edge_set(r.faces) == want
    assert r.routed_segments == ()
    cap_idx = np.arange(n_cap)
    used = np.isin(cap_idx, r.faces).mean()
    assert used >= 0.98
    assert not np.any(r.faces >= n_cap)  # no clutter vertex, so no face below the rim
    assert p[r.faces][:, :, 2].min() >= -0.01


def test_patch_follows_the_boundary_direction(backend):
    p, rim_n, _ = hemisphere_with_clutter(5000, rim_n=48, seed=1)
    loop = np.r_[np.arange(rim_n), 0]
    fwd = reconstruct_open(p, loop, backend=backend)
    back = reconstruct_open(p, loop[::-1], backend=backend)
    assert fwd.topology.oriented
    directed = {tuple(e) for f in fwd.faces for e in ((f[0], f[1]), (f[1], f[2]), (f[2], f[0]))}
    assert all((int(a), int(b)) in directed for a, b in zip(loop[:-1], loop[1:]))
    assert np.array_equal(np.sort(fwd.faces, axis=1), np.sort(back.faces, axis=1))
    assert np.array_equal(fwd.faces[:, ::-1], back.faces) or {
        tuple(np.roll(f, -np.argmin(f))) for f in back.faces} == {
        tuple(np.roll(f[::-1], -np.argmin(f[::-1]))) for f in fwd.faces}
    # the cap normal points up (counter-clockwise rim seen from above)
    n = np.cross(p[fwd.faces[:, 1]] - p[fwd.faces[:, 0]], p[fwd.faces[:, 2]] - p[fwd.faces[:, 0]])
    assert np.sum(n[:, 2]) > 0


def test_small_circle_on_a_closed_sphere_gives_the_small_cap(backend):
    # tiny noise: exactly cospherical input is qhull's worst case (97 s here at 20k points)
    p = sphere(20_000, sigma=1e-5, seed=3)
    rec = Reconstructor(p, backend=backend)
    # boundary: the vertices nearest to a circle of polar angle 25 degrees
    th = np.deg2rad(25)
    a = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    target = np.stack([np.sin(th) * np.cos(a), np.sin(th) * np.sin(a), np.full(40, np.cos(th))], 1)
    idx = np.argmin(np.linalg.norm(p[None] - target[:, None], axis=2), axis=1)
    r = rec.open(np.r_[idx, idx[0]])
    assert r.topology.boundary_loops == 1 and r.topology.euler_characteristic == 1
    centers = p[r.faces].mean(axis=1)
    assert centers[:, 2].min() > np.cos(th) - 0.05  # only the small cap, not the rest
    cap_points = np.flatnonzero(p[:, 2] > np.cos(th) + 0.02)
    assert np.isin(cap_points, r.faces).mean() > 0.99


def test_real_scan_face000_with_a_loop_near_its_outer_edge(fast_backend):
    """Loop: in 36 angular sectors around the centroid (in the scan's PCA plane), the
    vertex at the 85th radius percentile of each sector, in angular order."""
    p, _ = sample_vertices(os.path.join("rangemaps", "face000.ply"))
    c = p.mean(axis=0)
    _, _, vt = np.linalg.svd(p - c, full_matrices=False)
    uv = (p - c) @ vt[:2].T
    ang = np.arctan2(uv[:, 1], uv[:, 0])
    rad = np.linalg.norm(uv, axis=1)
    sector = ((ang + np.pi) / (2 * np.pi) * 36).astype(int) % 36
    loop = []
    for s in range(36):
        members = np.flatnonzero(sector == s)
        q = np.quantile(rad[members], 0.85)
        loop.append(members[np.argmin(np.abs(rad[members] - q))])
    loop = np.r_[loop, loop[0]]
    r = reconstruct_open(p, loop, backend=fast_backend)
    assert r.topology.boundary_loops == 1
    assert r.topology.manifold
    assert r.topology.euler_characteristic == 1
    assert len(r.routed_segments) > 0  # sector picks are not Delaunay neighbours
    assert r.faces.shape[0] > 0.5 * p.shape[0]


def test_delaunay_and_cech_agree_when_both_contain_the_answer(backend):
    p, rim_n, _ = hemisphere_with_clutter(3000, rim_n=96, seed=2, sigma=1e-5)
    loop = np.r_[np.arange(rim_n), 0]
    d = reconstruct_open(p, loop, backend=backend)
    # the smallest Cech radius whose complex holds the Delaunay answer
    from lexfilter.geometry import triangle_radii
    radius = 1.001 * triangle_radii(p, d.faces)[0].max()
    c = reconstruct_open(p, loop, complex="cech", radius=radius, backend=backend)
    assert {tuple(f) for f in np.sort(d.faces, axis=1)} == {tuple(f) for f in np.sort(c.faces, axis=1)}


def _cech_case(seed):
    p, rim_n, _ = hemisphere_with_clutter(300, rim_n=16, seed=seed, sigma=0.01)
    return p, np.r_[np.arange(rim_n), 0], 0.35


@functools.lru_cache(maxsize=None)
def _cech_reference_faces(seed):
    """Alg 4 + 3 (dense reduction, about 7 s a cloud): computed once for both backends."""
    from _open_reference import cech_complex
    p, loop, radius = _cech_case(seed)
    centred = p - p.mean(axis=0)
    tri, _ = cech_complex(centred, radius)
    cycle = np.stack([loop[:-1], loop[1:]], axis=1)
    ref = lexicographic_minimal_filling(tri, triangle_order(centred, tri), cycle,
                                        method="reference")
    return frozenset(tuple(f) for f in tri[ref])


@pytest.mark.parametrize("seed", range(5))
def test_cech_variant_equals_reference_alg43(seed, backend):
    p, loop, radius = _cech_case(seed)
    c = reconstruct_open(p, loop, complex="cech", radius=radius, backend=backend)
    assert _cech_reference_faces(seed) == {tuple(f) for f in np.sort(c.faces, axis=1)}


def test_unordered_vertex_set_is_ordered_into_the_rim(backend):
    p, rim_n, _ = hemisphere_with_clutter(3000, rim_n=40, seed=4)
    perm = np.random.default_rng(0).permutation(rim_n)
    a = reconstruct_open(p, boundary_vertices=perm, backend=backend)
    b = reconstruct_open(p, np.r_[np.arange(rim_n), 0], backend=backend)
    assert np.array_equal(np.sort(a.faces, axis=1), np.sort(b.faces, axis=1))


def test_segments_that_are_not_edges_are_routed_and_reported(backend):
    p, rim_n, _ = hemisphere_with_clutter(3000, rim_n=40, seed=5)
    coarse = np.r_[np.arange(0, rim_n, 4), 0]
    r = reconstruct_open(p, coarse, backend=backend)
    assert len(r.routed_segments) > 0
    for a, b, path in r.routed_segments:
        assert path[0] == a and path[-1] == b and len(path) > 2
    assert r.topology.boundary_loops == 1


@pytest.mark.parametrize("seed", range(4))
def test_routing_finds_the_shortest_paths_of_the_whole_skeleton(seed, backend):
    """The engine's routing (a Dijkstra stopped at the target) gives the paths of
    SciPy's Dijkstra on the whole Delaunay 1-skeleton, limited to 4x the segment."""
    from scipy.spatial import cKDTree

    from _open_reference import delaunay_edges, route

    rng = np.random.default_rng(seed)
    p = sphere(4000, seed=seed)
    rec = Reconstructor(p, backend=backend)
    # a closed polyline of far-apart vertices: most of its segments are no edges
    a = rng.choice(p.shape[0], 1)[0]
    k = rng.integers(10, 200, 6)
    _, nn = cKDTree(p).query(p[a], k=200)
    loop = np.r_[a, nn[np.sort(k)], a]
    loop = np.r_[loop[:-1][np.r_[True, np.diff(loop[:-1]) != 0]], a]
    r = rec.open(loop)
    tets = rec.point_ids[rec.tetrahedralization.tetrahedra]
    directed, routed = route(p - p.mean(axis=0), np.c_[loop[:-1], loop[1:]], delaunay_edges(tets))
    assert len(routed) >= 3
    np.testing.assert_array_equal(r.boundary_edges, directed)
    assert r.routed_segments == routed


# ----------------------------------------------------------------- bad input
@pytest.fixture(scope="module")
def small_cap():
    return hemisphere_with_clutter(1000, rim_n=24, seed=6)[0]


@pytest.mark.parametrize("boundary, err, match", [
    ([0, 1, 2, 3], BoundaryError, "not closed"),
    ([0, 1, 2, 1, 3, 0], BoundaryError, "visits vertex 1 twice"),
    ([0, 1, 0], BoundaryError, "at least 3 distinct vertices"),
    ([0, 1, 5000, 0], InvalidInputError, "out of range"),
    ([0, -1, 2, 0], InvalidInputError, "negative"),
])
def test_bad_polylines(small_cap, boundary, err, match, backend):
    with pytest.raises(err, match=match):
        reconstruct_open(small_cap, boundary, backend=backend)


def test_open_edges_are_not_a_cycle(small_cap, backend):
    with pytest.raises(NotACycleError, match="odd degree"):
        reconstruct_open(small_cap, boundary_edges=[[0, 1], [1, 2]], backend=backend)


def test_exactly_one_boundary_form(small_cap, backend):
    with pytest.raises(InvalidInputError, match="exactly one of"):
        reconstruct_open(small_cap, [0, 1, 2, 0], boundary_vertices=[0, 1, 2], backend=backend)


def test_ambiguous_vertex_set_is_refused(small_cap, backend):
    blob = np.argsort(np.linalg.norm(small_cap - small_cap[500], axis=1))[:30]
    with pytest.raises(BoundaryError, match="cannot be ordered into a cycle"):
        reconstruct_open(small_cap, boundary_vertices=blob, backend=backend)


def test_cech_radius_too_small(small_cap, backend):
    with pytest.raises(NotABoundaryError, match="increase the radius"):
        reconstruct_open(small_cap, np.r_[np.arange(24), 0], complex="cech", radius=0.01,
                         backend=backend)
    with pytest.raises(InvalidInputError, match="`radius` must be a positive length"):
        reconstruct_open(small_cap, np.r_[np.arange(24), 0], complex="cech", backend=backend)


# ------------------------------------------- patch orientation (compiled)
# the earlier SciPy implementation, kept as the reference
from scipy.sparse import coo_matrix  # noqa: E402
from scipy.sparse.csgraph import connected_components  # noqa: E402

from lexfilter.geometry._orientation import smallest_first  # noqa: E402
from lexfilter.reconstruction._open import _orient_patch  # noqa: E402


def _parity_bfs(indptr, indices, data, f):
    """Flip bits making neighbours coherent: across a weight-2 edge (same direction) flip."""
    flip = np.full(f, -1, dtype=np.int8)
    for seed in range(f):
        if flip[seed] >= 0:
            continue
        flip[seed] = 0
        stack = [seed]
        while stack:
            x = stack.pop()
            for k in range(indptr[x], indptr[x + 1]):
                y = indices[k]
                if flip[y] < 0:
                    flip[y] = flip[x] ^ (1 if data[k] == 2 else 0)
                    stack.append(y)
    return flip


def _reference_orient_patch(faces, directed_boundary, n):
    """Orient each face-connected component coherently, matching the boundary direction."""
    f = faces.shape[0]
    if f == 0:
        return faces
    und = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    face_of = np.tile(np.arange(f), 3)
    code = np.minimum(und[:, 0], und[:, 1]) * n + np.maximum(und[:, 0], und[:, 1])
    order = np.argsort(code, kind="stable")
    cs = code[order]
    # manifold interior edges: exactly two faces
    start = np.r_[True, cs[1:] != cs[:-1]]
    grp = np.cumsum(start) - 1
    cnt = np.bincount(grp)
    pair = np.flatnonzero(cnt[grp] == 2)
    first = pair[start[pair]]
    fa, fb = face_of[order][first], face_of[order][first + 1]
    same_dir = und[order][first, 0] == und[order][first + 1, 0]
    # BFS with parity: neighbours across an edge traversed the same way must flip
    adj = coo_matrix((np.r_[same_dir, same_dir].astype(np.int8) + 1,
                      (np.r_[fa, fb], np.r_[fb, fa])), shape=(f, f)).tocsr()
    ncomp, comp = connected_components(adj, directed=False)
    flip = _parity_bfs(adj.indptr, adj.indices, adj.data, f)
    out = faces.copy()
    out[flip == 1] = out[flip == 1][:, ::-1]
    # per component: agree with the requested boundary direction (majority)
    und = np.concatenate([out[:, [0, 1]], out[:, [1, 2]], out[:, [2, 0]]])
    dcode = und[:, 0] * n + und[:, 1]
    want = directed_boundary[:, 0] * n + directed_boundary[:, 1]
    rev = directed_boundary[:, 1] * n + directed_boundary[:, 0]
    agree = np.bincount(comp[face_of[np.isin(dcode, want)]], minlength=ncomp)
    disagree = np.bincount(comp[face_of[np.isin(dcode, rev)]], minlength=ncomp)
    flipc = disagree > agree
    out[flipc[comp]] = out[flipc[comp]][:, ::-1]
    return smallest_first(out)


def _random_patch(rng):
    """A piece of a triangulated grid (flipped faces, holes, fins on some edges), a 2-chain."""
    k = int(rng.integers(2, 12))
    idx = np.arange((k + 1) ** 2).reshape(k + 1, k + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    faces = np.concatenate([np.c_[a, b, d], np.c_[a, d, c]])
    faces = faces[rng.random(len(faces)) < 0.85]
    flip = rng.random(len(faces)) < 0.5
    faces[flip] = faces[flip][:, ::-1]
    apex = (k + 1) ** 2
    extra = faces[rng.random(len(faces)) < 0.1][:, :2]  # fins: third faces on some edges
    faces = np.concatenate([faces, np.c_[extra, np.full(len(extra), apex)]])
    # a chain has each triangle at most once
    _, first = np.unique(np.sort(faces, axis=1), axis=0, return_index=True)
    faces = faces[np.sort(first)]
    faces = faces[rng.permutation(len(faces))]
    rim = np.r_[idx[0, :], idx[1:, -1], idx[-1, -2::-1], idx[-2:0:-1, 0]]
    loop = np.c_[rim, np.roll(rim, -1)]
    if rng.random() < 0.5:
        loop = loop[:, ::-1]
    return faces, loop, apex + 1


@pytest.mark.parametrize("seed", range(200))
def test_patch_orientation_equals_the_scipy_reference(seed):
    rng = np.random.default_rng(seed)
    faces, loop, n = _random_patch(rng)
    np.testing.assert_array_equal(_orient_patch(faces, loop, n),
                                  _reference_orient_patch(faces, loop, n))


def test_patch_orientation_of_a_real_patch_equals_the_reference():
    p, rim_n, _ = hemisphere_with_clutter(3000, rim_n=40, seed=4)
    r = reconstruct_open(p, np.r_[np.arange(rim_n), 0], backend="qhull")
    tri = np.sort(r.faces, axis=1)
    np.testing.assert_array_equal(_orient_patch(tri, r.boundary_edges, len(p)),
                                  _reference_orient_patch(tri, r.boundary_edges, len(p)))
