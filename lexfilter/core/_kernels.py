"""Tiny compiled helpers shared by the kernels of several modules."""

import numba

__all__ = ["sort3"]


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
