"""Reference for the engine's ``seeds="labelling"`` (engine/src/seeds.cpp,
``labelling_seeds``): the labelling's trust checks and persistence fallbacks as
the Python API ran them before they moved into the engine (issue 19), from the
engine's own labelling (``lexfilter.reconstruction._autolabel.label_tetrahedra``)
and voids. Tests only: tests/test_labelling_fallbacks.py compares the engine's
seed report with this one.
"""

import dataclasses

import numpy as np

from lexfilter._errors import InvalidInputError
from lexfilter.core._validation import as_points
from lexfilter.reconstruction._autolabel import label_tetrahedra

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

    from lexfilter._errors import LexfilterWarning, SeedError
    from lexfilter.reconstruction._closed import SeedReport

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
    # a void born beyond the cloud's diagonal is sliver tetrahedra, no cavity
    diagonal = float(np.linalg.norm(np.ptp(rec.local_points, axis=0)))
    cavities = [v for v in voids if v.birth <= diagonal]
    chosen = [v for v in cavities if v.persistence >= min_persistence]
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
        best = max([1.0] + [v.persistence for v in cavities])
        raise SeedError(
            f"no enclosed volume found: the inside/outside labelling found {why} and the most "
            f"persistent void has persistence {best:.3g} (< min_persistence="
            f"{min_persistence:g}); the cloud is probably an open surface — use the open patch "
            f"(reconstruct_open / 'Lexicographic open patch') or give inside seeds")
    msg = (f"unsure inside/outside labelling ({why}); no void stands out either: used as "
           f"is; if the cloud is an open scan, use the open patch (reconstruct_open)")
    warnings.warn(msg, LexfilterWarning, stacklevel=5)
    return SeedReport("labelling", tets, labels, message=message + "; " + msg)
