"""Input validation shared by the core entry points.

Each public function calls the ``_validate_*`` helpers it needs; they convert
dtype/contiguity once and raise :class:`~lexfilter.InvalidInputError` with a
message naming the argument.
"""

import math
import numbers

import numpy as np

from .._errors import InvalidInputError

#: Largest accepted absolute coordinate. The triangle order squares and
#: multiplies edge vectors (circumradius ~ L**3 / L**2, |cross|**2 ~ L**4), so
#: coordinates far beyond this overflow float64 (1e308) and give inf/NaN keys.
MAX_COORDINATE = 1e50


def as_array(value, name, dtype=None):
    """``np.asarray(value, dtype)`` raising InvalidInputError naming `name`.

    Ragged nested lists, generators, dicts and the like fail inside NumPy
    with a ValueError/TypeError that does not say which argument was bad.
    """
    if value is None:
        raise InvalidInputError(f"`{name}` is None; give an array")
    if isinstance(value, (dict, set, frozenset, str, bytes)) or (
            not isinstance(value, np.ndarray) and hasattr(value, "__next__")):
        raise InvalidInputError(
            f"`{name}` must be an array or a list of numbers, got {type(value).__name__}")
    try:
        return np.asarray(value) if dtype is None else np.asarray(value, dtype=dtype)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidInputError(
            f"`{name}` could not be read as a rectangular numeric array "
            f"(ragged nested lists or non-numbers?): {exc}") from None


def as_real(value, name, *, low=None, high=None, low_open=False):
    """Return `value` as a finite Python float in [low, high] (or (low, high])."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.floating,
                                                                     np.integer)):
        raise InvalidInputError(
            f"`{name}` must be a real number, got {type(value).__name__} {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise InvalidInputError(f"`{name}` must be finite, got {x}")
    if low is not None and (x < low or (low_open and x == low)):
        raise InvalidInputError(
            f"`{name}` must be {'>' if low_open else '>='} {low:g}, got {x:g}")
    if high is not None and x > high:
        raise InvalidInputError(f"`{name}` must be <= {high:g}, got {x:g}")
    return x


def as_flag(value, name):
    """Return `value` as a bool; only True/False (NumPy bools, 0 and 1 too)."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)) and value in (0, 1):
        return bool(value)
    raise InvalidInputError(f"`{name}` must be True or False, got {value!r}")


def as_index_array(value, name, *, ndim=1, width=None, upper=None, allow_empty=True,
                   keep_int32=False, check_range=True):
    """Return `value` as a C-contiguous int64 array of indices in [0, upper).

    With ``keep_int32``, an int32 array stays int32 (not copied when already
    C-contiguous): the pipelines' dual graphs are int32, and a copy of their
    edges would cost hundreds of megabytes. With ``check_range=False`` the
    entries are not compared with 0 and `upper`: for arguments handed to an
    engine pass that checks every index as it reads it, with these messages.

    Raises InvalidInputError naming `name` for non-integers, wrong shape,
    negative or out-of-range entries.
    """
    arr = as_array(value, name)
    if arr.size == 0:
        if arr.ndim != ndim:  # e.g. [] for an (m, k) argument: keep the known width
            arr = arr.reshape((0,) * (ndim - 1) + ((0,) if width is None else (width,))) \
                if ndim > 1 else arr.reshape(0)
        if not allow_empty:
            raise InvalidInputError(f"`{name}` is empty")
    if arr.dtype == bool or not (np.issubdtype(arr.dtype, np.integer) or arr.size == 0):
        if np.issubdtype(arr.dtype, np.floating) and arr.size and np.all(np.isfinite(arr)) \
                and np.all(arr == np.round(arr)):
            if np.abs(arr).max() >= 2.0 ** 62:  # would wrap around in the int64 cast
                raise InvalidInputError(
                    f"`{name}` has index {float(np.abs(arr).max()):g}, beyond the int64 range")
            # integral floats (e.g. from a text file) are accepted
        else:
            raise InvalidInputError(
                f"`{name}` must hold integer indices, got dtype {arr.dtype}")
    if arr.ndim != ndim:
        raise InvalidInputError(
            f"`{name}` must be {ndim}-dimensional, got shape {arr.shape}")
    if width is not None and arr.shape[-1] != width:
        raise InvalidInputError(
            f"`{name}` must have shape (m, {width}), got shape {arr.shape}")
    # empty arrays of any dtype (e.g. complex) become int64 without a cast
    dtype = np.int32 if keep_int32 and arr.dtype == np.int32 else np.int64
    arr = np.ascontiguousarray(arr, dtype=dtype) if arr.size else np.zeros(arr.shape, np.int64)
    if arr.size and check_range:
        if arr.min() < 0:
            raise InvalidInputError(f"`{name}` has a negative index ({arr.min()})")
        if upper is not None and arr.max() >= upper:
            raise InvalidInputError(
                f"`{name}` has index {arr.max()}, out of range for size {upper}")
    return arr


def as_simplices(value, name, *, min_vertices=1, allow_empty=False):
    """Return `value` as an (m, k) int64 array of simplices with distinct vertices."""
    arr = as_array(value, name)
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


def as_order(value, m, name="order", *, check_permutation=True):
    """Return `value` as an int64 permutation of range(m) (smallest first).

    With ``check_permutation=False``: only the dtype, shape and length are
    checked, an int32 array stays int32, and the entries are left to an
    engine pass that checks them as it reads them (same messages).
    """
    arr = as_index_array(value, name, ndim=1, upper=max(m, 0),
                         keep_int32=not check_permutation, check_range=check_permutation)
    if arr.shape[0] != m:
        raise InvalidInputError(
            f"`{name}` must rank all {m} simplices, got length {arr.shape[0]}")
    if not check_permutation:
        return arr
    seen = np.zeros(m, dtype=bool)
    seen[arr] = True
    if not seen.all():
        raise InvalidInputError(
            f"`{name}` is not a permutation of range({m}): index "
            f"{int(np.flatnonzero(~seen)[0])} is missing")
    return arr


def as_chain_mask(value, m, name="chain"):
    """Return a chain given as a boolean mask of length m or an index array as a mask."""
    arr = as_array(value, name)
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
    """Return `value` as a finite (n, d) float64 C-contiguous array.

    Always a new array when `value` is not already float64 and C-contiguous;
    never written to. Accepted: any real integer or floating dtype (int32,
    float32, ...), lists, object arrays of real numbers. Refused: bool,
    complex (NumPy would drop the imaginary part), strings, NaN/inf and
    coordinates beyond ``MAX_COORDINATE``.
    """
    raw = as_array(value, name)
    if raw.dtype.kind in "bcUSVMm":
        what = {"b": "bool", "c": "complex", "U": "string", "S": "bytes"}.get(
            raw.dtype.kind, str(raw.dtype))
        raise InvalidInputError(
            f"`{name}` must hold float coordinates (real numbers), got {what} dtype {raw.dtype}")
    if raw.dtype.kind == "O" and raw.size and any(
            isinstance(x, (bool, np.bool_, complex, np.complexfloating, str, bytes))
            for x in raw.ravel()):
        raise InvalidInputError(
            f"`{name}` is an object array holding non-real values (bool, complex, str); "
            f"give real coordinates")
    try:
        arr = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidInputError(f"`{name}` could not be read as float coordinates: {exc}") from None
    if arr.ndim != 2 or arr.shape[1] not in dims:
        want = " or ".join(f"(n, {d})" for d in dims)
        raise InvalidInputError(f"`{name}` must have shape {want}, got {arr.shape}")
    if arr.shape[0] < min_points:
        raise InvalidInputError(
            f"`{name}` needs at least {min_points} points, got {arr.shape[0]}")
    # whole-array checks first; the per-row ones (ten times slower: 70 ms at
    # 1M points) only to name the bad rows
    if not np.isfinite(arr).all():
        bad = ~np.isfinite(arr).all(axis=1)
        raise InvalidInputError(
            f"`{name}` has {int(bad.sum())} point(s) with NaN or infinite coordinates "
            f"(first: row {int(np.flatnonzero(bad)[0])})")
    if arr.size and (arr.max() > MAX_COORDINATE or arr.min() < -MAX_COORDINATE):
        big = np.abs(arr).max(axis=1) > MAX_COORDINATE
        i = int(np.flatnonzero(big)[0])
        raise InvalidInputError(
            f"`{name}` has {int(big.sum())} point(s) with a coordinate beyond "
            f"±{MAX_COORDINATE:g} (first: row {i}, {arr[i].tolist()}); squared distances "
            f"would overflow: rescale the cloud")
    return np.ascontiguousarray(arr)


def as_vertex_count(value, name):
    """A graph's number of vertices: an integer in [1, 2**31 - 1) (int32 union-find indices)."""
    import operator

    try:
        n = operator.index(value)
    except TypeError:
        raise InvalidInputError(
            f"`{name}` must be an integer, got {type(value).__name__}") from None
    if n < 1:
        raise InvalidInputError(f"`{name}` must be at least 1, got {n}")
    if n >= 2**31 - 1:
        raise InvalidInputError(f"`{name}` = {n} exceeds the int32 index range")
    return n
