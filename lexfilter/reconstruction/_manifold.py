"""Optional repair: relabel tetrahedra until the closed surface is a 2-manifold.

The lexicographic optimum is closed (it bounds the inside tetrahedra) but on
noisy clouds it can pinch: an edge in four cut triangles, or a vertex whose
triangles form two fans. Around each such edge or vertex the finite
tetrahedra carry both labels; relabelling the minority (fewer tetrahedra to
change, never the infinite vertex) removes the pinch. Rounds repeat until no
pinch is left or nothing changes; everything changed is reported.
"""

import numpy as np

from .. import _engine
from .._errors import InvalidInputError
from ._topology import pinches as _pinches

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


def _tet_face_triangles(dual, tets):
    """(t, 4) index of the dual triangle opposite each vertex of each tetrahedron."""
    tf = np.full(tets.shape, -1, dtype=np.int64)
    e = np.arange(dual.triangles.shape[0])
    for side in (0, 1):
        tet = dual.dual_edges[:, side]
        fin = tet < dual.n_tets
        k = np.argmax(tets[tet[fin]] == dual.opposite[fin, side][:, None], axis=1)
        tf[tet[fin], k] = e[fin]
    return tf


def _ring(tets, nbrs, tf, start, a, b):
    """Tetrahedra around edge (a, b) in cyclic order, with the triangles between them.

    Returns ``(ring, faces, closed)``. Closed ring (interior edge): ``faces[i]``
    lies between ``ring[i - 1]`` and ``ring[i]``, so tetrahedron ``ring[i]``
    is between ``faces[i]`` and ``faces[(i + 1) % m]``. Open ring (hull
    edge): ``len(faces) == m + 1``, ``faces[0]`` and ``faces[m]`` are the hull
    triangles at its ends and ``ring[i]`` is between ``faces[i]`` and
    ``faces[i + 1]``.
    """
    def sides(t):
        return [k for k in range(4) if tets[t, k] != a and tets[t, k] != b]

    def walk(k):
        seq, prev, cur = [], start, nbrs[start, k]
        while cur >= 0 and cur != start:
            seq.append(cur)
            ks = sides(cur)
            nxt = nbrs[cur, ks[0]] if nbrs[cur, ks[1]] == prev else nbrs[cur, ks[1]]
            prev, cur = cur, nxt
        return seq, cur == start

    def between(x, y):
        return tf[x, int(np.flatnonzero(nbrs[x] == y)[0])]

    def hull_face(t):
        return tf[t, [k for k in sides(t) if nbrs[t, k] < 0][0]]

    k0, k1 = sides(start)
    fwd, closed = walk(k0)
    if closed:
        ring = [start] + fwd
        return ring, [between(ring[i - 1], ring[i]) for i in range(len(ring))], True
    bwd, _ = walk(k1)
    ring = bwd[::-1] + [start] + fwd
    if len(ring) == 1:  # one tetrahedron on the hull edge: both its faces are hull faces
        return ring, [tf[start, k1], tf[start, k0]], False
    faces = [hull_face(ring[0])]
    faces += [between(ring[i - 1], ring[i]) for i in range(1, len(ring))]
    faces.append(hull_face(ring[-1]))
    return ring, faces, False


def _local_ok(triangles, mask, flip, wedge_tets):
    """Would toggling `flip` keep the patch around the wedge free of new pinches and handles?

    Compares the topology of the patch triangles touching the wedge's vertices
    before and after: fewer non-manifold edges, no more pinched vertices, and
    an Euler characteristic that does not drop (a drop is a new handle).
    """
    from ._topology import surface_topology

    verts = np.unique(wedge_tets)
    pool = np.union1d(np.flatnonzero(mask), flip)
    pool = pool[np.isin(triangles[pool], verts).any(axis=1)]
    after_mask = mask[pool].copy()
    after_mask[np.isin(pool, flip)] ^= True
    tb = surface_topology(triangles[pool[mask[pool]]])
    ta = surface_topology(triangles[pool[after_mask]])
    return (ta.nonmanifold_edges < tb.nonmanifold_edges
            and ta.nonmanifold_vertices <= tb.nonmanifold_vertices
            and ta.euler_characteristic >= tb.euler_characteristic)


def make_manifold_chain(rec, mask, *, max_rounds=20):
    """Remove non-manifold edges of an open patch without changing its boundary.

    Around an edge in 2k >= 4 patch triangles the patch cuts the ring of
    tetrahedra into wedges; adding the boundary of the smallest finite wedge
    (a set B of tetrahedra: Γ + ∂B has the same boundary as Γ) removes two of
    those triangles. Rounds repeat while it helps; the best state is kept.

    Returns
    -------
    mask : (f,) bool
        New mask over ``rec.dual.triangles``.
    report : dict
    """
    dual = rec.dual
    tt = rec.tetrahedralization
    tets, nbrs = tt.tetrahedra, tt.neighbors
    tf = _tet_face_triangles(dual, tets)
    indptr, incident = rec.vertex_tetrahedra

    def around(v):
        return incident[indptr[v]:indptr[v + 1]]

    def nm_edges(m):
        return _pinches(dual.triangles[m])[0]

    cur = mask.copy()
    edges = nm_edges(cur)
    before = int(edges.shape[0])
    best = (before, cur.copy())
    rounds = 0
    toggled_tets = 0
    while edges.shape[0] and rounds < max_rounds:
        rounds += 1
        for a, b in edges.tolist():
            ab = np.intersect1d(around(a), around(b), assume_unique=True)
            if ab.size == 0:
                continue
            start = min(ab, key=lambda t: tuple(sorted(tets[t])))
            ring, faces, closed = _ring(tets, nbrs, tf, start, a, b)
            on = [i for i, f in enumerate(faces) if cur[f]]
            if len(on) < 3:
                continue  # already fixed by an earlier change this round
            m = len(ring)
            # wedge between consecutive patch triangles on[j] and on[j + 1]: the
            # tetrahedra ring[on[j]] .. ring[on[j + 1] - 1] (cyclically if closed);
            # on an open ring the part through the hull is not a finite wedge
            pairs = list(zip(on, on[1:] + ([on[0] + m] if closed else [])))
            wedges = [[ring[i % m] for i in range(s, e)] for s, e in pairs]
            wedges = [w for w in wedges if w]
            if not wedges:
                continue
            # smallest wedge first (ties by vertex tuples, so the choice does not depend
            # on how the backend numbered its tetrahedra); take the first whose toggle
            # leaves the neighbourhood without a new pinch or handle
            for w in sorted(wedges, key=lambda w: (len(w), min(tuple(sorted(tets[t])) for t in w))):
                ids = tf[np.asarray(w)].ravel()
                u, c = np.unique(ids, return_counts=True)
                flip = u[c % 2 == 1]
                if _local_ok(dual.triangles, cur, flip, tets[np.asarray(w)]):
                    cur[flip] ^= True
                    toggled_tets += len(w)
                    break
        edges = nm_edges(cur)
        if edges.shape[0] < best[0]:
            best = (int(edges.shape[0]), cur.copy())
    return best[1], dict(rounds=rounds, tetrahedra_toggled=toggled_tets,
                         nonmanifold_edges_before=before, nonmanifold_edges_after=best[0])
