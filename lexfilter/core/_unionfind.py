"""Union-find (disjoint-set) kernels compiled with numba.

Shared by the lexicographic min cut and k-label partition
(:mod:`._lexmincut`), the co-tree filling (:mod:`._cotree`) and the
persistence pass of the automatic seeds. Like Ripser's dimension-0 step,
these are plain arrays and free functions, so a caller's own ``@njit`` loop
inlines them:

- ``parent`` : (n,) int32 or int64, ``parent[x] == x`` for a root;
- ``rank`` : (n,) int8, an upper bound on the height of a root's tree
  (union by rank keeps it below log2(n) < 127).

``find`` uses path halving (every visited node skips to its grandparent),
which with union by rank gives the inverse-Ackermann amortised bound.
``find_compress`` does full path compression (two passes) for callers that
query the same node many times.

**Packed form** (the fast one, used by the hot loops). A single int32 array
holds everything: a non-root stores its parent (``>= 0``); a root stores the
negative code ``-1 - (((tag + 1) << RANK_BITS) | rank)``, so its rank and a
small integer ``tag`` (a seed label, ``-1`` for none; up to ``2**26 - 2``)
live in the same cache line as the root itself. On graphs of millions of
vertices visited in random order this is 2-3x faster than separate
``parent``/``rank``/``label`` arrays: a find costs one cache miss per level
and nothing more.
"""

import numba
import numpy as np

__all__ = ["make_sets", "find", "find_compress", "union", "union_roots", "roots_of",
           "RANK_BITS", "MAX_TAG", "packed_sets", "packed_root_code", "packed_find", "packed_tag",
           "packed_link", "packed_tags_of_all", "load_block"]


@numba.njit(cache=True)
def make_sets(n):
    """Return ``(parent (n,) int32, rank (n,) int8)`` of n singletons (n < 2**31)."""
    parent = np.arange(n).astype(np.int32)
    rank = np.zeros(n, dtype=np.int8)
    return parent, rank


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


@numba.njit(cache=True)
def find_compress(parent, x):
    """Root of x, with full path compression."""
    r = x
    while parent[r] != r:
        r = parent[r]
    while parent[x] != r:
        nxt = parent[x]
        parent[x] = r
        x = nxt
    return r


@numba.njit(cache=True, inline="always")
def union_roots(parent, rank, ra, rb):
    """Link two distinct roots by rank; return the new root."""
    ka = rank[ra]
    kb = rank[rb]
    if ka < kb:
        parent[ra] = rb
        return rb
    parent[rb] = ra
    if ka == kb:
        rank[ra] = ka + 1
    return ra


@numba.njit(cache=True)
def union(parent, rank, a, b):
    """Merge the sets of a and b; return the root of the union."""
    ra = find(parent, a)
    rb = find(parent, b)
    if ra == rb:
        return ra
    return union_roots(parent, rank, ra, rb)


@numba.njit(cache=True)
def roots_of(parent):
    """Root of every element (compresses every path fully)."""
    n = parent.shape[0]
    out = np.empty(n, dtype=np.int64)
    for x in range(n):
        out[x] = find_compress(parent, x)
    return out


# --------------------------------------------------------------------------
# packed form: roots hold -1 - ((tag + 1) << RANK_BITS | rank)

RANK_BITS = 5
_RANK_MASK = (1 << RANK_BITS) - 1
MAX_TAG = (1 << (31 - RANK_BITS)) - 2


@numba.njit(cache=True, inline="always")
def packed_root_code(tag, rank):
    """The negative int32 code a root stores for its tag and rank."""
    return -1 - (((tag + 1) << RANK_BITS) | rank)


@numba.njit(cache=True)
def packed_sets(n):
    """(n,) int32 array of n singleton roots with tag -1 and rank 0."""
    return np.full(n, -1, dtype=np.int32)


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
def packed_tag(parent, root):
    """Tag of a root (-1 for none)."""
    return ((-1 - parent[root]) >> RANK_BITS) - 1


@numba.njit(cache=True, inline="always")
def packed_link(parent, ra, rb, tag):
    """Unite two distinct roots by rank, give the union ``tag``; return its root."""
    ca = -1 - parent[ra]
    cb = -1 - parent[rb]
    ka = ca & _RANK_MASK
    kb = cb & _RANK_MASK
    if ka < kb:
        parent[ra] = rb
        parent[rb] = -1 - (((tag + 1) << RANK_BITS) | kb)
        return rb
    parent[rb] = ra
    if ka == kb:
        ka += 1
    parent[ra] = -1 - (((tag + 1) << RANK_BITS) | ka)
    return ra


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


@numba.njit(cache=True, nogil=True)
def packed_tags_of_all(parent, out):
    """``out[x]`` = tag of the root of x, for every x (compresses every path)."""
    n = parent.shape[0]
    for x in range(n):
        r = x
        while parent[r] >= 0:
            r = parent[r]
        y = x
        while parent[y] >= 0 and parent[y] != r:
            nxt = parent[y]
            parent[y] = r
            y = nxt
        out[x] = ((-1 - parent[r]) >> RANK_BITS) - 1
