"""The one numba helper left in lexfilter.geometry: :func:`face_triangle`.

It is inlined by numba kernels of :mod:`lexfilter.reconstruction._autoseeds`
and :mod:`lexfilter.reconstruction._interpolate`, which are being moved to
the C++ engine; delete this module once neither imports it.
"""

import numba

__all__ = ["face_triangle"]


@numba.njit(cache=True, inline="always")
def face_triangle(nbrs, start, x, k):
    """Row in ``dual.triangles`` of face ``k`` of tetrahedron ``x``, with ``start``
    from :func:`lexfilter.geometry._dual.triangle_offsets` (a face is listed by the
    smaller of its two tetrahedra, or by its only one on the hull)."""
    y = nbrs[x, k]
    owner, kk = x, k
    if 0 <= y < x:  # listed by the smaller neighbour, at its face towards x
        owner = y
        for m in range(4):
            if nbrs[y, m] == x:
                kk = m
    e = start[owner]
    for m in range(kk):
        j = nbrs[owner, m]
        if j < 0 or j > owner:
            e += 1
    return e
