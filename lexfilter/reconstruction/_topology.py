"""Topology of an output triangle mesh: watertight, manifold, genus, loops."""

import dataclasses

import numba
import numpy as np

from ..core._unionfind import find

__all__ = ["SurfaceTopology", "surface_topology"]


@dataclasses.dataclass(frozen=True)
class SurfaceTopology:
    """Counts describing a triangle mesh.

    Attributes
    ----------
    n_faces, n_edges, n_vertices : int
        ``n_vertices`` counts vertices used by at least one face.
    boundary_edges : int
        Edges in exactly one face.
    nonmanifold_edges : int
        Edges in three or more faces.
    nonmanifold_vertices : int
        Vertices whose faces form more than one fan (pinched), not counting
        those on non-manifold edges.
    components : int
        Face-connected components (faces sharing an edge).
    euler_characteristic : int
        ``V - E + F``.
    boundary_loops : int
        Connected components of the boundary edges.
    watertight : bool
        Every edge is in at least two faces and there is at least one face.
    manifold : bool
        No non-manifold edge or vertex.
    oriented : bool
        Every edge in two faces is traversed in opposite directions by them.
    genus : int or None
        For an orientable 2-manifold without boundary: total genus
        ``sum over components of (2 - chi) / 2``; ``None`` otherwise.
    """

    n_faces: int
    n_edges: int
    n_vertices: int
    boundary_edges: int
    nonmanifold_edges: int
    nonmanifold_vertices: int
    components: int
    euler_characteristic: int
    boundary_loops: int
    watertight: bool
    manifold: bool
    oriented: bool
    genus: "int | None"

    def as_dict(self):
        return dataclasses.asdict(self)


@numba.njit(cache=True)
def _topology_kernel(faces, key, order, n_vertices):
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


def _analyse(faces):
    """Edge table and union-find pass shared by :func:`surface_topology` and the repair."""
    n = int(faces.max()) + 1
    # directed edge d = k * f + face runs faces[face, k] -> faces[face, (k + 1) % 3]
    tail = faces.T.ravel()
    head = np.roll(faces, -1, axis=1).T.ravel()
    key = np.minimum(tail, head) * n + np.maximum(tail, head)
    order = np.argsort(key, kind="stable")
    (n_edges, boundary, nm_keys, oriented, fans, on_nm, face_root, edge_face,
     loops) = _topology_kernel(faces, key, order, n)
    return dict(n=n, n_edges=int(n_edges), boundary=int(boundary), nm_keys=nm_keys,
                oriented=bool(oriented), fans=fans, on_nm=on_nm, face_root=face_root,
                edge_face=edge_face, loops=int(loops))


def pinches(faces):
    """Non-manifold edges ``(k, 2)`` and pinched vertices (not on those edges) of a mesh."""
    faces = np.ascontiguousarray(np.asarray(faces, dtype=np.int64).reshape(-1, 3))
    if faces.shape[0] == 0:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0, dtype=np.int64)
    t = _analyse(faces)
    keys = t["nm_keys"]
    edges = np.stack([keys // t["n"], keys % t["n"]], axis=1)
    return edges, np.flatnonzero((t["fans"] > 1) & ~t["on_nm"])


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
    One sort of the ``3 m`` edge keys, then one compiled pass with
    union-find over faces (components), corners (fans around vertices) and
    boundary vertices (loops).
    """
    faces = np.ascontiguousarray(np.asarray(faces, dtype=np.int64).reshape(-1, 3))
    f = faces.shape[0]
    if f == 0:
        return SurfaceTopology(0, 0, 0, 0, 0, 0, 0, 0, 0, False, True, True, None)
    t = _analyse(faces)
    n = t["n"]
    nm_edges = t["nm_keys"].size
    boundary = t["boundary"]
    used = np.zeros(n, dtype=bool)
    used[faces.ravel()] = True
    n_used = int(used.sum())
    chi = n_used - t["n_edges"] + f
    nm_vertices = int(np.sum((t["fans"] > 1) & ~t["on_nm"]))
    # components: relabel face roots 0..c-1 without a sort
    face_root = t["face_root"]
    is_root = face_root == np.arange(f)
    comp = (np.cumsum(is_root) - 1)[face_root]
    n_comp = int(is_root.sum())
    n_edges, loops, oriented, edge_face = t["n_edges"], t["loops"], t["oriented"], t["edge_face"]
    watertight = boundary == 0
    manifold = nm_edges == 0 and nm_vertices == 0
    genus = None
    if watertight and manifold and oriented:
        f_c = np.bincount(comp, minlength=n_comp)
        e_c = np.bincount(comp[edge_face], minlength=n_comp)
        vert_comp = np.empty(n, dtype=np.int64)
        vert_comp[faces.ravel()] = np.repeat(comp, 3)
        v_c = np.bincount(vert_comp[used], minlength=n_comp)
        genus = int(np.sum((2 - (v_c - e_c + f_c)) // 2))
    return SurfaceTopology(f, int(n_edges), n_used, int(boundary), int(nm_edges), nm_vertices,
                           int(n_comp), int(chi), int(loops), bool(watertight), bool(manifold),
                           bool(oriented), genus)
