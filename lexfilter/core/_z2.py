"""One sparse Z/2 column store, and the boundary matrix of a simplicial complex.

A :class:`Z2Matrix` is a list of columns over Z/2, each column the sorted
ascending ``int64`` array of the rows where it is 1. It is stored once as a
compressed-sparse-column pair ``(indptr, indices)`` (column ``j`` is
``indices[indptr[j]:indptr[j + 1]]``), which is what the compiled reductions
read and write; :attr:`Z2Matrix.columns` gives the list-of-arrays view.
Adding two columns over Z/2 is the symmetric difference of their row sets
(:func:`add_columns`).

The rows of a :func:`boundary_matrix` are the d-simplices placed at their
*rank* in a total order (row 0 = smallest), so the "low" of a column (its
largest row index) is its largest face in that order.
"""

import numpy as np

from .._errors import InvalidInputError

__all__ = ["Z2Matrix", "add_columns", "boundary_matrix", "simplex_codes"]


class Z2Matrix:
    """A sparse matrix over Z/2 stored by columns.

    Parameters
    ----------
    indptr : (n_cols + 1,) int64
        Column ``j`` occupies ``indices[indptr[j]:indptr[j + 1]]``.
    indices : (nnz,) int64
        Row indices, strictly increasing inside each column.
    n_rows : int

    Notes
    -----
    Use :meth:`from_columns` or :meth:`from_csc` to build one; both check
    that every column is strictly increasing and inside ``range(n_rows)``.
    The arrays are made read-only: a ``Z2Matrix`` is a value.
    """

    __slots__ = ("indptr", "indices", "n_rows", "_columns")

    def __init__(self, indptr, indices, n_rows):
        self.indptr = indptr
        self.indices = indices
        self.n_rows = int(n_rows)
        self._columns = None
        self.indptr.setflags(write=False)
        self.indices.setflags(write=False)

    # ------------------------------------------------------------ builders
    @classmethod
    def from_columns(cls, cols, n_rows):
        """Build from a sequence of columns (each an iterable of row indices).

        Each column is sorted; a row listed twice in one column is an error
        (over Z/2 it would cancel, which is almost surely a mistake).
        """
        arrays = [np.sort(np.asarray(c, dtype=np.int64).reshape(-1)) for c in cols]
        indptr = np.zeros(len(arrays) + 1, dtype=np.int64)
        if arrays:
            indptr[1:] = np.cumsum([a.size for a in arrays])
            indices = np.concatenate(arrays) if indptr[-1] else np.zeros(0, np.int64)
        else:
            indices = np.zeros(0, dtype=np.int64)
        return cls.from_csc(indptr, indices, n_rows)

    @classmethod
    def from_csc(cls, indptr, indices, n_rows):
        """Build from CSC arrays; row indices must increase inside each column."""
        indptr = np.ascontiguousarray(indptr, dtype=np.int64).copy()
        indices = np.ascontiguousarray(indices, dtype=np.int64).copy()
        n_rows = int(n_rows)
        if indptr.ndim != 1 or indptr.size < 1 or indptr[0] != 0 \
                or indptr[-1] != indices.size or np.any(np.diff(indptr) < 0):
            raise InvalidInputError(
                f"`indptr` (shape {indptr.shape}) is not a valid CSC pointer array "
                f"for {indices.size} indices")
        if indices.size:
            if indices.min() < 0 or indices.max() >= n_rows:
                raise InvalidInputError(
                    f"`indices` has a row outside range({n_rows})")
            step_ok = np.ones(indices.size, dtype=bool)
            step_ok[1:] = indices[1:] > indices[:-1]
            step_ok[indptr[:-1][np.diff(indptr) > 0]] = True  # column starts
            if not step_ok.all():
                raise InvalidInputError(
                    "`indices` must be strictly increasing inside each column")
        return cls(indptr, indices, n_rows)

    @classmethod
    def _trusted(cls, indptr, indices, n_rows):
        """Wrap arrays known to be valid (from our own kernels) without copying."""
        return cls(np.ascontiguousarray(indptr, dtype=np.int64),
                   np.ascontiguousarray(indices, dtype=np.int64), n_rows)

    # ------------------------------------------------------------ access
    @property
    def n_cols(self):
        """Number of columns."""
        return self.indptr.size - 1

    @property
    def shape(self):
        """``(n_rows, n_cols)``."""
        return (self.n_rows, self.n_cols)

    @property
    def nnz(self):
        """Number of non-zero entries."""
        return int(self.indices.size)

    def column(self, j):
        """Column ``j`` as a sorted int64 array of row indices (read-only view)."""
        if not -self.n_cols <= j < self.n_cols:
            raise IndexError(f"column {j} out of range for {self.n_cols} columns")
        j %= self.n_cols
        return self.indices[self.indptr[j]:self.indptr[j + 1]]

    @property
    def columns(self):
        """All columns as a list of sorted int64 arrays (read-only views)."""
        if self._columns is None:
            ip, ind = self.indptr, self.indices
            self._columns = [ind[ip[j]:ip[j + 1]] for j in range(self.n_cols)]
        return self._columns

    def lows(self):
        """``low(j)`` = largest row index of column ``j``, -1 for a zero column.

        "low" is what PHAT and most persistence codes call the *pivot*.
        """
        low = np.full(self.n_cols, -1, dtype=np.int64)
        nonzero = self.indptr[1:] > self.indptr[:-1]
        low[nonzero] = self.indices[self.indptr[1:][nonzero] - 1]
        return low

    def to_dense(self):
        """The ``(n_rows, n_cols)`` bool matrix (for tests and small examples)."""
        out = np.zeros((self.n_rows, self.n_cols), dtype=bool)
        cols = np.repeat(np.arange(self.n_cols), np.diff(self.indptr))
        out[self.indices, cols] = True
        return out

    def __eq__(self, other):
        if not isinstance(other, Z2Matrix):
            return NotImplemented
        return (self.n_rows == other.n_rows
                and np.array_equal(self.indptr, other.indptr)
                and np.array_equal(self.indices, other.indices))

    __hash__ = None

    def __repr__(self):
        return f"Z2Matrix(n_rows={self.n_rows}, n_cols={self.n_cols}, nnz={self.nnz})"


def add_columns(a, b):
    """Sum over Z/2 of two columns: the sorted symmetric difference.

    Parameters
    ----------
    a, b : (p,), (q,) int64, sorted ascending without repeats

    Returns
    -------
    (r,) int64, sorted ascending
    """
    a = np.asarray(a, dtype=np.int64)
    b = np.asarray(b, dtype=np.int64)
    return np.setxor1d(a, b, assume_unique=True).astype(np.int64, copy=False)


# ------------------------------------------------------------------ codes
def simplex_codes(*arrays):
    """Consistent int64 codes of sorted vertex tuples, one array per argument.

    Every argument is an ``(n_i, w)`` int64 array whose rows are sorted
    ascending; equal rows (across all arguments) get equal codes and the code
    order is the lexicographic order of the tuples. With ``b`` = largest
    vertex + 1 the code is the base-``b`` number of the tuple when ``b**w``
    fits into 63 bits; otherwise tuples are ranked one column at a time
    (exact, still vectorised).

    Returns
    -------
    tuple of (n_i,) int64 arrays
    """
    arrays = [np.asarray(a, dtype=np.int64) for a in arrays]
    w = arrays[0].shape[1]
    sizes = [a.shape[0] for a in arrays]
    allrows = np.concatenate(arrays, axis=0) if len(arrays) > 1 else arrays[0]
    if allrows.shape[0] == 0 or w == 0:
        return tuple(np.zeros(n, dtype=np.int64) for n in sizes)
    base = int(allrows.max()) + 1
    if base ** w < 2 ** 63:
        code = np.zeros(allrows.shape[0], dtype=np.int64)
        for c in range(w):
            code *= base
            code += allrows[:, c]
    else:
        # rank the prefix, then append one column: rank < N, so rank * base + x
        # fits when N * base does; otherwise rank the (prefix rank, column)
        # pairs themselves (exact for any vertex ids)
        code = allrows[:, 0].copy()
        for c in range(1, w):
            _, code = np.unique(code, return_inverse=True)
            code = code.astype(np.int64).reshape(-1)
            if (int(code.max()) + 1) * base < 2 ** 63:
                code = code * base + allrows[:, c]
            else:
                _, code = np.unique(np.stack([code, allrows[:, c]], axis=1), axis=0,
                                    return_inverse=True)
                code = code.astype(np.int64).reshape(-1)
    return tuple(np.split(code, np.cumsum(sizes)[:-1]))


def _faces_of(simplices):
    """The d+1 facets of each row of a sorted (k, d+1) array: (k, d+1, d), facet i omits vertex i."""
    k, w = simplices.shape
    faces = np.empty((k, w, w - 1), dtype=np.int64)
    for i in range(w):
        faces[:, i, :] = np.delete(simplices, i, axis=1)
    return faces


def facet_indices(row_simplices, col_simplices, *, col_name="col_simplices",
                  row_name="row_simplices"):
    """Index into `row_simplices` of every facet of every column simplex.

    Parameters
    ----------
    row_simplices : (m, d) int64
        Distinct simplices (vertex order inside a row is irrelevant).
    col_simplices : (k, d + 1) int64

    Returns
    -------
    (k, d + 1) int64
        Entry ``[j, i]`` is the row of the facet of column ``j`` without its
        ``i``-th smallest vertex.

    Raises
    ------
    InvalidInputError
        If some facet is not among `row_simplices` (the input is not a
        complex), or `row_simplices` has a repeated simplex.
    """
    rows = np.sort(np.asarray(row_simplices, dtype=np.int64), axis=1)
    cols = np.sort(np.asarray(col_simplices, dtype=np.int64), axis=1)
    k, w = cols.shape
    if rows.shape[1] != w - 1:
        raise InvalidInputError(
            f"`{col_name}` (shape {cols.shape}) must have one more vertex per simplex "
            f"than `{row_name}` (shape {rows.shape})")
    faces = _faces_of(cols).reshape(k * w, w - 1)
    row_code, face_code = simplex_codes(rows, faces)
    sorter = np.argsort(row_code, kind="stable")
    sorted_codes = row_code[sorter]
    if sorted_codes.size > 1:
        dup = np.flatnonzero(sorted_codes[1:] == sorted_codes[:-1])
        if dup.size:
            i = int(sorter[dup[0] + 1])
            raise InvalidInputError(
                f"`{row_name}` lists simplex {rows[i].tolist()} more than once")
    pos = np.searchsorted(sorted_codes, face_code)
    pos_c = np.minimum(pos, max(sorted_codes.size - 1, 0))
    found = (pos < sorted_codes.size) & (sorted_codes[pos_c] == face_code) \
        if sorted_codes.size else np.zeros(face_code.size, dtype=bool)
    if not found.all():
        bad = int(np.flatnonzero(~found)[0])
        raise InvalidInputError(
            f"`{col_name}` is not part of a simplicial complex with `{row_name}`: "
            f"simplex {cols[bad // w].tolist()} has face {faces[bad].tolist()}, "
            f"which is not in `{row_name}`")
    return sorter[pos_c].reshape(k, w)


def boundary_matrix(row_simplices, col_simplices, row_order):
    """The Z/2 boundary matrix with rows at their rank in a total order.

    Parameters
    ----------
    row_simplices : (m, d) int64
        The (d-1)-simplices, distinct.
    col_simplices : (k, d + 1) int64
        The d-simplices; column ``j`` of the result is ``col_simplices[j]``.
    row_order : (m,) int64
        Indices of `row_simplices` from smallest to largest (what
        ``np.argsort`` returns). Row ``r`` of the matrix is
        ``row_simplices[row_order[r]]``, so a column's *low* (largest row) is
        its largest face.

    Returns
    -------
    Z2Matrix
        Shape ``(m, k)``, ``d + 1`` entries per column.

    Raises
    ------
    InvalidInputError
        Naming `col_simplices` if a face of some column simplex is not among
        `row_simplices` (the input is not a complex).

    Notes
    -----
    Face look-up is vectorised: sorted vertex tuples are encoded as int64
    codes (:func:`simplex_codes`) and found with ``np.searchsorted``.

    Examples
    --------
    >>> bm = boundary_matrix([[0, 1], [1, 2], [0, 2]], [[0, 1, 2]], [2, 0, 1])
    >>> bm.column(0).tolist()
    [0, 1, 2]
    """
    rows = np.asarray(row_simplices, dtype=np.int64)
    cols = np.asarray(col_simplices, dtype=np.int64)
    order = np.asarray(row_order, dtype=np.int64)
    m = rows.shape[0]
    if order.shape != (m,):
        raise InvalidInputError(
            f"`row_order` must have shape ({m},), got {order.shape}")
    rank = np.empty(m, dtype=np.int64)
    rank[order] = np.arange(m, dtype=np.int64)
    if cols.shape[0] == 0:
        return Z2Matrix._trusted(np.zeros(1, np.int64), np.zeros(0, np.int64), m)
    fidx = facet_indices(rows, cols)
    return boundary_from_facets(rank[fidx], m)


def boundary_from_facets(facet_rows, n_rows):
    """Z2Matrix whose column ``j`` is the set ``facet_rows[j]`` (distinct entries)."""
    ent = np.sort(np.asarray(facet_rows, dtype=np.int64), axis=1)
    k, w = ent.shape
    indptr = np.arange(0, (k + 1) * w, w, dtype=np.int64)
    return Z2Matrix._trusted(indptr, ent.reshape(-1), n_rows)
