"""Tiny compiled helpers shared by the kernels of several modules."""

import os
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

__all__ = ["sort3", "argsort_nonnegative", "thread_count", "in_threads"]

_MIN_ROWS_PER_THREAD = 200_000  # below this a thread costs more than it saves


def thread_count():
    """Threads for the row-parallel kernels: ``LEXFILTER_THREADS``, else the usable cores."""
    env = os.environ.get("LEXFILTER_THREADS", "").strip()
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            from .._errors import InvalidInputError
            raise InvalidInputError(
                f"LEXFILTER_THREADS must be a positive integer, got {env!r}") from None
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def in_threads(kernel, n, *args):
    """Run ``kernel(lo, hi, *args)`` over ``[0, n)`` split in contiguous blocks, one per thread.

    For kernels compiled with ``nogil=True`` whose rows are independent
    (each writes only its own rows): the result is bit-identical to one
    serial call. Plain threads rather than numba's ``parallel=True``: no
    threading-layer choice imposed on the user's numba (the TBB layer needs
    a newer TBB than Debian's, workqueue is not thread-safe), no OpenMP
    spin-waiting, and safe when called from several threads (viewer, Dask).
    """
    k = min(thread_count(), max(1, n // _MIN_ROWS_PER_THREAD))
    if k == 1:
        kernel(0, n, *args)
        return
    bounds = [n * i // k for i in range(k + 1)]
    with ThreadPoolExecutor(k) as pool:
        for f in [pool.submit(kernel, bounds[i], bounds[i + 1], *args) for i in range(k)]:
            f.result()  # re-raises a kernel's exception here


@numba.njit(cache=True, inline="always")
def sort3(a, b, c):
    """The three values in ascending order (a sorting network of three swaps)."""
    if a > b:
        a, b = b, a
    if b > c:
        b, c = c, b
    if a > b:
        a, b = b, a
    return a, b, c


@numba.njit(cache=True, nogil=True)
def _pack(lo, hi, bits, index_bits, out):
    """``out[i]`` = the value's bits without the sign bit, low bits replaced by i."""
    mask = (np.uint64(1) << np.uint64(index_bits)) - np.uint64(1)
    for i in range(lo, hi):
        out[i] = ((bits[i] << np.uint64(1)) & ~mask) | np.uint64(i)


@numba.njit(cache=True, nogil=True)
def _unpack(lo, hi, packed, index_bits):
    """Keep only the index bits of ``packed`` (int64 view of the keys), in place."""
    mask = np.int64((1 << index_bits) - 1)
    for i in range(lo, hi):
        packed[i] &= mask


@numba.njit(cache=True, inline="always")
def _run_end(packed, s, shift):
    """End of the run of equal high bits that starts at s."""
    e = s + 1
    while e < packed.shape[0] and (packed[e] >> shift) == (packed[s] >> shift):
        e += 1
    return e


@numba.njit(cache=True, nogil=True)
def _settle(packed, values, index_bits):
    """Runs of equal high bits in the sorted ``packed`` (values equal up to the
    truncated mantissa) re-sorted by exact value, in place (a run's keys only
    trade places, so ``packed`` stays sorted by its high bits).

    A run arrives in index order, so a stable sort by value inside it gives
    the (value, index) order. Returns the runs of exactly equal values,
    ``(r, 2)`` half-open position ranges (they lie inside those runs).
    """
    shift = np.uint64(index_bits)
    low = (np.uint64(1) << shift) - np.uint64(1)
    m = packed.shape[0]
    # pass 1: bound the number of exact-tie runs (at most half of each run)
    bound = 0
    s = 0
    while s < m:
        e = _run_end(packed, s, shift)
        bound += (e - s) // 2
        s = e
    ties = np.empty((bound, 2), dtype=np.int64)
    r = 0
    s = 0
    while s < m:
        e = _run_end(packed, s, shift)
        if e - s > 1:
            v0 = values[packed[s] & low]
            mixed = False
            for k in range(s + 1, e):
                if values[packed[k] & low] != v0:
                    mixed = True
                    break
            if mixed:  # rare: distinct values sharing the truncated bits
                run = packed[s:e].copy()
                key = np.empty(e - s)
                for k in range(e - s):
                    key[k] = values[run[k] & low]
                by = np.argsort(key, kind="mergesort")
                for k in range(e - s):
                    packed[s + k] = run[by[k]]
                a = s
                while a < e:
                    b = a + 1
                    while b < e and values[packed[b] & low] == values[packed[a] & low]:
                        b += 1
                    if b - a > 1:
                        ties[r, 0], ties[r, 1] = a, b
                        r += 1
                    a = b
            else:
                ties[r, 0], ties[r, 1] = s, e
                r += 1
        s = e
    return ties[:r]


@numba.njit(cache=True, nogil=True)
def _merge(a, b, out):
    i = j = 0
    for k in range(out.shape[0]):
        if j >= b.shape[0] or (i < a.shape[0] and a[i] <= b[j]):
            out[k] = a[i]
            i += 1
        else:
            out[k] = b[j]
            j += 1


_DIGIT = 11  # 2048 buckets: six passes cover 64 bits, the counts stay in L1


@numba.njit(cache=True, nogil=True)
def _radix_sort(x, buf, sorted_bits):
    """Sort the uint64 keys ``x`` ascending (LSD radix); returns whichever of
    ``x`` and ``buf`` (same shape, scratch) holds the result.

    The counts of every digit come from one read; a digit that every key
    shares (the exponent bits of values of one magnitude) costs no pass.
    ``sorted_bits``: the keys already come in the order of their low
    ``sorted_bits`` bits wherever the higher bits agree (packed keys whose
    low bits are the position, see :func:`argsort_nonnegative`), so the
    digits made of those bits alone cost no pass either (LSD is stable).
    """
    n = x.shape[0]
    radix = 1 << _DIGIT
    mask = np.uint64(radix - 1)
    passes = (64 + _DIGIT - 1) // _DIGIT
    first = sorted_bits // _DIGIT  # passes below it would keep the order they find
    count = np.zeros((passes, radix), dtype=np.int64)
    for i in range(n):
        k = x[i]
        for p in range(first, passes):
            count[p, (k >> np.uint64(p * _DIGIT)) & mask] += 1
    src, dst = x, buf
    for p in range(first, passes):
        c = count[p]
        if n == 0 or c[(src[0] >> np.uint64(p * _DIGIT)) & mask] == n:
            continue
        total = 0
        for d in range(radix):  # counts -> first position of each digit
            total, c[d] = total + c[d], total
        shift = np.uint64(p * _DIGIT)
        for i in range(n):  # stable scatter
            k = src[i]
            d = (k >> shift) & mask
            dst[c[d]] = k
            c[d] += 1
        src, dst = dst, src
    return src


def _sort_in_threads(x, sorted_bits=0):
    """Sorted copy of a uint64 array (``x`` is used as scratch): an LSD radix sort,
    about twice as fast as ``np.sort`` on millions of keys; on two threads the
    halves are sorted side by side and merged. Small arrays: ``np.sort``.
    ``sorted_bits``: see :func:`_radix_sort` (it holds for any slice of x)."""
    m = x.shape[0]
    if m < _MIN_ROWS_PER_THREAD // 4:
        x.sort()
        return x
    buf = np.empty_like(x)
    if min(thread_count(), m // _MIN_ROWS_PER_THREAD) < 2:
        return _radix_sort(x, buf, sorted_bits)
    h = m // 2
    with ThreadPoolExecutor(2) as pool:
        fa = pool.submit(_radix_sort, x[:h], buf[:h], sorted_bits)
        fb = pool.submit(_radix_sort, x[h:], buf[h:], sorted_bits)
        a, b = fa.result(), fb.result()
    # each half ended in x or in buf; merge out of the array holding both
    if np.shares_memory(a, x) != np.shares_memory(b, x):
        (x if np.shares_memory(a, x) else buf)[h:] = b
        b = (x if np.shares_memory(a, x) else buf)[h:]
    out = buf if np.shares_memory(a, x) else x
    _merge(a, b, out)
    return out


def argsort_nonnegative(values, *, return_ties=False):
    """Stable argsort of non-negative float64 values (``inf`` allowed, no NaN).

    Equal to ``np.argsort(values, kind="stable")``, six times as fast on
    12.5M values (0.48 s against 3.0 s on 2 cores): the bits of a non-negative double sort like
    the double, so the value's high bits and the index are packed into one
    uint64 and the keys are sorted (radix sort, no argsort); values that
    share the kept high bits are then settled exactly (any length works; at
    10**7 values 29 mantissa bits are kept and collisions are rare).
    ``-0.0`` counts as ``0.0``.

    With ``return_ties``, also returns the runs of exactly equal values as
    ``(r, 2)`` half-open ranges of positions in the result, found without
    reading the values in sorted order.
    """
    v = np.ascontiguousarray(values, dtype=np.float64)
    m = v.shape[0]
    index_bits = max(1, int(m - 1).bit_length())
    packed = np.empty(m, dtype=np.uint64)  # the sign bit dropped: 0, or -0.0
    in_threads(_pack, m, v.view(np.uint64), index_bits, packed)
    packed = _sort_in_threads(packed, index_bits)  # packed[i] holds i: in index order
    ties = _settle(packed, v, index_bits)
    out = packed.view(np.int64)  # the keys become their indices in place (no copy)
    in_threads(_unpack, m, out, index_bits)
    return (out, ties) if return_ties else out
