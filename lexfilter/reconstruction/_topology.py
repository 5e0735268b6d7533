"""Topology of an output triangle mesh: watertight, manifold, genus, loops."""

import dataclasses

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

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


def _edge_table(faces):
    f = faces.shape[0]
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    face_of = np.tile(np.arange(f), 3)
    lo = directed.min(axis=1)
    hi = directed.max(axis=1)
    key = lo.astype(np.int64) * (int(faces.max()) + 1) + hi
    uniq, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    forward = directed[:, 0] == lo
    return directed, face_of, inverse, counts, forward, uniq.size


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
    """
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    f = faces.shape[0]
    if f == 0:
        return SurfaceTopology(0, 0, 0, 0, 0, 0, 0, 0, 0, False, True, True, None)
    directed, face_of, inv, counts, forward, n_edges = _edge_table(faces)
    used = np.unique(faces)
    chi = used.size - n_edges + f
    per_edge = counts[inv]
    boundary = int(np.sum(counts == 1))
    nm_edges = int(np.sum(counts > 2))

    # orientation: a 2-face edge must be used once forward, once backward
    fwd = np.bincount(inv, weights=forward, minlength=n_edges)
    two = counts == 2
    oriented = bool(np.all(fwd[two] == 1))

    # face components through edges (any multiplicity)
    order = np.argsort(inv, kind="stable")
    inv_s = inv[order]
    same = inv_s[1:] == inv_s[:-1]
    a = face_of[order][:-1][same]
    b = face_of[order][1:][same]
    g = coo_matrix((np.ones(a.size), (a, b)), shape=(f, f))
    n_comp, comp = connected_components(g, directed=False)

    # fans around each vertex: join corners across manifold edges
    corner_id = lambda face, vert: 3 * face + np.argmax(faces[face] == vert[:, None], axis=1)
    man = per_edge[order] == 2
    sel = same & man[:-1] & man[1:]
    fa = face_of[order][:-1][sel]
    fb = face_of[order][1:][sel]
    ea = directed[order][:-1][sel]
    rows, cols = [], []
    for end in (0, 1):
        v = ea[:, end]
        rows.append(corner_id(fa, v))
        cols.append(corner_id(fb, v))
    rows = np.concatenate(rows)
    cols = np.concatenate(cols)
    cg = coo_matrix((np.ones(rows.size), (rows, cols)), shape=(3 * f, 3 * f))
    _, fan = connected_components(cg, directed=False)
    corner_vertex = faces.ravel()
    pairs = np.unique(np.stack([corner_vertex, fan], axis=1), axis=0)
    fans_per_vertex = np.bincount(pairs[:, 0], minlength=int(faces.max()) + 1)
    on_nm_edge = np.zeros(fans_per_vertex.size, dtype=bool)
    if nm_edges:
        on_nm_edge[directed[per_edge > 2].ravel()] = True
    boundary_vertices = np.zeros(fans_per_vertex.size, dtype=bool)
    boundary_vertices[directed[per_edge == 1].ravel()] = True
    nm_vertices = int(np.sum((fans_per_vertex > 1) & ~on_nm_edge))

    # boundary loops: components of the graph of boundary edges
    loops = 0
    if boundary:
        be = directed[per_edge == 1]
        nodes, relab = np.unique(be, return_inverse=True)
        relab = relab.reshape(-1, 2)
        bg = coo_matrix((np.ones(relab.shape[0]), (relab[:, 0], relab[:, 1])),
                        shape=(nodes.size, nodes.size))
        loops = connected_components(bg, directed=False)[0]

    watertight = boundary == 0
    manifold = nm_edges == 0 and nm_vertices == 0
    genus = None
    if watertight and manifold and oriented:
        # chi per component: V_c - E_c + F_c
        f_c = np.bincount(comp, minlength=n_comp)
        e_comp = comp[face_of[order][np.r_[True, ~same]]]
        e_c = np.bincount(e_comp, minlength=n_comp)
        vert_comp = np.zeros(int(faces.max()) + 1, dtype=np.int64)
        vert_comp[faces.ravel()] = np.repeat(comp, 3)
        v_c = np.bincount(vert_comp[used], minlength=n_comp)
        chi_c = v_c - e_c + f_c
        genus = int(np.sum((2 - chi_c) // 2))
    return SurfaceTopology(f, int(n_edges), int(used.size), boundary, nm_edges, nm_vertices,
                           int(n_comp), int(chi), int(loops), bool(watertight), bool(manifold),
                           oriented, genus)
