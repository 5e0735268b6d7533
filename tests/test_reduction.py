"""The Z/2 store, the boundary matrix, and Algorithms 1-4: fast == reference."""

import numpy as np
import pytest

from lexfilter._errors import InvalidInputError, NotABoundaryError
from lexfilter.core._reduction import (Reduction, find_chain_with_boundary,
                                       minimal_chain_with_boundary,
                                       reduce_boundary_matrix, total_reduction)
from lexfilter.core._z2 import Z2Matrix, add_columns, boundary_matrix, simplex_codes


def random_matrix(rng, n_rows, n_cols, density):
    cols = [np.flatnonzero(rng.random(n_rows) < density) for _ in range(n_cols)]
    return Z2Matrix.from_columns(cols, n_rows)


def assert_same_reduction(a, b):
    assert a.R == b.R
    assert (a.V is None) == (b.V is None)
    if a.V is not None:
        assert a.V == b.V
    np.testing.assert_array_equal(a.low, b.low)
    np.testing.assert_array_equal(a.pivot_of_row, b.pivot_of_row)
    assert a.low.dtype == b.low.dtype == np.int64
    assert a.pivot_of_row.dtype == b.pivot_of_row.dtype == np.int64


def assert_valid_reduction(matrix, red):
    D = matrix.to_dense().astype(np.int64)
    R = red.R.to_dense()
    V = red.V.to_dense()
    np.testing.assert_array_equal((D @ V.astype(np.int64)) % 2 == 1, R)
    # V upper triangular with unit diagonal
    np.testing.assert_array_equal(np.triu(V), V)
    assert V.diagonal().all()
    lows = red.low[red.low >= 0]
    assert np.unique(lows).size == lows.size
    np.testing.assert_array_equal(red.low, red.R.lows())
    for j, l in enumerate(red.low):
        if l >= 0:
            assert red.pivot_of_row[l] == j
    assert np.count_nonzero(red.pivot_of_row >= 0) == lows.size


# ------------------------------------------------------------------ Z2Matrix
def test_z2matrix_roundtrip():
    m = Z2Matrix.from_columns([[3, 0], [], [1, 2, 4]], 5)
    assert m.n_cols == 3 and m.n_rows == 5 and m.nnz == 5
    assert m.column(0).tolist() == [0, 3]
    assert m.column(1).tolist() == []
    assert [c.tolist() for c in m.columns] == [[0, 3], [], [1, 2, 4]]
    assert m.lows().tolist() == [3, -1, 4]
    dense = np.zeros((5, 3), dtype=bool)
    dense[[0, 3], 0] = True
    dense[[1, 2, 4], 2] = True
    np.testing.assert_array_equal(m.to_dense(), dense)
    assert Z2Matrix.from_csc(m.indptr, m.indices, 5) == m


def test_add_columns_is_sorted_symmetric_difference():
    out = add_columns(np.array([0, 2, 5, 7]), np.array([2, 3, 7, 9]))
    assert out.dtype == np.int64
    assert out.tolist() == [0, 3, 5, 9]
    assert add_columns(np.array([1]), np.array([1])).tolist() == []


@pytest.mark.parametrize("indptr, indices, match", [
    ([0, 2], [1, 1], "strictly increasing"),
    ([0, 2], [2, 1], "strictly increasing"),
    ([0, 1], [5], "outside range"),
    ([0, 3], [0, 1], "CSC pointer"),
])
def test_from_csc_rejects_bad_columns(indptr, indices, match):
    with pytest.raises(InvalidInputError, match=match):
        Z2Matrix.from_csc(indptr, indices, 3)


def test_simplex_codes_large_vertex_ids_fall_back_exactly():
    rng = np.random.default_rng(0)
    big = np.sort(rng.integers(0, 2 ** 40, size=(50, 3)), axis=1)
    a, b = simplex_codes(big, big[::-1])
    np.testing.assert_array_equal(a, b[::-1])
    lex = np.lexsort(big.T[::-1])
    assert np.all(np.diff(a[lex]) > 0)


# ------------------------------------------------------------ boundary matrix
def test_boundary_matrix_tetrahedron(tetrahedron_boundary):
    t = tetrahedron_boundary
    order = np.array([5, 4, 3, 2, 1, 0])  # edge 2-3 smallest, edge 0-1 largest
    bm = boundary_matrix(t.edges, t.triangles, order)
    # ranks: 23->0, 13->1, 12->2, 03->3, 02->4, 01->5
    assert [c.tolist() for c in bm.columns] == [[2, 4, 5], [1, 3, 5], [0, 3, 4], [0, 1, 2]]
    assert bm.shape == (6, 4)


def test_boundary_matrix_vertices_to_edges(square_with_diagonal):
    s = square_with_diagonal
    bm = boundary_matrix(s.vertices, s.edges, np.arange(4))
    assert [c.tolist() for c in bm.columns] == [[0, 1], [1, 2], [2, 3], [0, 3], [0, 2]]


def test_boundary_matrix_rejects_non_complex(square_with_diagonal):
    s = square_with_diagonal
    with pytest.raises(InvalidInputError, match=r"`col_simplices`.*face \[1, 3\]"):
        boundary_matrix(s.edges, [[0, 1, 2], [1, 2, 3]], np.arange(5))


def test_boundary_matrix_rejects_duplicate_rows():
    with pytest.raises(InvalidInputError, match="`row_simplices` lists"):
        boundary_matrix([[0, 1], [1, 0], [1, 2], [0, 2]], [[0, 1, 2]], np.arange(4))


# ------------------------------------------------------------------ Alg 1
@pytest.mark.parametrize("seed", range(40))
@pytest.mark.parametrize("track_v", [False, True])
def test_fast_equals_reference_random_matrix(seed, track_v):
    rng = np.random.default_rng(seed)
    n_rows, n_cols = rng.integers(1, 40, size=2)
    mat = random_matrix(rng, n_rows, n_cols, rng.uniform(0.05, 0.5))
    fast = reduce_boundary_matrix(mat, track_v=track_v, method="fast")
    ref = reduce_boundary_matrix(mat, track_v=track_v, method="reference")
    assert_same_reduction(fast, ref)
    if track_v:
        assert_valid_reduction(mat, fast)


@pytest.mark.parametrize("seed", range(30))
@pytest.mark.parametrize("d", [1, 2])
def test_fast_equals_reference_random_complex(seed, d, random_complex):
    rng = np.random.default_rng(seed)
    simp, cof = random_complex(rng, d, 8, 0.35, 0.2)
    order = rng.permutation(len(simp))
    mat = boundary_matrix(simp, cof, order)
    fast = reduce_boundary_matrix(mat, track_v=True, method="fast")
    ref = reduce_boundary_matrix(mat, track_v=True, method="reference")
    assert_same_reduction(fast, ref)
    assert_valid_reduction(mat, fast)


def _delaunay_2_skeleton(n_points, seed):
    from scipy.spatial import Delaunay
    rng = np.random.default_rng(seed)
    pts = rng.random((n_points, 3))
    tet = np.sort(Delaunay(pts).simplices, axis=1)
    tri = np.unique(np.concatenate([np.delete(tet, i, axis=1) for i in range(4)]), axis=0)
    edges = np.unique(np.concatenate([np.delete(tri, i, axis=1) for i in range(3)]), axis=0)
    return pts, edges, tri


@pytest.mark.parametrize("seed", [0, 1])
def test_fast_equals_reference_large(seed):
    from lexfilter.geometry import triangle_order
    pts, edges, tri = _delaunay_2_skeleton(180, seed)
    assert tri.shape[0] >= 1900  # ~2000 columns
    order = triangle_order(pts, tri)
    rng = np.random.default_rng(seed)
    mat = boundary_matrix(edges, tri[order], rng.permutation(len(edges)))
    fast = reduce_boundary_matrix(mat, track_v=True, method="fast")
    ref = reduce_boundary_matrix(mat, track_v=True, method="reference")
    assert_same_reduction(fast, ref)
    # sanity: R = ∂V column by column, without densifying
    for j in range(0, mat.n_cols, 97):
        acc = np.zeros(0, dtype=np.int64)
        for k in fast.V.column(j):
            acc = add_columns(acc, mat.column(k))
        np.testing.assert_array_equal(acc, fast.R.column(j))


def test_reduction_of_tetrahedron_boundary(tetrahedron_boundary):
    t = tetrahedron_boundary
    mat = boundary_matrix(t.edges, t.triangles, np.arange(6))
    red = reduce_boundary_matrix(mat, track_v=True)
    assert isinstance(red, Reduction)
    # the four triangles sum to zero: exactly one zero column, the last one
    assert (red.low[:3] >= 0).all() and red.low[3] == -1
    assert red.V.column(3).tolist() == [0, 1, 2, 3]
    assert_valid_reduction(mat, red)


def test_reduction_is_deterministic_and_frozen(octahedron):
    o = octahedron
    mat = boundary_matrix(o.edges, o.triangles, np.arange(12)[::-1])
    a = reduce_boundary_matrix(mat, track_v=True)
    b = reduce_boundary_matrix(mat, track_v=True)
    assert_same_reduction(a, b)
    with pytest.raises(AttributeError):
        a.low = None
    with pytest.raises(ValueError):
        a.R.indices[0] = 7  # read-only storage
    with pytest.raises(ValueError):
        a.low[0] = 3


def test_empty_matrix():
    mat = Z2Matrix.from_columns([], 3)
    for method in ("fast", "reference"):
        red = reduce_boundary_matrix(mat, track_v=True, method=method)
        assert red.R.n_cols == 0 and red.pivot_of_row.tolist() == [-1, -1, -1]


# ------------------------------------------------------------- Alg 2, 3, 4
@pytest.mark.parametrize("seed", range(30))
def test_sweeps_fast_equal_reference(seed, random_complex):
    rng = np.random.default_rng(seed)
    simp, cof = random_complex(rng, 1, 8, 0.3, 0.2)
    mat = boundary_matrix(simp, cof, rng.permutation(len(simp)))
    red = reduce_boundary_matrix(mat, track_v=True)
    chain = rng.random(mat.n_rows) < 0.5
    np.testing.assert_array_equal(total_reduction(chain, red, method="fast"),
                                  total_reduction(chain, red, method="reference"))
    cchain = rng.random(mat.n_cols) < 0.5
    np.testing.assert_array_equal(minimal_chain_with_boundary(cchain, red, method="fast"),
                                  minimal_chain_with_boundary(cchain, red, method="reference"))
    # a boundary: Alg 4 finds a preimage, both ways the same
    cycle = (mat.to_dense().astype(int) @ cchain.astype(int)) % 2 == 1
    g_fast = find_chain_with_boundary(cycle, red, method="fast")
    g_ref = find_chain_with_boundary(cycle, red, method="reference")
    np.testing.assert_array_equal(g_fast, g_ref)
    np.testing.assert_array_equal((mat.to_dense().astype(int) @ g_fast.astype(int)) % 2 == 1,
                                  cycle)


def test_total_reduction_square(square_with_diagonal):
    s = square_with_diagonal
    # edges ranked by index: the diagonal 0-2 (row 4) is the largest edge
    red = reduce_boundary_matrix(boundary_matrix(s.edges, s.triangles, np.arange(5)))
    chain = np.array([False, False, False, False, True])  # the diagonal
    # 0-2 ~ 0-1 + 1-2 ~ 2-3 + 0-3; the lex-min is {0-1, 1-2} (ranks 0, 1)
    assert total_reduction(chain, red).tolist() == [True, True, False, False, False]


@pytest.mark.parametrize("method", ["fast", "reference"])
def test_find_chain_with_boundary_raises(method, octahedron):
    o = octahedron
    keep = [1, 2, 3, 4, 5, 6]  # drop 0-2-4 and 1-3-5: an annulus
    mat = boundary_matrix(o.edges, o.triangles[keep], np.arange(12))
    red = reduce_boundary_matrix(mat, track_v=True, method=method)
    cycle = np.zeros(12, dtype=bool)
    cycle[[0, 2, 8]] = True  # 0-2, 0-4, 2-4: a boundary component of the annulus
    with pytest.raises(NotABoundaryError, match="is not a boundary"):
        find_chain_with_boundary(cycle, red, method=method)


def test_algorithms_check_their_inputs(square_with_diagonal):
    s = square_with_diagonal
    mat = boundary_matrix(s.edges, s.triangles, np.arange(5))
    red = reduce_boundary_matrix(mat)
    with pytest.raises(InvalidInputError, match="track_v=True"):
        find_chain_with_boundary(np.zeros(5, dtype=bool), red)
    with pytest.raises(InvalidInputError, match="track_v=True"):
        minimal_chain_with_boundary(np.zeros(2, dtype=bool), red)
    with pytest.raises(InvalidInputError, match=r"`chain` must be a boolean mask of shape \(5,\)"):
        total_reduction(np.zeros(4, dtype=bool), red)
    with pytest.raises(InvalidInputError, match="`method`"):
        reduce_boundary_matrix(mat, method="slow")
    with pytest.raises(InvalidInputError, match="`matrix` must be a Z2Matrix"):
        reduce_boundary_matrix(np.eye(3, dtype=bool))
