"""Topology of an output triangle mesh: watertight, manifold, genus, loops."""

import dataclasses

import numpy as np

from .. import _engine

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

    def measures(self, n_vertices):
        """Flat measures under PyMeshLab's ``get_topological_measures`` names.

        Keys that PyMeshLab also returns mean the same there, on a layer of
        `n_vertices` vertices holding these faces: ``faces_number``,
        ``edges_number``, ``vertices_number``, ``unreferenced_vertices``,
        ``boundary_edges``, ``non_two_manifold_edges``,
        ``non_two_manifold_vertices``, ``connected_components_number``,
        ``is_mesh_two_manifold``. Ours only: ``is_watertight``,
        ``is_oriented``, ``euler_characteristic``, ``boundary_loops`` and
        ``genus``, which is None unless the surface is a closed orientable
        2-manifold (PyMeshLab's ``genus`` and ``number_holes`` mean something
        else on open or non-manifold meshes, so they are not reused).
        """
        return dict(faces_number=self.n_faces, edges_number=self.n_edges,
                    vertices_number=int(n_vertices),
                    unreferenced_vertices=int(n_vertices) - self.n_vertices,
                    boundary_edges=self.boundary_edges,
                    non_two_manifold_edges=self.nonmanifold_edges,
                    non_two_manifold_vertices=self.nonmanifold_vertices,
                    connected_components_number=self.components,
                    is_mesh_two_manifold=self.manifold, is_watertight=self.watertight,
                    is_oriented=self.oriented, euler_characteristic=self.euler_characteristic,
                    boundary_loops=self.boundary_loops, genus=self.genus)


def _faces(faces):
    """(m, 3) int64 C-contiguous faces of any integer array or nested list."""
    return np.ascontiguousarray(np.asarray(faces, dtype=np.int64).reshape(-1, 3))


def _analyse(faces, components=True):
    """The engine's pass behind :func:`surface_topology` and :func:`pinches`.

    ``faces`` (f, 3) int64, f >= 1. Returns a dict: ``n`` (largest vertex +
    1), ``n_edges``, ``boundary`` (edges in one face), ``nm_keys`` (``a * n +
    b``, a < b, of the edges in three or more faces, increasing),
    ``oriented``, ``fans`` (n,) (corner fans per vertex), ``on_nm`` (n,) (on
    a non-manifold edge), ``n_used`` (vertices in a face), ``edge_face``
    (n_edges,) (per edge in key order, the face of its first directed edge
    ``d = k * f + face``), ``face_root`` (f,) (a representative face of each
    face's component, its own root), ``components`` (their number) and
    ``loops`` (boundary components). With ``components=False`` the faces are
    not united and the last three are None (unless a face repeats a vertex).

    Raises
    ------
    InvalidInputError
        For a negative vertex index.
    """
    return _engine.surface_analysis(_faces(faces), components)


def pinches(faces):
    """Non-manifold edges ``(k, 2)`` and pinched vertices (not on those edges) of a mesh.

    Both int64 and sorted: the edges ``(a, b)``, ``a < b``, by ``(a, b)``.
    """
    return _engine.pinches(_faces(faces))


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

    Raises
    ------
    InvalidInputError
        For a negative vertex index.

    Notes
    -----
    Computed by the engine (``engine/src/topology.cpp``): one counting sort
    of the ``3 m`` corners by vertex, then one pass over the vertices: the
    edges at each vertex grouped locally (fans around it by a tiny
    union-find), union-find over faces (components) and boundary vertices
    (loops). Linear time apart from the union-finds; the GIL is released.
    """
    return SurfaceTopology(*_engine.surface_counts(_faces(faces)))
