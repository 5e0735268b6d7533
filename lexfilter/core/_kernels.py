"""Small helpers shared by several modules: thread count, row-parallel runs, sorts."""

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

__all__ = ["argsort_nonnegative", "thread_count", "in_threads"]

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

    For kernels that release the GIL and whose rows are independent (each
    writes only its own rows): the result is bit-identical to one serial
    call. Safe when called from several threads (viewer, Dask).
    """
    k = min(thread_count(), max(1, n // _MIN_ROWS_PER_THREAD))
    if k == 1:
        kernel(0, n, *args)
        return
    bounds = [n * i // k for i in range(k + 1)]
    with ThreadPoolExecutor(k) as pool:
        for f in [pool.submit(kernel, bounds[i], bounds[i + 1], *args) for i in range(k)]:
            f.result()  # re-raises a kernel's exception here


def _sort_in_threads(x, sorted_bits=0):
    """``x`` (uint64) sorted in place and returned.

    Kept for the callers of the former radix sort; ``sorted_bits`` (a hint
    that radix sort used) changes nothing here.
    """
    del sorted_bits
    x.sort()
    return x


def argsort_nonnegative(values, *, return_ties=False):
    """Stable argsort of non-negative float64 values (``inf`` allowed, no NaN).

    ``np.argsort(values, kind="stable")``: equal values keep their index
    order, and ``-0.0`` counts as ``0.0``.

    With ``return_ties``, also returns the runs of exactly equal values as
    ``(r, 2)`` int64 half-open ranges of positions in the result, in
    position order.
    """
    v = np.ascontiguousarray(values, dtype=np.float64)
    order = np.argsort(v, kind="stable")
    if not return_ties:
        return order
    s = v[order]
    equal_next = np.zeros(v.shape[0] + 1, dtype=np.int8)
    if v.shape[0] > 1:
        equal_next[1:-1] = s[1:] == s[:-1]
    step = np.diff(equal_next)  # +1 where a run of equal values starts, -1 after its last
    ties = np.stack([np.flatnonzero(step == 1), np.flatnonzero(step == -1) + 1], axis=1)
    return order, ties.astype(np.int64, copy=False)
