"""A spatially coherent numbering of the points (Morton / Z-order).

The pipelines number the points along this curve internally: the Delaunay
tetrahedra, their triangles and every kernel over them then read points,
tetrahedra and their values from nearby memory instead of anywhere in
arrays larger than the caches (on a shuffled 1M-point cloud this halves the
time after the Delaunay stage). Results are mapped back to the caller's
numbering at the boundary (:class:`lexfilter.Reconstructor`).
"""

import numba
import numpy as np

__all__ = ["spatial_order"]

_BITS = 21  # per axis: 63-bit codes


@numba.njit(cache=True, inline="always")
def _spread(x):
    """The 21 low bits of x moved to every third bit (bit i -> bit 3i)."""
    x &= np.uint64(0x1FFFFF)
    x = (x | (x << np.uint64(32))) & np.uint64(0x1F00000000FFFF)
    x = (x | (x << np.uint64(16))) & np.uint64(0x1F0000FF0000FF)
    x = (x | (x << np.uint64(8))) & np.uint64(0x100F00F00F00F00F)
    x = (x | (x << np.uint64(4))) & np.uint64(0x10C30C30C30C30C3)
    x = (x | (x << np.uint64(2))) & np.uint64(0x1249249249249249)
    return x


@numba.njit(cache=True, nogil=True)
def _morton_codes(p, lo, scale, out):
    top = float((1 << _BITS) - 1)
    for i in range(p.shape[0]):
        c = np.uint64(0)
        for k in range(3):
            q = min(max((p[i, k] - lo[k]) * scale, 0.0), top)
            c |= _spread(np.uint64(q)) << np.uint64(k)
        out[i] = c


def spatial_order(points):
    """Indices of `points` (n, 3), finite, along the Morton curve of their bounding box.

    Stable: points with equal codes (exact duplicates among them) keep their
    input order, so the first copy of a duplicate stays the first.
    """
    p = np.ascontiguousarray(points, dtype=np.float64)
    if p.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    lo = p.min(axis=0)
    extent = float((p.max(axis=0) - lo).max())
    scale = ((1 << _BITS) - 1) / extent if extent > 0 else 0.0
    codes = np.empty(p.shape[0], dtype=np.uint64)
    _morton_codes(p, lo, scale, codes)
    return np.argsort(codes, kind="stable")
