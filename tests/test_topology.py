"""surface_topology on meshes whose answer is known, and against PyMeshLab's own measures."""

import numpy as np
import pytest

from lexfilter.reconstruction import surface_topology
from lexfilter.reconstruction._topology import pinches

TET = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])  # outward oriented


def test_tetrahedron_surface():
    t = surface_topology(TET)
    assert (t.n_faces, t.n_edges, t.n_vertices) == (4, 6, 4)
    assert t.watertight and t.manifold and t.oriented and t.genus == 0
    assert t.euler_characteristic == 2 and t.components == 1 and t.boundary_loops == 0


def test_disk_has_one_boundary_loop():
    t = surface_topology(TET[:3])
    assert not t.watertight and t.boundary_edges == 3 and t.boundary_loops == 1
    assert t.euler_characteristic == 1 and t.genus is None


def test_flipped_face_is_not_oriented():
    bad = TET.copy()
    bad[0] = bad[0][::-1]
    t = surface_topology(bad)
    assert t.watertight and not t.oriented and t.genus is None


def test_two_tetrahedra_pinched_at_a_vertex():
    other = TET + 3
    other[other == 3] = 0
    faces = np.vstack([TET, other])
    t = surface_topology(faces)
    assert t.nonmanifold_vertices == 1 and t.nonmanifold_edges == 0 and not t.manifold
    assert t.components == 2
    edges, verts = pinches(faces)
    assert edges.shape == (0, 2) and verts.tolist() == [0]


def test_edge_in_four_faces():
    wing = np.array([[0, 1, 4], [0, 4, 5], [1, 5, 4], [0, 5, 1]])
    faces = np.vstack([TET, wing])
    t = surface_topology(faces)
    assert t.nonmanifold_edges == 1 and t.watertight and not t.manifold
    edges, verts = pinches(faces)
    assert edges.tolist() == [[0, 1]] and verts.size == 0


@pytest.mark.parametrize("make, genus", [("create_sphere", 0), ("create_torus", 1)])
def test_against_pymeshlab(make, genus):
    pymeshlab = pytest.importorskip("pymeshlab")
    ms = pymeshlab.MeshSet()
    getattr(ms, make)()
    ms.meshing_merge_close_vertices()
    f = ms.current_mesh().face_matrix()
    t = surface_topology(f)
    ref = ms.get_topological_measures()
    assert t.genus == ref["genus"] == genus
    assert t.n_edges == ref["edges_number"]
    assert t.boundary_edges == ref["boundary_edges"] == 0
    assert t.components == ref["connected_components_number"] == 1


@pytest.mark.parametrize("call", ["surface_topology", "pinches"])
def test_negative_vertex_index_is_an_error(call):
    from lexfilter import InvalidInputError
    from lexfilter.reconstruction import _topology

    with pytest.raises(InvalidInputError, match="`faces` has a negative vertex index"):
        getattr(_topology, call)(np.array([[0, 1, 2], [0, 2, -1]]))


def test_empty():
    t = surface_topology(np.zeros((0, 3), dtype=np.int64))
    assert t.n_faces == 0 and not t.watertight


# --------------------------------------------------------------------------
# the engine's pass against a straightforward reference (the original
# argsort-based implementation, plain Python, kept here only as the oracle)

from lexfilter.reconstruction._topology import SurfaceTopology, _analyse  # noqa: E402


def _ref_find(parent, x):
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


def _ref_kernel(faces, key, order, n_vertices):
    f = faces.shape[0]
    m = key.shape[0]
    face_parent = np.arange(f)
    corner_parent = np.arange(3 * f)
    vert_parent = np.arange(n_vertices)
    on_nm = np.zeros(n_vertices, dtype=np.bool_)
    on_boundary = np.zeros(n_vertices, dtype=np.bool_)
    n_edges = 0
    boundary = 0
    nm_edges = 0
    nm_keys = np.empty(m, dtype=np.int64)
    oriented = True
    edge_face = np.empty(m, dtype=np.int64)
    s = 0
    while s < m:
        e = s + 1
        while e < m and key[order[e]] == key[order[s]]:
            e += 1
        c = e - s
        d0 = order[s]
        f0 = d0 % f
        edge_face[n_edges] = f0
        n_edges += 1
        a = faces[f0, d0 // f]
        b = faces[f0, (d0 // f + 1) % 3]
        for k in range(s + 1, e):
            r0 = _ref_find(face_parent, f0)
            r1 = _ref_find(face_parent, order[k] % f)
            if r0 != r1:
                face_parent[r1] = r0
        if c == 1:
            boundary += 1
            on_boundary[a] = True
            on_boundary[b] = True
            ra, rb = _ref_find(vert_parent, a), _ref_find(vert_parent, b)
            if ra != rb:
                vert_parent[rb] = ra
        elif c == 2:
            d1 = order[s + 1]
            f1 = d1 % f
            a1 = faces[f1, d1 // f]
            if a1 == a:
                oriented = False
            for v in (a, b):
                c0 = 3 * f0
                c1 = 3 * f1
                for j in range(3):
                    if faces[f0, j] == v:
                        c0 = 3 * f0 + j
                    if faces[f1, j] == v:
                        c1 = 3 * f1 + j
                r0, r1 = _ref_find(corner_parent, c0), _ref_find(corner_parent, c1)
                if r0 != r1:
                    corner_parent[r1] = r0
        else:
            nm_keys[nm_edges] = key[d0]
            nm_edges += 1
            on_nm[a] = True
            on_nm[b] = True
        s = e
    fans = np.zeros(n_vertices, dtype=np.int64)
    for x in range(3 * f):
        if _ref_find(corner_parent, x) == x:
            fans[faces[x // 3, x % 3]] += 1
    face_root = np.empty(f, dtype=np.int64)
    for x in range(f):
        face_root[x] = _ref_find(face_parent, x)
    loops = 0
    for v in range(n_vertices):
        if on_boundary[v] and _ref_find(vert_parent, v) == v:
            loops += 1
    return (n_edges, boundary, nm_keys[:nm_edges], oriented, fans, on_nm, face_root,
            edge_face[:n_edges], loops)


def _ref_analyse(faces):
    n = int(faces.max()) + 1
    tail = faces.T.ravel()
    head = np.roll(faces, -1, axis=1).T.ravel()
    key = np.minimum(tail, head) * n + np.maximum(tail, head)
    order = np.argsort(key, kind="stable")
    (n_edges, boundary, nm_keys, oriented, fans, on_nm, face_root, edge_face,
     loops) = _ref_kernel(faces, key, order, n)
    return dict(n=n, n_edges=int(n_edges), boundary=int(boundary), nm_keys=nm_keys,
                oriented=bool(oriented), fans=fans, on_nm=on_nm, face_root=face_root,
                edge_face=edge_face, loops=int(loops))


def _ref_pinches(faces):
    faces = np.ascontiguousarray(np.asarray(faces, dtype=np.int64).reshape(-1, 3))
    if faces.shape[0] == 0:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0, dtype=np.int64)
    t = _ref_analyse(faces)
    keys = t["nm_keys"]
    edges = np.stack([keys // t["n"], keys % t["n"]], axis=1)
    return edges, np.flatnonzero((t["fans"] > 1) & ~t["on_nm"])


def _ref_topology(faces):
    faces = np.ascontiguousarray(np.asarray(faces, dtype=np.int64).reshape(-1, 3))
    f = faces.shape[0]
    if f == 0:
        return SurfaceTopology(0, 0, 0, 0, 0, 0, 0, 0, 0, False, True, True, None)
    t = _ref_analyse(faces)
    n = t["n"]
    nm_edges = t["nm_keys"].size
    boundary = t["boundary"]
    used = np.zeros(n, dtype=bool)
    used[faces.ravel()] = True
    n_used = int(used.sum())
    chi = n_used - t["n_edges"] + f
    nm_vertices = int(np.sum((t["fans"] > 1) & ~t["on_nm"]))
    face_root = t["face_root"]
    is_root = face_root == np.arange(f)
    comp = (np.cumsum(is_root) - 1)[face_root]
    n_comp = int(is_root.sum())
    n_edges, loops, oriented, edge_face = t["n_edges"], t["loops"], t["oriented"], t["edge_face"]
    watertight = boundary == 0
    manifold = nm_edges == 0 and nm_vertices == 0
    genus = None
    if watertight and manifold and oriented:
        f_c = np.bincount(comp, minlength=n_comp)
        e_c = np.bincount(comp[edge_face], minlength=n_comp)
        vert_comp = np.empty(n, dtype=np.int64)
        vert_comp[faces.ravel()] = np.repeat(comp, 3)
        v_c = np.bincount(vert_comp[used], minlength=n_comp)
        genus = int(np.sum((2 - (v_c - e_c + f_c)) // 2))
    return SurfaceTopology(f, int(n_edges), n_used, int(boundary), int(nm_edges), nm_vertices,
                           int(n_comp), int(chi), int(loops), bool(watertight), bool(manifold),
                           bool(oriented), genus)


def _torus_grid(a, b):
    """Closed oriented triangulated torus on an a x b grid (a, b >= 3)."""
    i, j = np.meshgrid(np.arange(a), np.arange(b), indexing="ij")
    v00 = (i * b + j).ravel()
    v10 = (((i + 1) % a) * b + j).ravel()
    v01 = (i * b + (j + 1) % b).ravel()
    v11 = (((i + 1) % a) * b + (j + 1) % b).ravel()
    return np.concatenate([np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1)])


def _octahedron():
    return np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
                     [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])


def _random_mesh(rng, damage=0.5):
    """Closed pieces (sphere-like and tori), then random damage of every kind."""
    parts, off = [], 0
    for _ in range(rng.integers(1, 5)):
        kind = rng.integers(3)
        p = TET if kind == 0 else _octahedron() if kind == 1 else _torus_grid(
            int(rng.integers(3, 7)), int(rng.integers(3, 7)))
        parts.append(p + off)
        off += p.max() + 1
    faces = np.concatenate(parts)
    n = off + int(rng.integers(0, 5))  # some unused vertex numbers
    perm = rng.permutation(n)
    faces = perm[faces]
    faces = faces[rng.permutation(faces.shape[0])]
    faces = np.array([np.roll(r, int(rng.integers(3))) for r in faces])  # same orientation
    ops = rng.random(7) < damage
    if ops[0]:  # flip some faces
        k = rng.random(faces.shape[0]) < 0.1
        faces[k] = faces[k][:, ::-1]
    if ops[1] and faces.shape[0] > 4:  # holes: boundary loops
        faces = faces[rng.random(faces.shape[0]) > 0.15]
    if ops[2]:  # duplicate faces (maybe reversed)
        d = faces[rng.integers(0, faces.shape[0], int(rng.integers(1, 4)))]
        if rng.random() < 0.5:
            d = d[:, ::-1]
        faces = np.concatenate([faces, d])
    if ops[3]:  # glue vertices: pinched vertices and non-manifold edges
        used = np.unique(faces)
        for _ in range(int(rng.integers(1, 4))):
            x, y = rng.choice(used, 2, replace=False)
            g = faces.copy()
            g[g == y] = x
            if (g[:, 0] != g[:, 1]).all() and (g[:, 1] != g[:, 2]).all() \
                    and (g[:, 0] != g[:, 2]).all():
                faces = g
    if ops[4]:  # a random soup on a few vertices: edges in many faces
        used = np.unique(faces)
        soup = np.array([rng.choice(used, 3, replace=False)
                         for _ in range(int(rng.integers(1, 12)))])
        faces = np.concatenate([faces, soup])
    if ops[5]:  # wings on an existing edge
        for _ in range(int(rng.integers(1, 3))):
            r = faces[rng.integers(faces.shape[0])]
            w = faces.max() + 1
            faces = np.concatenate([faces, [[r[0], r[1], w], [r[1], r[0], w]]])
    if ops[6] and rng.random() < 0.3:  # degenerate faces (a repeated vertex)
        r = faces[rng.integers(0, faces.shape[0], int(rng.integers(1, 3)))].copy()
        r[:, 1] = r[:, 0]
        faces = np.concatenate([faces, r])
    return faces[rng.permutation(faces.shape[0])]


def _assert_same(faces):
    faces = np.asarray(faces)
    assert surface_topology(faces) == _ref_topology(faces)
    e, v = pinches(faces)
    re, rv = _ref_pinches(faces)
    assert e.dtype == re.dtype and v.dtype == rv.dtype
    np.testing.assert_array_equal(e, re)
    np.testing.assert_array_equal(v, rv)
    f64 = np.ascontiguousarray(np.asarray(faces, dtype=np.int64).reshape(-1, 3))
    if f64.shape[0] == 0:
        return
    t, r = _analyse(f64), _ref_analyse(f64)
    for k in ("n", "n_edges", "boundary", "oriented", "loops"):
        assert t[k] == r[k], k
    assert t["n_used"] == np.unique(f64).size
    assert t["components"] == np.count_nonzero(r["face_root"] == np.arange(f64.shape[0]))
    for k in ("nm_keys", "fans", "on_nm", "edge_face"):
        np.testing.assert_array_equal(np.asarray(t[k]), r[k], err_msg=k)
    # face_root: the same partition (the representative may differ), each root its own root
    fr, rr = np.asarray(t["face_root"]), r["face_root"]
    p = _analyse(f64, components=False)  # what pinches uses
    for k in ("n", "n_edges", "boundary", "oriented", "n_used"):
        assert p[k] == t[k], k
    for k in ("nm_keys", "fans", "on_nm", "edge_face"):
        np.testing.assert_array_equal(np.asarray(p[k]), r[k], err_msg=k)
    assert (fr[fr] == fr).all()
    pairs = np.unique(np.stack([fr, rr], 1), axis=0)
    assert np.unique(pairs[:, 0]).size == np.unique(pairs[:, 1]).size == pairs.shape[0]


@pytest.mark.parametrize("seed", range(300))
def test_matches_reference_on_random_meshes(seed):
    rng = np.random.default_rng(seed)
    faces = _random_mesh(rng, 0.0 if seed % 6 == 0 else 0.5)
    _assert_same(faces)
    if seed % 10 == 0:  # a patch of a big mesh: vertex numbers spread over a wide range
        _assert_same(rng.choice(10**6, faces.max() + 1, replace=False)[faces])


@pytest.mark.parametrize("seed", range(40))
def test_matches_reference_on_random_soups(seed):
    rng = np.random.default_rng(1000 + seed)
    nv = int(rng.integers(3, 30))
    faces = np.array([rng.choice(nv, 3, replace=False) for _ in range(int(rng.integers(1, 80)))])
    if seed % 5 == 0:  # some degenerate faces too
        faces[::7, 2] = faces[::7, 1]
    _assert_same(faces)


def test_matches_reference_on_known_meshes():
    tor = _torus_grid(5, 7)
    for faces in (TET, TET[:1], TET[:2], _octahedron(), tor,
                  np.concatenate([tor, _torus_grid(4, 3) + 35, TET + 47]),
                  np.array([[0, 0, 0]]), np.array([[0, 1, 1], [1, 0, 0]]),
                  np.array([[5, 6, 7]]), np.zeros((0, 3), dtype=np.int64)):
        _assert_same(faces)
    _assert_same(TET.astype(np.int32))
    _assert_same(np.asfortranarray(tor))
    _assert_same(tor.tolist())


def test_matches_reference_on_a_reconstruction():
    import lexfilter

    from _clouds import sphere, torus

    for pts in (sphere(3000, seed=1), torus(4000, seed=2)):
        faces = lexfilter.reconstruct_closed(pts).faces
        _assert_same(faces)
        rng = np.random.default_rng(0)
        shuffled = rng.permutation(faces.shape[0] + 3)[faces]  # vertex numbers in random order
        _assert_same(shuffled[rng.permutation(faces.shape[0])])
        _assert_same(shuffled[rng.random(faces.shape[0]) > 0.01])  # with holes


def test_matches_reference_with_vertices_of_high_degree():
    # more unions at one vertex than one block of queued unions holds: a
    # closed double cone with its apexes first (degree 1300), a disk of 600
    # triangles, 1100 faces on one edge, and 900 sheets pinched at a vertex
    k = 1300
    rim = np.arange(2, k + 2)
    nxt = np.roll(rim, -1)
    cone = np.concatenate([np.stack([rim, nxt, np.zeros(k, dtype=np.int64)], 1),
                           np.stack([nxt, rim, np.ones(k, dtype=np.int64)], 1)])
    disk = np.stack([np.arange(600), np.arange(1, 601), np.full(600, 601)], 1)
    wings = np.stack([np.zeros(1100, dtype=np.int64), np.ones(1100, dtype=np.int64),
                      np.arange(2, 1102)], 1)
    sheets = np.stack([2 * np.arange(900) + 1, 2 * np.arange(900) + 2,
                       np.zeros(900, dtype=np.int64)], 1)
    for faces in (cone, disk, wings, sheets, np.concatenate([cone, disk + k + 2]),
                  np.concatenate([cone, wings])):
        rng = np.random.default_rng(0)
        _assert_same(faces)
        _assert_same(faces[rng.permutation(faces.shape[0])])


def _big_damaged_mesh(seed):
    """Tens of thousands of vertices (many buckets of the engine's sort):
    closed tori and the damaged pieces of _random_mesh side by side."""
    rng = np.random.default_rng(seed)
    parts, off = [], 0
    for k in range(120):
        p = _torus_grid(int(rng.integers(20, 60)), int(rng.integers(20, 40))) if k % 20 == 0 \
            else _random_mesh(rng, 0.0 if seed == 0 else 0.6)
        parts.append(p + off)
        off += p.max() + 1
    faces = np.concatenate(parts)
    if seed % 2:  # vertex numbers in random order: every bucket sees every piece
        faces = rng.permutation(off)[faces]
    return faces[rng.permutation(faces.shape[0])]


@pytest.mark.parametrize("seed", range(6))
def test_thread_counts_give_the_same_result(seed):
    from lexfilter import _engine

    faces = _big_damaged_mesh(seed)
    if seed == 5:  # a face that repeats a vertex: the pass over sorted edges
        faces = np.concatenate([faces, [[faces[0, 0], faces[0, 0], faces[0, 1]]]])
    assert faces.max() > 8 * 1024
    f64 = np.ascontiguousarray(faces, dtype=np.int64)
    f32 = f64.astype(np.int32)
    runs = {t: (_engine.surface_counts(f64, threads=t), _engine.surface_topology(f32, threads=t),
                _engine.pinches(f64, threads=t),
                _engine.surface_analysis(f64, True, threads=t),
                _engine.surface_analysis(f64, False, threads=t)) for t in (1, 2, 3)}
    counts, topo, (e, v), full, lean = runs[1]
    if seed == 0:  # every piece closed: the genus summed over components
        assert counts[-1] is not None and counts[6] > 1
    for t in (2, 3):
        assert runs[t][0] == counts and runs[t][1] == topo
        np.testing.assert_array_equal(runs[t][2][0], e)
        np.testing.assert_array_equal(runs[t][2][1], v)
        for a, b in ((runs[t][3], full), (runs[t][4], lean)):
            assert a.keys() == b.keys()
            for k in a:
                if isinstance(b[k], np.ndarray):
                    assert a[k].dtype == b[k].dtype
                    np.testing.assert_array_equal(a[k], b[k], err_msg=k)
                else:
                    assert a[k] == b[k], k
    if seed < 2:
        _assert_same(faces)
