"""The closed pipeline's face-code order (engine face_order) against triangle_order.

The engine's closed pipeline sorts the Delaunay triangles as face codes
4 i + k (the face of tetrahedron i opposite its vertex k, listed by the
smaller tetrahedron or on the hull), without a triangle array. Listed in
dual_graph's row order, code r is row r; so face_order must equal those
codes permuted by triangle_order on dual_graph's triangles, element for
element, at any thread count, ties (equal R_B, equal R_C) included.
"""

import numpy as np
import pytest

_engine = pytest.importorskip("lexfilter._engine")


def _grid(k):
    g = np.stack(np.meshgrid(*[np.arange(k)] * 3, indexing="ij"), -1).reshape(-1, 3)
    return g.astype(np.float64)


def _cloud(name, seed):
    rng = np.random.default_rng(seed)
    if name == "random":
        return rng.random((3000, 3))
    if name == "grid":  # exactly equal R_B and R_C everywhere: the tie rules decide
        return _grid(7)
    if name == "grid-jitter":  # near-ties: equal 32-bit keys that are not equal radii
        return _grid(7) + 1e-9 * rng.standard_normal((343, 3))
    if name == "sphere-far":
        p = rng.standard_normal((4000, 3))
        p /= np.linalg.norm(p, axis=1, keepdims=True)
        return p * (1 + 0.002 * rng.standard_normal((4000, 1))) * 50 + [1e4, -3e3, 7e2]
    if name == "wide-range":  # radii over many octaves: the key's shift is large
        return np.r_[rng.random((1500, 3)) * 1e-6, rng.random((1500, 3)) * 1e6]
    raise ValueError(name)


def _expected(points, tets, nbrs):
    tri, _, _, _ = _engine.dual_graph(tets, nbrs)
    i, k = np.nonzero((nbrs < 0) | (nbrs > np.arange(len(tets))[:, None]))
    codes_by_row = 4 * i.astype(np.int64) + k  # row-major: i ascending, then k
    assert codes_by_row.shape[0] == tri.shape[0]
    return codes_by_row[_engine.triangle_order(points, tri, threads=1)]


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("name", ["random", "grid", "grid-jitter", "sphere-far", "wide-range"])
def test_face_order_equals_triangle_order(name, threads):
    points = _cloud(name, seed=7)
    tets, nbrs = _engine.delaunay_3d(points, threads=1)[:2]
    got = _engine._face_order_for_test(points, tets, nbrs, threads=threads)
    np.testing.assert_array_equal(got, _expected(points, tets, nbrs))


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("name", ["random", "grid", "grid-jitter", "wide-range"])
def test_face_order_with_ids_is_triangle_order_in_that_numbering(name, threads):
    # ClosedComplex triangulates renumbered points and passes the input rows as ids:
    # the codes must then be triangle_order's on the input numbering
    points = _cloud(name, seed=3)
    n = points.shape[0]
    ids = np.random.default_rng(5).permutation(n).astype(np.int32)  # vertex -> input row
    tets, nbrs = _engine.delaunay_3d(points, threads=1)[:2]
    tri, _, _, _ = _engine.dual_graph(tets, nbrs)
    input_points = np.empty_like(points)
    input_points[ids] = points
    i, k = np.nonzero((nbrs < 0) | (nbrs > np.arange(len(tets))[:, None]))
    codes_by_row = 4 * i.astype(np.int64) + k
    expected = codes_by_row[_engine.triangle_order(input_points, ids[tri], threads=1)]
    got = _engine._face_order_for_test(points, tets, nbrs, threads=threads, ids=ids)
    np.testing.assert_array_equal(got, expected)
    # the renumbering matters (else this test could not tell ids from no ids)
    if name == "grid":
        assert not np.array_equal(got, _engine._face_order_for_test(points, tets, nbrs))


def test_face_order_large_cloud_any_thread_count():
    # enough triangles (about 400k) for the parallel scatter (chunks of
    # 2**16 words and more) and for buckets radix-sorted rather than std::sort-ed
    rng = np.random.default_rng(11)
    p = rng.standard_normal((30000, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    p *= 1 + 0.01 * rng.standard_normal((30000, 1))
    tets, nbrs = _engine.delaunay_3d(p, threads=1)[:2]
    expected = _expected(p, tets, nbrs)
    assert expected.shape[0] > 2**18
    for threads in (1, 2, 3):
        got = _engine._face_order_for_test(p, tets, nbrs, threads=threads)
        np.testing.assert_array_equal(got, expected)


def test_face_order_rejects_ids_that_are_not_a_permutation():
    points = _cloud("random", seed=1)[:50]
    tets, nbrs = _engine.delaunay_3d(points, threads=1)[:2]
    with pytest.raises(ValueError, match="permutation"):
        _engine._face_order_for_test(points, tets, nbrs, ids=np.zeros(50, np.int32))


def test_face_order_rejects_out_of_range_neighbors():
    points = _cloud("random", seed=1)[:50]
    tets, nbrs = _engine.delaunay_3d(points, threads=1)[:2]
    bad = nbrs.copy()
    bad[0, 0] = len(tets)
    with pytest.raises(ValueError, match="out of range"):
        _engine._face_order_for_test(points, tets, bad)


def _ranks_of_every_face(points, tets, nbrs):
    """Rank in the §1 order of face k of every tetrahedron i, (t, 4), and
    the (R_B, R_C) of each, from triangle_order and triangle_radii on
    dual_graph's triangles (the reference arithmetic)."""
    tri, _, _, _ = _engine.dual_graph(tets, nbrs)
    t = len(tets)
    i, k = np.nonzero((nbrs < 0) | (nbrs > np.arange(t)[:, None]))
    row_of_code = np.full(4 * t, -1, np.int64)
    row_of_code[4 * i + k] = np.arange(len(i))
    rank_of_row = np.empty(len(i), np.int64)
    rank_of_row[_engine.triangle_order(points, tri, threads=1)] = np.arange(len(i))
    rb, rc = _engine.triangle_radii(points, tri)
    row = np.empty((t, 4), np.int64)
    for a in range(t):  # a face listed by the neighbour: its code there
        for b in range(4):
            j = nbrs[a, b]
            if j < 0 or j > a:
                row[a, b] = row_of_code[4 * a + b]
            else:
                row[a, b] = row_of_code[4 * j + int(np.nonzero(nbrs[j] == a)[0][-1])]
    return rank_of_row[row], rb[row], rc[row]


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("name", ["random", "grid", "grid-jitter", "wide-range"])
def test_heaviest_faces_are_the_largest_in_the_order(name, threads):
    points = _cloud(name, seed=5)
    tets, nbrs = _engine.delaunay_3d(points, threads=1)[:2]
    t = len(tets)
    rank, rb, rc = _ranks_of_every_face(points, tets, nbrs)
    best = rank.argmax(axis=1)
    at = np.arange(t)
    want = best.astype(np.int8)
    # undecided where another face has the largest one's R_B and R_C
    same = (rb == rb[at, best][:, None]) & (rc == rc[at, best][:, None])
    want[same.sum(axis=1) > 1] = -1
    got = _engine._heaviest_faces_for_test(points, tets, nbrs, threads=threads)
    np.testing.assert_array_equal(got, want)
    if name == "grid":  # the ties are there to be left undecided
        assert np.count_nonzero(got == -1) > 0
    elif name != "grid-jitter":  # and rare in general position
        assert np.count_nonzero(got >= 0) > 0.99 * t


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("name", ["random", "grid-jitter", "wide-range"])
def test_heaviest_faces_with_ids_are_those_of_the_renumbered_cloud(name, threads):
    # ids (as the pipelines pass their point_ids) set the vertex order the
    # arithmetic and the tie rule see: the same as renumbering the cloud
    points = _cloud(name, seed=6)
    tets, nbrs = _engine.delaunay_3d(points, threads=1)[:2]
    ids = np.random.default_rng(4).permutation(len(points)).astype(np.int32)
    renumbered = np.empty_like(points)
    renumbered[ids] = points
    want = _engine._heaviest_faces_for_test(renumbered, ids[tets], nbrs, threads=1)
    got = _engine._heaviest_faces_for_test(points, tets, nbrs, threads=threads, ids=ids)
    np.testing.assert_array_equal(got, want)
    plain = _engine._heaviest_faces_for_test(points, tets, nbrs, threads=threads)
    if name != "random":  # near ties, where the vertex order rounds differently
        assert np.count_nonzero(got != plain) > 0


@pytest.mark.parametrize("name", ["random", "grid", "wide-range"])
def test_face_order_between_parts_is_the_order_restricted(name):
    points = _cloud(name, seed=9)
    tets, nbrs = _engine.delaunay_3d(points, threads=1)[:2]
    t = len(tets)
    part = np.random.default_rng(2).integers(0, 3, t + 1).astype(np.int32)
    full = _engine._face_order_for_test(points, tets, nbrs)
    other = nbrs.reshape(-1)[full]
    between = part[full >> 2] != part[np.where(other < 0, t, other)]
    assert 0 < np.count_nonzero(between) < len(full)
    for threads in (1, 2):
        got = _engine._face_order_for_test(points, tets, nbrs, threads=threads, part=part)
        np.testing.assert_array_equal(got, full[between])
    with pytest.raises(ValueError, match="part"):
        _engine._face_order_for_test(points, tets, nbrs, part=part[:-1])
