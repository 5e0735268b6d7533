"""Optional repair: relabel tetrahedra until the surface is a 2-manifold.

The lexicographic optimum is closed (it bounds the inside tetrahedra) but on
noisy clouds it can pinch: an edge in four cut triangles, or a vertex whose
triangles form two fans. Around each such edge or vertex the finite
tetrahedra carry both labels; relabelling the minority (fewer tetrahedra to
change, never the infinite vertex) removes the pinch. Rounds repeat until no
pinch is left or nothing changes; everything changed is reported. An open
patch is repaired by toggling wedges of tetrahedra instead (its boundary
stays). Both run in the engine (``engine/src/manifold.cpp``); this module
hands them the arrays of a :class:`Reconstructor`.
"""

import numpy as np

from .. import _engine
from .._errors import InvalidInputError

__all__ = ["make_manifold_labels", "make_manifold_chain"]


def make_manifold_labels(rec, labels, *, max_rounds=50):
    """Relabel tetrahedra around pinched edges and vertices.

    Parameters
    ----------
    rec : Reconstructor
    labels : (t + 1,) int64
        0 outside, 1 inside; the last entry is the infinite vertex.

    Returns
    -------
    labels : (t + 1,) int64
        A new array (the input is not changed).
    report : dict
        ``rounds``, ``tetrahedra_relabelled``, ``nonmanifold_edges_before``,
        ``nonmanifold_vertices_before``, ``nonmanifold_edges_after``,
        ``nonmanifold_vertices_after``.

    Raises
    ------
    InvalidInputError
        When `labels` holds anything but 0 and 1 (a k-label partition).

    Notes
    -----
    Runs in the engine (``engine/src/manifold.cpp``). A tetrahedron is
    relabelled at most once, which bounds the rounds and rules out
    oscillation; the labelling with the fewest pinches seen is kept (a round
    can make things worse).
    """
    labels = np.asarray(labels)
    if labels.size and (labels.min() < 0 or labels.max() > 1
                        or not np.issubdtype(labels.dtype, np.integer)):  # before any cast
        raise InvalidInputError("make_manifold supports two labels (inside/outside) only, "
                                "not a k-label partition")
    dual = rec.dual
    return _engine.make_manifold_labels(rec.tetrahedralization.tetrahedra, dual.triangles,
                                        dual.dual_edges, rec.n_points, labels, max_rounds)


def make_manifold_chain(rec, mask, *, max_rounds=20):
    """Remove non-manifold edges of an open patch without changing its boundary.

    Around an edge in 2k >= 4 patch triangles the patch cuts the ring of
    tetrahedra into wedges; adding the boundary of the smallest finite wedge
    (a set B of tetrahedra: Γ + ∂B has the same boundary as Γ) removes two of
    those triangles. A wedge is taken only if its toggle leaves the patch
    around it with fewer non-manifold edges, no more pinched vertices and no
    smaller Euler characteristic (no new handle). Rounds repeat while it
    helps; the best state is kept.

    Parameters
    ----------
    rec : Reconstructor
    mask : (f,) bool
        The patch, over ``rec.dual.triangles``.

    Returns
    -------
    mask : (f,) bool
        New mask over ``rec.dual.triangles`` (the input is not changed).
    report : dict
        ``rounds``, ``tetrahedra_toggled``, ``nonmanifold_edges_before``,
        ``nonmanifold_edges_after``.

    Notes
    -----
    Runs in the engine (``engine/src/manifold.cpp``). Edges are visited in
    increasing vertex pairs; wedges smallest first, ties by their smallest
    sorted vertex tuple, so the choice does not depend on how the backend
    numbered its tetrahedra.
    """
    tt = rec.tetrahedralization
    dual = rec.dual
    return _engine.make_manifold_chain(tt.tetrahedra, tt.neighbors, dual.triangles,
                                       dual.dual_edges, rec.n_points,
                                       np.asarray(mask, dtype=bool), max_rounds)
