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
