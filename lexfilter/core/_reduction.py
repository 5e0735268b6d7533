"""The paper's Algorithms 1-4 over Z/2, stateless, on a :class:`Z2Matrix`.

Cohen-Steiner, Lieutier, Vuillamy, SoCG 2020, §4-5:

* :func:`reduce_boundary_matrix` -- Algorithm 1 (the standard reduction,
  optionally with V such that R = ∂V);
* :func:`total_reduction` -- Algorithm 2 (lex-min homologous chain);
* :func:`minimal_chain_with_boundary` -- Algorithm 3 (lex-min chain with an
  imposed boundary);
* :func:`find_chain_with_boundary` -- Algorithm 4 (some chain with a given
  boundary, or a proof that none exists).

Throughout, ``low(j)`` is the largest row index of column ``j`` (the
paper's word; PHAT and most persistence codes call it the *pivot*).

Every algorithm has two implementations selected by ``method``:
``"reference"`` is plain Python on sets, ``"fast"`` is the C++ engine on
sorted arrays (engine/src/reduction.cpp). They perform the same column
additions in the same order and return identical arrays, bit for bit
(tests/test_reduction.py checks this).
"""

from dataclasses import dataclass

import numpy as np

from .._errors import InvalidInputError, NotABoundaryError
from ._z2 import Z2Matrix

__all__ = [
    "Reduction",
    "reduce_boundary_matrix",
    "total_reduction",
    "find_chain_with_boundary",
    "minimal_chain_with_boundary",
]

_METHODS = ("fast", "reference")


@dataclass(frozen=True)
class Reduction:
    """Result of Algorithm 1, the reduction R = ∂V of a boundary matrix ∂.

    Attributes
    ----------
    R : Z2Matrix
        The reduced matrix, shape ``(n_rows, n_cols)``; its non-zero columns
        have pairwise distinct lows.
    V : Z2Matrix or None
        Upper triangular with unit diagonal (``low(V_j) = j``) and
        ``R = ∂ V`` over Z/2; ``None`` unless ``track_v=True``.
    low : (n_cols,) int64
        ``low[j]`` = largest row index of ``R_j``, -1 for a zero column
        ("pivot" in PHAT's vocabulary).
    pivot_of_row : (n_rows,) int64
        The column whose low is that row, -1 if none.
    """

    R: Z2Matrix
    V: "Z2Matrix | None"
    low: np.ndarray
    pivot_of_row: np.ndarray

    def __post_init__(self):
        self.low.setflags(write=False)
        self.pivot_of_row.setflags(write=False)

    @property
    def n_rows(self):
        return self.R.n_rows

    @property
    def n_cols(self):
        return self.R.n_cols


def _check_method(method):
    if method not in _METHODS:
        raise InvalidInputError(
            f"`method` must be one of {_METHODS}, got {method!r}")


# ====================================================================== Alg 1
def _reduce_reference(matrix, track_v):
    n_rows, n_cols = matrix.n_rows, matrix.n_cols
    r_cols = []
    v_cols = []
    low = np.full(n_cols, -1, dtype=np.int64)
    pivot_of_row = np.full(n_rows, -1, dtype=np.int64)
    for j in range(n_cols):
        col = set(matrix.column(j).tolist())
        v = {j}
        while col:
            k = int(pivot_of_row[max(col)])
            if k == -1:
                break
            col ^= r_cols[k]
            if track_v:
                v ^= v_cols[k]
        r_cols.append(col)
        v_cols.append(v)
        if col:
            low[j] = max(col)
            pivot_of_row[low[j]] = j
    R = Z2Matrix.from_columns([sorted(c) for c in r_cols], n_rows)
    V = Z2Matrix.from_columns([sorted(c) for c in v_cols], n_cols) if track_v else None
    return Reduction(R, V, low, pivot_of_row)


def reduce_boundary_matrix(matrix, *, track_v=False, method="fast"):
    """Algorithm 1: reduce a Z/2 matrix by left-to-right column additions.

    For j = 0, 1, ...: while column ``R_j`` is non-zero and some column
    ``R_k`` with k < j has the same low, add ``R_k`` to ``R_j`` (and ``V_k``
    to ``V_j``). At the end the lows of the non-zero columns are distinct.
    ("low" = largest row index of a column; PHAT calls it the *pivot*.)

    Parameters
    ----------
    matrix : Z2Matrix
        Shape ``(n_rows, n_cols)``, e.g. from :func:`boundary_matrix`.
    track_v : bool, default False
        Also return V with ``R = matrix @ V`` over Z/2 (needed by
        Algorithms 3 and 4).
    method : {"fast", "reference"}
        The C++ engine, or plain Python on sets. Both make the same additions
        in the same order and return identical arrays.

    Returns
    -------
    Reduction
        Frozen dataclass ``(R, V, low, pivot_of_row)``.

    Notes
    -----
    No clearing/twist: it needs the reduction of the next boundary matrix,
    which a single-matrix interface does not have, and V must stay exact.
    Worst case O(n_cols^3); on the complexes of this project fill-in is low.

    References
    ----------
    D. Cohen-Steiner, A. Lieutier, J. Vuillamy, *Lexicographic optimal
    homologous chains and applications to point cloud triangulations*,
    SoCG 2020, Algorithm 1.

    Examples
    --------
    >>> from lexfilter.core._z2 import Z2Matrix
    >>> red = reduce_boundary_matrix(Z2Matrix.from_columns([[0, 1], [0, 1]], 2),
    ...                              track_v=True)
    >>> red.low.tolist(), red.V.column(1).tolist()
    ([1, -1], [0, 1])
    """
    _check_method(method)
    if not isinstance(matrix, Z2Matrix):
        raise InvalidInputError(
            f"`matrix` must be a Z2Matrix, got {type(matrix).__name__}")
    if method == "reference":
        return _reduce_reference(matrix, bool(track_v))
    from .. import _engine

    r_ptr, r_ind, v_ptr, v_ind, low, pivot_of_row = _engine.reduce_columns(
        matrix.indptr, matrix.indices, matrix.n_rows, bool(track_v))
    R = Z2Matrix._trusted(r_ptr, r_ind, matrix.n_rows)
    V = Z2Matrix._trusted(v_ptr, v_ind, matrix.n_cols) if track_v else None
    return Reduction(R, V, low, pivot_of_row)


# ================================================================ Alg 2, 3, 4
def _sweep_reference(mask, pivot, A, B, acc, strict):
    support = set(np.flatnonzero(mask).tolist())
    acc_set = set(np.flatnonzero(acc).tolist()) if B is not None else None
    fail = -1
    for i in range(mask.size - 1, -1, -1):
        if i not in support:
            continue
        k = int(pivot[i])
        if k == -1:
            if strict:
                fail = i
                break
            continue
        support ^= set(A.column(k).tolist())
        if B is not None:
            acc_set ^= set(B.column(k).tolist())
    mask[:] = False
    mask[sorted(support)] = True
    if B is not None:
        acc[:] = False
        acc[sorted(acc_set)] = True
    return fail


def _sweep(mask, pivot, A, B, acc, strict, method):
    """Top-down sweep: for i = n-1..0, if mask[i]: k = pivot[i]; add column A_k
    to mask (and B_k to acc); if k == -1, skip or (strict) stop. Column A_k
    must have low i. ``mask`` and ``acc`` are updated in place; returns -1 on
    success, else the row where a strict sweep failed."""
    _check_method(method)
    if method == "reference":
        return _sweep_reference(mask, pivot, A, B, acc, strict)
    from .. import _engine

    use_b = B is not None
    new_mask, new_acc, fail = _engine.sweep_columns(
        mask, np.asarray(pivot, dtype=np.int64), A.indptr, A.indices,
        B.indptr if use_b else None, B.indices if use_b else None,
        acc if use_b else None, bool(strict))
    mask[:] = new_mask
    if use_b:
        acc[:] = new_acc
    return int(fail)


def _check_mask(chain, n, name, what):
    arr = np.asarray(chain)
    if arr.dtype != bool or arr.shape != (n,):
        raise InvalidInputError(
            f"`{name}` must be a boolean mask of shape ({n},) over the {what}, "
            f"got dtype {arr.dtype} and shape {arr.shape}")
    return np.array(arr, dtype=bool, copy=True)


def _check_reduction(reduction, need_v):
    if not isinstance(reduction, Reduction):
        raise InvalidInputError(
            f"`reduction` must be a Reduction, got {type(reduction).__name__}")
    if need_v and reduction.V is None:
        raise InvalidInputError(
            "`reduction` has no V: call reduce_boundary_matrix(..., track_v=True)")


def total_reduction(chain, reduction, *, method="fast"):
    """Algorithm 2: the lex-min chain homologous to `chain`.

    For i from the largest row down to the smallest: if ``chain[i]`` is set
    and some column ``R_k`` has low ``i`` ("pivot" in PHAT's words), add
    ``R_k`` to the chain.

    Parameters
    ----------
    chain : (n_rows,) bool
        A d-chain as a mask over the rows of the reduced ∂_{d+1}, i.e. over
        the d-simplices *in rank order* (row 0 = smallest simplex).
    reduction : Reduction
        Of ∂_{d+1} with rows in the total order (``track_v`` not needed).
    method : {"fast", "reference"}

    Returns
    -------
    (n_rows,) bool
        The lex-minimal chain homologous to `chain` (mask over rows).

    Notes
    -----
    The non-zero ``R_k`` form a basis of the boundaries in echelon form
    (distinct lows); the sweep clears every row that is a low, and the only
    chain of ``chain + im ∂`` vanishing on all lows is the lex-minimal one.

    References
    ----------
    Cohen-Steiner, Lieutier, Vuillamy, SoCG 2020, Algorithm 2.
    """
    _check_reduction(reduction, False)
    mask = _check_mask(chain, reduction.n_rows, "chain", "rows (rank order)")
    _sweep(mask, reduction.pivot_of_row, reduction.R, None, None, False, method)
    return mask


def find_chain_with_boundary(cycle, reduction, *, method="fast"):
    """Algorithm 4: some d-chain Γ0 with ∂Γ0 = `cycle`, or NotABoundaryError.

    Reduce `cycle` from the top down by the columns of R, adding the matching
    V columns to Γ0; if a remaining low has no pivot column, the cycle is not
    a boundary. ("low" = largest row index; PHAT says *pivot*.)

    Parameters
    ----------
    cycle : (n_rows,) bool
        A (d-1)-chain as a mask over the rows of ∂_d.
    reduction : Reduction
        Of ∂_d, computed with ``track_v=True`` (any row and column order).
    method : {"fast", "reference"}

    Returns
    -------
    (n_cols,) bool
        Γ0 as a mask over the columns (d-simplices) with ∂Γ0 = `cycle`.

    Raises
    ------
    NotABoundaryError
        If `cycle` is not the boundary of any d-chain of the complex.

    References
    ----------
    Cohen-Steiner, Lieutier, Vuillamy, SoCG 2020, Algorithm 4.
    """
    _check_reduction(reduction, True)
    mask = _check_mask(cycle, reduction.n_rows, "cycle", "rows")
    gamma = np.zeros(reduction.n_cols, dtype=bool)
    fail = _sweep(mask, reduction.pivot_of_row, reduction.R, reduction.V, gamma,
                  True, method)
    if fail != -1:
        raise NotABoundaryError(
            f"`cycle` is not a boundary in this complex: after reduction row {fail} "
            f"remains and no column of R has it as its low")
    return gamma


def minimal_chain_with_boundary(chain, reduction, *, method="fast"):
    """Algorithm 3: the lex-min d-chain with the same boundary as `chain`.

    The reduction is of ∂_d whose *columns* are the d-simplices in the total
    order (column j = j-th smallest). Every V_j with R_j = 0 is a d-cycle
    with low(V_j) = j ("low" = largest index; PHAT says *pivot*), and these
    span all d-cycles. Walk i from the top down and add V_i whenever
    ``chain[i]`` is set and R_i = 0.

    Parameters
    ----------
    chain : (n_cols,) bool
        A d-chain as a mask over the columns (d-simplices in rank order).
    reduction : Reduction
        Of ∂_d with columns in the total order, ``track_v=True``.
    method : {"fast", "reference"}

    Returns
    -------
    (n_cols,) bool
        The lex-minimal chain Γ with ∂Γ = ∂(chain) (mask over columns).

    References
    ----------
    Cohen-Steiner, Lieutier, Vuillamy, SoCG 2020, Algorithm 3.
    """
    _check_reduction(reduction, True)
    mask = _check_mask(chain, reduction.n_cols, "chain", "columns (rank order)")
    cycle_at = np.where(reduction.low == -1, np.arange(reduction.n_cols), -1)
    _sweep(mask, cycle_at, reduction.V, None, None, False, method)
    return mask
