"""Small helpers shared by several modules: thread count, row-parallel runs, sorts."""

import os

import numpy as np

__all__ = ["argsort_nonnegative", "thread_count"]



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
