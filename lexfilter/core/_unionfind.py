"""Union-find helpers compiled with numba, for the passes not yet in the engine.

Kept only for the numba kernels of the two reconstruction modules below,
which are being moved to the engine: delete this module (and the numba half
of tests/test_lexmincut.py::test_union_find_matches_scipy_components) once
neither imports it.

The lexicographic cuts, the maximum spanning forest and the co-tree filling
run in the C++ engine on ``engine/include/lexfilter/union_find.hpp``; what is
left here serves the persistence pass of the automatic seeds
(:mod:`lexfilter.reconstruction._autoseeds`) and the topology measures
(:mod:`lexfilter.reconstruction._topology`), inlined into their own
``@njit`` loops:

- :func:`find` over a plain ``parent`` array (``parent[x] == x`` for a
  root), with path halving;
- the **packed form**, the engine's layout: a single int32 array where a
  non-root stores its parent (``>= 0``) and a root a negative code
  ``-1 - (((tag + 1) << 5) | rank)``; :func:`packed_find` finds a root and
  :func:`load_block` gathers a block of edges in decreasing order with their
  endpoints' parents and grandparents touched first (independent loads, so
  many cache misses are in flight at once).
"""

import numba
import numpy as np

__all__ = ["find", "packed_find", "load_block"]


@numba.njit(cache=True, inline="always")
def find(parent, x):
    """Root of x, with path halving."""
    while True:
        p = parent[x]
        if p == x:
            return x
        g = parent[p]
        parent[x] = g
        x = g


# --------------------------------------------------------------------------
# packed form: roots hold -1 - ((tag + 1) << 5 | rank)

@numba.njit(cache=True, inline="always")
def packed_find(parent, x):
    """Root of x in the packed form, with path halving."""
    while True:
        p = parent[x]
        if p < 0:
            return x
        g = parent[p]
        if g < 0:
            return p
        parent[x] = g
        x = g


@numba.njit(cache=True, inline="always")
def load_block(order, hi, cnt, edges, parent, be, bu, bv, pu, pv):
    """Edges ``order[hi - 1], ..., order[hi - cnt]`` (largest first) into ``be``, their
    endpoints into ``bu``, ``bv``, and their endpoints' parents then grandparents
    touched into ``pu``, ``pv`` (a root, negative, stays itself).

    The loads are independent, so many cache misses are in flight at once;
    the block's finds and unions then run on warm lines. Shared by every
    union-find pass over edges in decreasing order.
    """
    for j in range(cnt):
        e = order[hi - 1 - j]
        be[j] = e
        bu[j] = edges[e, 0]
        bv[j] = edges[e, 1]
    for j in range(cnt):  # parents
        pu[j] = parent[bu[j]]
        pv[j] = parent[bv[j]]
    for j in range(cnt):  # grandparents
        a = pu[j]
        if a >= 0:
            pu[j] = parent[a]
        b = pv[j]
        if b >= 0:
            pv[j] = parent[b]
