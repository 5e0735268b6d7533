"""Automatic inside/outside labelling of the Delaunay tetrahedra (issue 19).

The engine's ``auto_label`` (engine/include/lexfilter/autolabel.hpp, which
explains the method: Power Crust's ball intersections and pole pairs, a
greedy signed union-find on the strong ones, a signed-Laplacian vote in
Eigencrust's spirit on what it leaves open) seen from NumPy. This module
only converts arrays. ``seeds="auto"`` does not go through it: the engine
labels, checks and falls back itself (engine/src/seeds.cpp, seed source
``"labelling"``).
"""

import dataclasses

import numpy as np

from .._errors import InvalidInputError
from ..core._validation import as_points

__all__ = ["TetrahedronLabels", "label_tetrahedra"]


@dataclasses.dataclass(frozen=True)
class TetrahedronLabels:
    """Inside/outside labels of the Delaunay tetrahedra, with their confidence.

    Attributes
    ----------
    labels : (t + 1,) int8
        1 inside, 0 outside: the best guess for every tetrahedron; index
        ``t`` is the infinite vertex (outside).
    confidence : (t + 1,) float32
        In [0, 1]: 1 where every constraint path to the outside agrees.
    seed : (t + 1,) bool
        The confident tetrahedra (``confidence >= min_confidence``, small
        islands dropped): the seeds the min cut gets.
    stats : dict
        Counts (``inside_seeds``, ``outside_seeds``, ``uncertain``,
        ``island_tets_dropped``, ``conflicts``, ``pole_pairs``,
        ``clusters_voted``, ``vote_iterations``), ``two_sided_share`` (share
        of the vertices with a seed on each side: near 1 on a closed surface,
        small on an open scan), ``noise_mode`` (the labels are the scale-aware
        ones of engine/src/noise_labels.hpp: noise wider than the sampling),
        with ``thickness``, ``enclosed_components``,
        ``enclosed_outside_share``, ``outliers`` and ``ball_two_sided_share``
        (the ball labelling's share: the others are computed only when it is
        below 0.9), and
        ``timings`` (seconds per step).
    """

    labels: np.ndarray
    confidence: np.ndarray
    seed: np.ndarray
    stats: dict

    @property
    def n_tetrahedra(self):
        return int(self.labels.shape[0] - 1)

    def seed_tetrahedra(self):
        """(tetrahedra, labels): the seeds as dual vertices (``t`` = infinity) and labels."""
        tets = np.flatnonzero(self.seed).astype(np.int64)
        return tets, self.labels[tets].astype(np.int64)


def label_tetrahedra(points, tetrahedra, neighbors, *, normals=None, tau=0.8, pole_weight=0.7,
                     min_confidence=0.5, min_island_share=0.01, min_island_tets=10,
                     max_iterations=300, tolerance=1e-4, threads=0, noise_labels=True):
    """Inside/outside labels and confidence of the Delaunay tetrahedra of `points`.

    Parameters
    ----------
    points : (n, 3) float64
        The triangulated points (the coordinates the triangulation was built
        on).
    tetrahedra, neighbors : (t, 4) int
        The Delaunay tetrahedra and, ``neighbors[i, k]``, the tetrahedron
        across the face of ``i`` opposite its vertex ``k`` (-1 on the hull).
    normals : (n, 3) float64, optional
        A hint only: they choose the directions in which each sample's
        poles are searched; their orientation never decides a side.
    tau : float
        Strength ``|w|`` from which a constraint is taken by the greedy pass.
    pole_weight : float
        Strength of the pole pairs' "opposite sides" constraints (0: none).
    min_confidence : float
        Seeds are the tetrahedra with at least this confidence.
    min_island_share, min_island_tets
        Seed islands (equally labelled, connected through triangles) smaller
        than ``min_island_share`` of their label's largest, or than
        ``min_island_tets`` tetrahedra, are dropped.
    max_iterations, tolerance
        Conjugate gradients of the vote.
    threads : int
        0: the engine's default.
    noise_labels : bool
        Where the noise is wider than the sampling, the scale-aware seeds of
        engine/src/noise_labels.hpp replace the ball labelling's (False: the
        ball labelling alone).

    Returns
    -------
    TetrahedronLabels

    Raises
    ------
    InvalidInputError
        Bad shapes, indices out of range, `tau` outside (0, 1).
    """
    from .. import _engine

    pts = as_points(points, "points")
    tets = np.ascontiguousarray(tetrahedra, dtype=np.int32)
    nbrs = np.ascontiguousarray(neighbors, dtype=np.int32)
    if tets.ndim != 2 or tets.shape[1] != 4 or nbrs.shape != tets.shape:
        raise InvalidInputError(
            f"`tetrahedra` and `neighbors` must both have shape (t, 4), got {tets.shape} and "
            f"{nbrs.shape}")
    nrm = None if normals is None else as_points(normals, "normals")
    r = _engine.auto_label(pts, tets, nbrs, nrm, tau=float(tau), pole_weight=float(pole_weight),
                           min_confidence=float(min_confidence),
                           min_island_share=float(min_island_share),
                           min_island_tets=int(min_island_tets),
                           max_iterations=int(max_iterations), tolerance=float(tolerance),
                           threads=int(threads), noise_labels=bool(noise_labels))
    labels, confidence, seed = r.pop("labels"), r.pop("confidence"), r.pop("seed")
    return TetrahedronLabels(labels, confidence, seed.astype(bool), r)
