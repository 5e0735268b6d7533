"""A spatially coherent numbering of the points (Morton / Z-order).

The pipelines number the points along this curve internally: the Delaunay
tetrahedra, their triangles and every kernel over them then read points,
tetrahedra and their values from nearby memory instead of anywhere in
arrays larger than the caches (on a shuffled 1M-point cloud this halves the
time after the Delaunay stage). Results are mapped back to the caller's
numbering at the boundary (:class:`lexfilter.Reconstructor`).
"""

import numpy as np

__all__ = ["spatial_order"]

_BITS = 21  # per axis: 63-bit codes
# (shift, mask) steps moving the 21 low bits of x to every third bit (bit i -> bit 3i)
_SPREAD = [(32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F),
           (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)]


def _morton_codes(p, lo, scale):
    """(n,) uint64 codes of the points quantised to 21 bits per axis of their box.

    NumPy: 0.06 s at 1M points, small next to the Delaunay stage it precedes.
    """
    top = float((1 << _BITS) - 1)
    out = np.zeros(p.shape[0], dtype=np.uint64)
    for k in range(3):
        q = (p[:, k] - lo[k]) * scale
        np.clip(q, 0.0, top, out=q)
        x = q.astype(np.uint64)
        for shift, mask in _SPREAD:
            x |= x << np.uint64(shift)
            x &= np.uint64(mask)
        x <<= np.uint64(k)
        out |= x
    return out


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
    return np.argsort(_morton_codes(p, lo, scale), kind="stable")
