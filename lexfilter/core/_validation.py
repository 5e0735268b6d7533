"""Input validation shared by the core entry points.

Each public function calls the ``_validate_*`` helpers it needs; they convert
dtype/contiguity once and raise :class:`~lexfilter.InvalidInputError` with a
message naming the argument.
"""

import numpy as np

from .._errors import InvalidInputError


def as_index_array(value, name, *, ndim=1, width=None, upper=None, allow_empty=True):
    """Return `value` as a C-contiguous int64 array of indices in [0, upper).

    Raises InvalidInputError naming `name` for non-integers, wrong shape,
    negative or out-of-range entries.
    """
    try:
        arr = np.asarray(value)
    except Exception as exc:  # ragged lists and the like
        raise InvalidInputError(f"`{name}` could not be read as an array: {exc}") from None
    if arr.size == 0:
        if arr.ndim != ndim:  # e.g. [] for an (m, k) argument: keep the known width
            arr = arr.reshape((0,) * (ndim - 1) + ((0,) if width is None else (width,))) \
                if ndim > 1 else arr.reshape(0)
        if not allow_empty:
            raise InvalidInputError(f"`{name}` is empty")
    if arr.dtype == bool or not (np.issubdtype(arr.dtype, np.integer) or arr.size == 0):
        if np.issubdtype(arr.dtype, np.floating) and arr.size and np.all(np.isfinite(arr)) \
                and np.all(arr == np.round(arr)):
            pass  # integral floats (e.g. from a text file) are accepted
        else:
            raise InvalidInputError(
                f"`{name}` must hold integer indices, got dtype {arr.dtype}")
    if arr.ndim != ndim:
        raise InvalidInputError(
            f"`{name}` must be {ndim}-dimensional, got shape {arr.shape}")
    if width is not None and arr.shape[-1] != width:
        raise InvalidInputError(
            f"`{name}` must have shape (m, {width}), got shape {arr.shape}")
    arr = np.ascontiguousarray(arr, dtype=np.int64)
    if arr.size:
        if arr.min() < 0:
            raise InvalidInputError(f"`{name}` has a negative index ({arr.min()})")
        if upper is not None and arr.max() >= upper:
            raise InvalidInputError(
                f"`{name}` has index {arr.max()}, out of range for size {upper}")
    return arr


def as_simplices(value, name, *, min_vertices=1, allow_empty=False):
    """Return `value` as an (m, k) int64 array of simplices with distinct vertices."""
    arr = np.asarray(value) if not isinstance(value, np.ndarray) else value
    if arr.ndim != 2:
        raise InvalidInputError(
            f"`{name}` must be a 2-dimensional (m, k) array of vertex indices, "
            f"got shape {np.shape(arr)}")
    arr = as_index_array(arr, name, ndim=2, allow_empty=allow_empty)
    if arr.shape[1] < min_vertices:
        raise InvalidInputError(
            f"`{name}` simplices need at least {min_vertices} vertices, got {arr.shape[1]}")
    if arr.shape[0] == 0 and not allow_empty:
        raise InvalidInputError(f"`{name}` is empty")
    if arr.shape[0]:
        s = np.sort(arr, axis=1)
        bad = np.nonzero(np.any(s[:, 1:] == s[:, :-1], axis=1))[0]
        if bad.size:
            raise InvalidInputError(
                f"`{name}` is not simplicial: simplex {bad[0]} {arr[bad[0]].tolist()} "
                f"repeats a vertex")
    return arr


def as_order(value, m, name="order"):
    """Return `value` as an int64 permutation of range(m) (smallest first)."""
    arr = as_index_array(value, name, ndim=1, upper=max(m, 0))
    if arr.shape[0] != m:
        raise InvalidInputError(
            f"`{name}` must rank all {m} simplices, got length {arr.shape[0]}")
    seen = np.zeros(m, dtype=bool)
    seen[arr] = True
    if not seen.all():
        raise InvalidInputError(
            f"`{name}` is not a permutation of range({m}): index "
            f"{int(np.flatnonzero(~seen)[0])} is missing")
    return arr


def as_chain_mask(value, m, name="chain"):
    """Return a chain given as a boolean mask of length m or an index array as a mask."""
    arr = np.asarray(value)
    if arr.dtype == bool:
        if arr.shape != (m,):
            raise InvalidInputError(
                f"`{name}` as a boolean mask must have shape ({m},), got {arr.shape}")
        return arr.copy()
    idx = as_index_array(arr, name, ndim=1, upper=m)
    mask = np.zeros(m, dtype=bool)
    # over Z/2 an index listed twice cancels; that is almost surely a mistake
    if np.unique(idx).size != idx.size:
        raise InvalidInputError(f"`{name}` lists a simplex index more than once")
    mask[idx] = True
    return mask


def as_points(value, name="points", *, dims=(3,), min_points=1):
    """Return `value` as a finite (n, d) float64 C-contiguous array."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"`{name}` could not be read as float coordinates: {exc}") from None
    if arr.ndim != 2 or arr.shape[1] not in dims:
        want = " or ".join(f"(n, {d})" for d in dims)
        raise InvalidInputError(f"`{name}` must have shape {want}, got {arr.shape}")
    if arr.shape[0] < min_points:
        raise InvalidInputError(
            f"`{name}` needs at least {min_points} points, got {arr.shape[0]}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise InvalidInputError(
            f"`{name}` has {int(bad.sum())} point(s) with NaN or infinite coordinates "
            f"(first: row {int(np.flatnonzero(bad)[0])})")
    return np.ascontiguousarray(arr)
