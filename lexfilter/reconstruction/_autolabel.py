"""Automatic inside/outside labelling of the Delaunay tetrahedra (issue 19).

The engine's ``auto_label`` (engine/include/lexfilter/autolabel.hpp, which
explains the method: Power Crust's ball intersections and pole pairs, a
greedy signed union-find on the strong ones, a signed-Laplacian vote in
Eigencrust's spirit on what it leaves open) seen from NumPy. This module
only converts arrays; the seeds it returns go to the lexicographic min cut
as ``seeds="auto"`` (``_closed.py``).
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


#: share of the labelled surface's area in triangles whose longest edge is
#: more than BIG_EDGE x the median: above CAPPED_SHARE the labelling may have
#: closed an opening with a cap (warning, or the voids when they stand out);
#: above OPEN_AREA_SHARE it did (an open scan: SeedError). Measured: range
#: scan face000 0.61, a sampled hemisphere 0.33; closed CAD meshes of CGAL's
#: data with large flat faces 0.29 (couplingdown) and 0.26 (rotor_small),
#: every other closed shape of benchmarks/shapes.py at most 0.03
BIG_EDGE = 8.0
CAPPED_SHARE = 0.25
OPEN_AREA_SHARE = 0.5


def _capped_share(rec, labels):
    """Share of the area of the surface between the labels (dual edges with two
    labels) lying in triangles far longer than that surface's median edge."""
    dual = rec.dual
    e = dual.dual_edges
    tri = dual.triangles[labels[e[:, 0]] != labels[e[:, 1]]]
    if tri.shape[0] == 0:
        return 0.0
    p = rec.local_points
    a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    longest = np.sqrt(np.maximum.reduce([((a - b) ** 2).sum(1), ((b - c) ** 2).sum(1),
                                         ((c - a) ** 2).sum(1)]))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    big = longest > BIG_EDGE * np.median(longest)
    total = area.sum()
    return float(area[big].sum() / total) if total > 0 else 0.0


def labelling_seeds(rec, out_tets, normals, min_persistence, persistence):
    """The seeds of ``seeds="auto"`` without inside points (issue 19).

    The confident tetrahedra of :func:`label_tetrahedra` on both sides, with
    the outside markers `out_tets` (which win over an inside label). Where
    the labelling cannot be trusted, today's persistence voids take over:

    - when the labelling puts most of a standing-out void (persistence >=
      `min_persistence`) outside: noise thicker than the sampling, where
      the balls no longer see sides;
    - when it has no confident inside tetrahedron;
    - when its surface closes an opening with big triangles (maybe an open
      scan). With no void standing out either, a clear cap (``OPEN_AREA_SHARE``
      of the area) or nothing inside is the one :class:`SeedError`: the open
      scan is pointed to the open patch. Otherwise the labelling's best
      guess is used and a warning says so (and names the open patch).

    `persistence` is a callable returning the persistence seeds (a SeedReport, the
    outside markers included) for the fallback.

    Returns
    -------
    SeedReport
        ``source="labelling"`` or, on a fallback, ``"persistence"`` (its
        message says why).
    """
    import warnings

    from .._errors import LexfilterWarning, SeedError
    from ._closed import SeedReport

    inf = rec.dual.infinite
    tt = rec.tetrahedralization
    nrm = None
    if normals is not None:
        nrm = as_points(normals, "normals")
        if nrm.shape[0] != rec.n_points:
            raise InvalidInputError(
                f"`normals` must have one row per point ({rec.n_points}), got {nrm.shape[0]}")
        nrm = nrm[rec.point_ids]  # the internal vertex order
    lab = label_tetrahedra(rec.local_points, tt.tetrahedra, tt.neighbors, normals=nrm)
    st = lab.stats
    tets, labels = lab.seed_tetrahedra()
    marked = np.isin(tets, out_tets)
    tets, labels = tets[~marked], labels[~marked]
    tets = np.concatenate([tets, out_tets])
    labels = np.r_[labels, np.zeros(out_tets.size, dtype=np.int64)]
    n_in = int((labels == 1).sum())
    why = None
    voids = rec.voids()
    chosen = [v for v in voids if v.persistence >= min_persistence]
    capped = _capped_share(rec, lab.labels.astype(np.int64))
    if n_in == 0:
        why = "no confident inside tetrahedron"
    elif capped > CAPPED_SHARE:
        why = (f"{100 * capped:.0f}% of its surface area in triangles over {BIG_EDGE:g}x the "
               f"median edge: an opening closed by a cap?")
    elif chosen:
        members = np.concatenate([v.members() for v in chosen])
        members = members[members != inf]
        if members.size and (lab.labels[members] == 0).mean() > 0.5:
            why = (f"it puts {100 * (lab.labels[members] == 0).mean():.0f}% of the persistent "
                   f"void outside (noise thicker than the sampling?)")
    message = (f"inside/outside labelling: {n_in} inside / {tets.size - n_in} outside seed "
               f"tetrahedra, {st['uncertain']} uncertain (of {lab.n_tetrahedra}), "
               f"{st['conflicts']} conflicts")
    if st["noise_mode"]:
        message += (f"; noise wider than the sampling: scale-aware seeds ("
                    f"{st['enclosed_components']} enclosed components of big balls, "
                    f"{st['outliers']} outliers)")
    if why is None:
        return SeedReport("labelling", tets, labels, message=message)
    if chosen:
        report = persistence()
        return dataclasses.replace(report, message=f"labelling not trusted ({why}); "
                                                   + report.message)
    if capped > OPEN_AREA_SHARE or n_in == 0:
        best = voids[0].persistence if voids else 1.0
        raise SeedError(
            f"no enclosed volume found: the inside/outside labelling found {why} and the most "
            f"persistent void has persistence {best:.3g} (< min_persistence="
            f"{min_persistence:g}); the cloud is probably an open surface — use the open patch "
            f"(reconstruct_open / 'Lexicographic open patch') or give inside seeds")
    msg = (f"unsure inside/outside labelling ({why}); no void stands out either: used as "
           f"is; if the cloud is an open scan, use the open patch (reconstruct_open)")
    warnings.warn(msg, LexfilterWarning, stacklevel=5)
    return SeedReport("labelling", tets, labels, message=message + "; " + msg)
