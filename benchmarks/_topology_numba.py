"""The numba implementation of surface_topology as it was before the engine's (frozen copy).

Not part of the package: kept only so that ``bench_topology.py`` can time
the engine against the implementation it replaced, in one run. Copied from
``lexfilter/reconstruction/_topology.py`` at the commit before numba left it;
``SurfaceTopology`` is the package's own.
"""

import numba
import numpy as np

from lexfilter.reconstruction._topology import SurfaceTopology


@numba.njit(cache=True, inline="always")
def find(parent, x):
    """Root of x, with path halving (lexfilter.core._unionfind.find as it was)."""
    while True:
        p = parent[x]
        if p == x:
            return x
        g = parent[p]
        parent[x] = g
        x = g


# --------------------------------------------------------------------------
# the edge table by a counting sort of the corners around each vertex
#
# Every corner (face i, position k) of vertex u is listed under u with the
# face's next and previous vertices and the directed edge leaving u in that
# face (``nxt, prv, d`` with ``d = k * f + i``). An edge (u, w) is then one
# group of the 2 * deg(u) "slots" (corner, side) at u whose partner is w:
# each face on the edge gives exactly one slot at each end, so a group's size
# is the number of faces on the edge. Around u the corners joined across
# two-face edges form the fans; edges are counted, and their faces united, at
# their smaller end, in increasing (u, w) -- the order of the sorted edge
# keys. The directed edge with the smallest d of an edge, which the original
# argsort put first, gives ``edge_face``.
#
# The counting sort has two levels so that no pass writes at random into a
# big array: the corners are first scattered into buckets of 2**_BUCKET_BITS
# consecutive vertices (about n / 1024 sequential write streams), then each
# bucket is sorted by vertex in a small buffer that stays in cache and its
# vertices are handled at once. Only the face union-find (and, for boundary
# edges, the vertex one) touches memory at random; the face unions are queued
# and run in blocks whose loads are issued first.

_BLOCK = 1024
_BUCKET_BITS = 10  # vertices per bucket: 2**_BUCKET_BITS


@numba.njit(cache=True, nogil=True)
def _count_buckets(faces, cstart, shift):
    """``cstart[b + 1]`` += corners in bucket b.

    Returns False (and stops) at a face that repeats a vertex or has a negative one.
    """
    for i in range(faces.shape[0]):
        a = faces[i, 0]
        b = faces[i, 1]
        c = faces[i, 2]
        if a == b or b == c or a == c or a < 0 or b < 0 or c < 0:
            return False
        cstart[(a >> shift) + 1] += 1
        cstart[(b >> shift) + 1] += 1
        cstart[(c >> shift) + 1] += 1
    return True


@numba.njit(cache=True, nogil=True)
def _scatter_buckets(faces, cstart, shift, tmp):
    """Prefix sums of ``cstart``; rows ``tmp[p] = u, nxt, prv, k * f + i`` grouped by bucket of u.

    Returns the largest bucket.
    """
    nb = cstart.shape[0] - 1
    fill = np.empty(nb, dtype=np.int64)
    big = 0
    for b in range(nb):
        big = max(big, cstart[b + 1])
        cstart[b + 1] += cstart[b]
        fill[b] = cstart[b]
    f = faces.shape[0]
    for i in range(f):
        for k in range(3):
            v = faces[i, k]
            b = v >> shift
            p = fill[b]
            fill[b] = p + 1
            tmp[p, 0] = v
            tmp[p, 1] = faces[i, (k + 1) % 3]
            tmp[p, 2] = faces[i, (k + 2) % 3]
            tmp[p, 3] = k * f + i
    return big


@numba.njit(cache=True, inline="always")
def _face_of(d, f):
    """Face of directed edge ``d = k * f + face``."""
    d = d - f if d >= f else d
    return d - f if d >= f else d


@numba.njit(cache=True, inline="always")
def _previous(d, f):
    """The directed edge before ``d`` in its face (``k - 1`` mod 3)."""
    return d + 2 * f if d < f else d - f


@numba.njit(cache=True, inline="always")
def _rem(p, x, y):
    """Unite the sets of x and y: Rem's algorithm with splicing.

    ``p[x] <= x`` always, so a root is the smallest element of its set.
    """
    while p[x] != p[y]:
        if p[x] > p[y]:
            if x == p[x]:
                p[x] = p[y]
                return
            z = p[x]
            p[x] = p[y]
            x = z
        else:
            if y == p[y]:
                p[y] = p[x]
                return
            z = p[y]
            p[y] = p[x]
            y = z


@numba.njit(cache=True)
def _flush_unions(parent, bu, bv, pu, pv, cnt):
    """Run ``cnt`` queued unions; their parents and grandparents are loaded first."""
    for j in range(cnt):  # independent loads: many cache misses in flight
        pu[j] = parent[bu[j]]
        pv[j] = parent[bv[j]]
    for j in range(cnt):
        pu[j] = parent[pu[j]]
        pv[j] = parent[pv[j]]
    for j in range(cnt):
        _rem(parent, bu[j], bv[j])


@numba.njit(cache=True, nogil=True)
def _topology_kernel(tmp, cstart, shift, big, n, f, face_parent, vert_parent, fans, on_nm,
                     on_boundary, nm_keys, edge_face, unite):
    """The pass over the vertices; returns ``(n_edges, boundary, nm_edges, oriented, n_used)``.

    The faces are united only if ``unite``.

    ``tmp``, ``cstart`` from :func:`_scatter_buckets`; ``face_parent`` (f,)
    and ``vert_parent`` (n,) come in as ``arange`` (singletons); ``fans``,
    ``on_nm``, ``on_boundary`` (n,) zero; ``nm_keys`` and ``edge_face`` have
    room for every edge.
    """
    width = 1 << shift
    start = np.empty(width + 1, dtype=np.int64)
    fill = np.empty(width, dtype=np.int64)
    rec = np.empty((max(big, 1), 3), dtype=tmp.dtype)
    cap = 16
    nx = np.empty(cap, dtype=np.int64)
    pv = np.empty(cap, dtype=np.int64)
    sig = np.empty(cap, dtype=np.int64)
    rank = np.empty(cap, dtype=np.int64)
    local = np.empty(cap, dtype=np.int64)
    slot = np.empty(2 * cap, dtype=np.int64)
    bu = np.empty(_BLOCK, dtype=face_parent.dtype)
    bv = np.empty(_BLOCK, dtype=face_parent.dtype)
    qu = np.empty(_BLOCK, dtype=face_parent.dtype)
    qv = np.empty(_BLOCK, dtype=face_parent.dtype)
    nb = 0
    n_used = 0
    n_edges = 0
    boundary = 0
    nm_edges = 0
    oriented = True
    for b in range(cstart.shape[0] - 1):
        # this bucket's corners by vertex, in a buffer that stays in cache
        base = b << shift
        nv = min(width, n - base)
        for x in range(nv + 1):
            start[x] = 0
        q0 = cstart[b]
        q1 = cstart[b + 1]
        for q in range(q0, q1):
            start[tmp[q, 0] - base + 1] += 1
        for x in range(nv):
            start[x + 1] += start[x]
            fill[x] = start[x]
        for q in range(q0, q1):
            x = tmp[q, 0] - base
            p = fill[x]
            fill[x] = p + 1
            rec[p, 0] = tmp[q, 1]
            rec[p, 1] = tmp[q, 2]
            rec[p, 2] = tmp[q, 3]
        for lu in range(nv):
            u = base + lu
            p0 = start[lu]
            deg = start[lu + 1] - p0
            if deg == 0:
                continue
            if deg > cap:
                cap = 2 * deg
                nx = np.empty(cap, dtype=np.int64)
                pv = np.empty(cap, dtype=np.int64)
                sig = np.empty(cap, dtype=np.int64)
                rank = np.empty(cap, dtype=np.int64)
                local = np.empty(cap, dtype=np.int64)
                slot = np.empty(2 * cap, dtype=np.int64)
            n_used += 1
            if nb + 2 * deg > bu.shape[0]:  # room for this vertex's unions (< 2 deg)
                if unite:
                    _flush_unions(face_parent, bu, bv, qu, qv, nb)
                nb = 0
                if 2 * deg > bu.shape[0]:
                    bu = np.empty(2 * deg, dtype=face_parent.dtype)
                    bv = np.empty(2 * deg, dtype=face_parent.dtype)
                    qu = np.empty(2 * deg, dtype=face_parent.dtype)
                    qv = np.empty(2 * deg, dtype=face_parent.dtype)
            for j in range(deg):
                nx[j] = rec[p0 + j, 0]
                pv[j] = rec[p0 + j, 1]
            # fast path, a manifold vertex of an oriented surface without
            # boundary: every partner is once the next vertex of a corner and
            # once the previous one. Checked without branches (deg is small):
            # each next vertex is once among the previous ones, and the
            # corner across, sig, is a permutation.
            ok = True
            for j in range(deg):
                w = nx[j]
                a = 0
                sg = 0
                r = 0
                for j2 in range(deg):
                    hit = pv[j2] == w
                    a += hit
                    sg = j2 if hit else sg
                    r += (nx[j2] > u) & (nx[j2] < w)
                sig[j] = sg  # the corner across edge (u, w)
                rank[j] = r  # edge (u, w) among those with w > u, by w
                ok &= a == 1
                local[j] = 0
            for j in range(deg):
                local[sig[j]] += 1
            for j in range(deg):
                ok &= local[j] == 1
            if ok:
                nfan = 0
                for j in range(deg):  # the fans are the cycles of sig
                    if local[j] == 1:
                        nfan += 1
                        x = j
                        while local[x] == 1:
                            local[x] = 0
                            x = sig[x]
                fans[u] = nfan
                ne = 0
                for j in range(deg):
                    if nx[j] > u:
                        d0 = rec[p0 + j, 2]  # u -> w
                        d1 = _previous(rec[p0 + sig[j], 2], f)  # w -> u
                        i0 = _face_of(d0, f)
                        i1 = _face_of(d1, f)
                        edge_face[n_edges + rank[j]] = i0 if d0 < d1 else i1
                        bu[nb] = i0
                        bv[nb] = i1
                        nb += 1
                        ne += 1
                n_edges += ne
                continue
            # general case: the slots sorted by (partner, 2 * corner + side),
            # side 0 for u -> partner
            sh = 1
            while (1 << sh) < 2 * deg:
                sh += 1
            mask = (1 << sh) - 1
            ns = 0
            for j in range(deg):
                local[j] = -1
                for t in range(2):
                    x = ((nx[j] if t == 0 else pv[j]) << sh) + 2 * j + t
                    q = ns
                    while q > 0 and slot[q - 1] > x:
                        slot[q] = slot[q - 1]
                        q -= 1
                    slot[q] = x
                    ns += 1
            nfan = deg
            bnd = False
            nm = False
            s = 0
            while s < ns:
                w = slot[s] >> sh
                e = s + 1
                while e < ns and (slot[e] >> sh) == w:
                    e += 1
                c = e - s
                if c == 1:
                    bnd = True
                elif c == 2:  # join the two corners across the edge
                    j0 = (slot[s] & mask) >> 1
                    j1 = (slot[s + 1] & mask) >> 1
                    while local[j0] >= 0:
                        j0 = local[j0]
                    while local[j1] >= 0:
                        j1 = local[j1]
                    if j0 != j1:
                        local[j1] = j0
                        nfan -= 1
                else:
                    nm = True
                if w > u:  # edge (u, w), counted at its smaller end
                    # edge_face: the face of its first directed edge d = k * f + face
                    first_d = -1
                    first_f = 0
                    f0 = _face_of(rec[p0 + ((slot[s] & mask) >> 1), 2], f)
                    for q in range(s, e):
                        r = slot[q] & mask
                        d = rec[p0 + (r >> 1), 2]
                        if r & 1:  # the face runs w -> u: its edge starts a corner back
                            d = _previous(d, f)
                        i = _face_of(d, f)
                        if first_d < 0 or d < first_d:
                            first_d = d
                            first_f = i
                        if q > s:
                            bu[nb] = f0
                            bv[nb] = i
                            nb += 1
                    edge_face[n_edges] = first_f
                    n_edges += 1
                    if c == 1:
                        boundary += 1
                        _rem(vert_parent, u, w)
                        on_boundary[w] = True
                    elif c == 2:
                        if (slot[s] & 1) == (slot[s + 1] & 1):
                            oriented = False  # both faces run the edge the same way
                    else:
                        nm_keys[nm_edges] = u * n + w
                        nm_edges += 1
                s = e
            fans[u] = nfan
            if bnd:
                on_boundary[u] = True
            if nm:
                on_nm[u] = True
    if unite:
        _flush_unions(face_parent, bu, bv, qu, qv, nb)
    return n_edges, boundary, nm_edges, oriented, n_used


@numba.njit(cache=True, nogil=True)
def _roots_and_loops(face_parent, face_root, vert_parent, on_boundary):
    """``face_root`` (the smallest face of each face's component); ``(components, loops)``."""
    comps = 0
    for x in range(face_parent.shape[0]):
        p = face_parent[x]
        if p < x:  # p[x] <= x: p's root is known
            face_root[x] = face_root[p]
        else:
            face_root[x] = x
            comps += 1
    loops = 0
    for v in range(on_boundary.shape[0]):
        if on_boundary[v] and vert_parent[v] == v:
            loops += 1
    return comps, loops


@numba.njit(cache=True, nogil=True)
def _genus(faces, face_root, edge_face, n):
    """Sum over components of (2 - chi) / 2.

    A vertex counts in the component of one of its faces (on a manifold all
    its faces are in one component).
    """
    f = faces.shape[0]
    cnt = np.zeros(f, dtype=np.int64)  # V - E + F per root
    for x in range(f):
        cnt[face_root[x]] += 1
    for x in range(edge_face.shape[0]):
        cnt[face_root[edge_face[x]]] -= 1
    seen = np.zeros(n, dtype=np.bool_)
    for x in range(f):
        r = face_root[x]
        for k in range(3):
            v = faces[x, k]
            if not seen[v]:
                seen[v] = True
                cnt[r] += 1
    genus = 0
    for x in range(f):
        if face_root[x] == x:
            genus += (2 - cnt[x]) // 2
    return genus


# --------------------------------------------------------------------------
# the original pass over argsorted directed-edge keys, kept for faces that
# repeat a vertex (their corners follow its rules)

@numba.njit(cache=True, nogil=True)
def _edge_sort_kernel(faces, key, order, n_vertices):
    f = faces.shape[0]
    m = key.shape[0]
    face_parent = np.arange(f)
    corner_parent = np.arange(3 * f)
    vert_parent = np.arange(n_vertices)
    on_nm = np.zeros(n_vertices, dtype=np.bool_)
    on_boundary = np.zeros(n_vertices, dtype=np.bool_)
    n_edges = 0
    boundary = 0
    nm_edges = 0
    nm_keys = np.empty(m, dtype=np.int64)
    oriented = True
    edge_face = np.empty(m, dtype=np.int64)  # one face per edge, for per-component counts
    s = 0
    while s < m:
        e = s + 1
        while e < m and key[order[e]] == key[order[s]]:
            e += 1
        c = e - s
        d0 = order[s]
        f0 = d0 % f
        edge_face[n_edges] = f0
        n_edges += 1
        a = faces[f0, d0 // f]
        b = faces[f0, (d0 // f + 1) % 3]
        for k in range(s + 1, e):
            r0 = find(face_parent, f0)
            r1 = find(face_parent, order[k] % f)
            if r0 != r1:
                face_parent[r1] = r0
        if c == 1:
            boundary += 1
            on_boundary[a] = True
            on_boundary[b] = True
            ra, rb = find(vert_parent, a), find(vert_parent, b)
            if ra != rb:
                vert_parent[rb] = ra
        elif c == 2:
            d1 = order[s + 1]
            f1 = d1 % f
            a1 = faces[f1, d1 // f]
            if a1 == a:
                oriented = False  # both faces run the edge the same way
            # join the corners of the two faces at both ends of the edge
            for v in (a, b):
                c0 = 3 * f0
                c1 = 3 * f1
                for j in range(3):
                    if faces[f0, j] == v:
                        c0 = 3 * f0 + j
                    if faces[f1, j] == v:
                        c1 = 3 * f1 + j
                r0, r1 = find(corner_parent, c0), find(corner_parent, c1)
                if r0 != r1:
                    corner_parent[r1] = r0
        else:
            nm_keys[nm_edges] = key[d0]
            nm_edges += 1
            on_nm[a] = True
            on_nm[b] = True
        s = e
    fans = np.zeros(n_vertices, dtype=np.int64)
    for x in range(3 * f):
        if find(corner_parent, x) == x:
            fans[faces[x // 3, x % 3]] += 1
    face_root = np.empty(f, dtype=np.int64)
    for x in range(f):
        face_root[x] = find(face_parent, x)
    loops = 0
    for v in range(n_vertices):
        if on_boundary[v] and find(vert_parent, v) == v:
            loops += 1
    return (n_edges, boundary, nm_keys[:nm_edges], oriented, fans, on_nm, face_root,
            edge_face[:n_edges], loops)


def _analyse_by_edge_sort(faces, n):
    # directed edge d = k * f + face runs faces[face, k] -> faces[face, (k + 1) % 3]
    tail = faces.T.ravel()
    head = np.roll(faces, -1, axis=1).T.ravel()
    key = np.minimum(tail, head) * n + np.maximum(tail, head)
    order = np.argsort(key, kind="stable")
    (n_edges, boundary, nm_keys, oriented, fans, on_nm, face_root, edge_face,
     loops) = _edge_sort_kernel(faces, key, order, n)
    return dict(n=n, n_edges=int(n_edges), boundary=int(boundary), nm_keys=nm_keys,
                oriented=bool(oriented), fans=fans, on_nm=on_nm, face_root=face_root,
                edge_face=edge_face, loops=int(loops), n_used=int(np.count_nonzero(fans)),
                components=int(np.count_nonzero(face_root == np.arange(faces.shape[0]))))


def _analyse(faces, components=True):
    """Edge table and union-find pass shared by :func:`surface_topology` and the repair.

    ``faces`` (f, 3) int64, C-contiguous, f >= 1. Returns a dict: ``n``
    (largest vertex + 1), ``n_edges``, ``boundary`` (edges in one face),
    ``nm_keys`` (``a * n + b``, a < b, of the edges in three or more faces,
    increasing), ``oriented``, ``fans`` (n,) (corner fans per vertex),
    ``on_nm`` (n,) (on a non-manifold edge), ``n_used`` (vertices in a face),
    ``edge_face`` (n_edges,) (per edge in key order, the face of its first
    directed edge ``d = k * f + face``), ``face_root`` (f,) (a
    representative face of each face's component, its own root),
    ``components`` (their number) and ``loops`` (boundary components). With
    ``components=False`` the faces are not united and the last three are
    None (unless a face repeats a vertex).

    Faces that repeat a vertex (or hold a negative index) go through the
    original pass over the stably argsorted directed-edge keys, whose corner
    rules they follow; all other meshes through the two-level counting sort
    of corners by vertex, which gives the same results. A few faces with
    vertex numbers spread far wider are renumbered first.
    """
    f = faces.shape[0]
    n = int(faces.max()) + 1
    if n > 24 * f + 1024 and faces.min() >= 0:
        # a small patch of a big mesh: number its vertices 0.. first (a
        # monotone relabelling keeps every order), so the work is O(f log f)
        # rather than O(n)
        used, inv = np.unique(faces, return_inverse=True)
        t = _analyse_numbered(np.ascontiguousarray(inv.reshape(f, 3), dtype=np.int64),
                              used.size, components)
        keys = t["nm_keys"]
        fans = np.zeros(n, dtype=np.int64)
        fans[used] = t["fans"]
        on_nm = np.zeros(n, dtype=np.bool_)
        on_nm[used] = t["on_nm"]
        t.update(n=n, nm_keys=used[keys // used.size] * n + used[keys % used.size], fans=fans,
                 on_nm=on_nm)
        return t
    return _analyse_numbered(faces, n, components)


def _analyse_numbered(faces, n, components):
    """:func:`_analyse` for vertex numbers below ``n``."""
    f = faces.shape[0]
    itype = np.int32 if max(n, 3 * f) < 2**31 - 1 else np.int64
    shift = _BUCKET_BITS
    cstart = np.zeros(((n - 1) >> shift) + 2, dtype=np.int64)
    if not _count_buckets(faces, cstart, shift):
        return _analyse_by_edge_sort(faces, n)
    # big arrays come from NumPy (transparent huge pages), not numba's allocator
    tmp = np.empty((3 * f, 4), dtype=itype)
    big = _scatter_buckets(faces, cstart, shift, tmp)
    face_parent = np.arange(f, dtype=itype) if components else np.zeros(1, dtype=itype)
    vert_parent = np.arange(n, dtype=itype)
    fans = np.zeros(n, dtype=np.int64)
    on_nm = np.zeros(n, dtype=np.bool_)
    on_boundary = np.zeros(n, dtype=np.bool_)
    nm_keys = np.empty(3 * f, dtype=np.int64)
    edge_face = np.empty(3 * f, dtype=np.int64)
    n_edges, boundary, nm_edges, oriented, n_used = _topology_kernel(
        tmp, cstart, shift, big, n, f, face_parent, vert_parent, fans, on_nm, on_boundary,
        nm_keys, edge_face, components)
    del tmp
    face_root = n_comp = loops = None
    if components:
        face_root = np.empty(f, dtype=np.int64)
        n_comp, loops = _roots_and_loops(face_parent, face_root, vert_parent, on_boundary)
        n_comp, loops = int(n_comp), int(loops)
    return dict(n=n, n_edges=int(n_edges), boundary=int(boundary), nm_keys=nm_keys[:nm_edges],
                oriented=bool(oriented), fans=fans, on_nm=on_nm, face_root=face_root,
                edge_face=edge_face[:n_edges], loops=loops, n_used=int(n_used),
                components=n_comp)


def surface_topology(faces, n_vertices=None):
    """Topology of a triangle mesh given as vertex-index triples.

    Parameters
    ----------
    faces : (m, 3) int64
    n_vertices : int, optional
        Unused vertices do not count; kept for API symmetry.

    Returns
    -------
    SurfaceTopology

    Notes
    -----
    One counting sort of the ``3 m`` corners by vertex, then one compiled
    pass over the vertices: the edges at each vertex grouped locally (fans
    around it by a tiny union-find), union-find over faces (components) and
    boundary vertices (loops). Linear time apart from the union-finds.
    """
    faces = np.ascontiguousarray(np.asarray(faces, dtype=np.int64).reshape(-1, 3))
    f = faces.shape[0]
    if f == 0:
        return SurfaceTopology(0, 0, 0, 0, 0, 0, 0, 0, 0, False, True, True, None)
    t = _analyse(faces)
    nm_edges = t["nm_keys"].size
    boundary = t["boundary"]
    n_used = t["n_used"]
    chi = n_used - t["n_edges"] + f
    nm_vertices = int(np.count_nonzero((t["fans"] > 1) & ~t["on_nm"]))
    face_root = t["face_root"]
    n_comp = t["components"]
    n_edges, loops, oriented = t["n_edges"], t["loops"], t["oriented"]
    watertight = boundary == 0
    manifold = nm_edges == 0 and nm_vertices == 0
    genus = None
    if watertight and manifold and oriented:
        if n_comp == 1:
            genus = (2 - int(chi)) // 2
        else:  # manifold: all faces at a vertex are in one component
            genus = int(_genus(faces, face_root, t["edge_face"], t["n"]))
    return SurfaceTopology(f, int(n_edges), n_used, int(boundary), int(nm_edges), nm_vertices,
                           int(n_comp), int(chi), int(loops), bool(watertight), bool(manifold),
                           bool(oriented), genus)
