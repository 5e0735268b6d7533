"""surface_topology on meshes whose answer is known, and against PyMeshLab's own measures."""

import numpy as np
import pytest

from lexfilter.reconstruction import surface_topology
from lexfilter.reconstruction._topology import pinches

TET = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])  # outward oriented


def test_tetrahedron_surface():
    t = surface_topology(TET)
    assert (t.n_faces, t.n_edges, t.n_vertices) == (4, 6, 4)
    assert t.watertight and t.manifold and t.oriented and t.genus == 0
    assert t.euler_characteristic == 2 and t.components == 1 and t.boundary_loops == 0


def test_disk_has_one_boundary_loop():
    t = surface_topology(TET[:3])
    assert not t.watertight and t.boundary_edges == 3 and t.boundary_loops == 1
    assert t.euler_characteristic == 1 and t.genus is None


def test_flipped_face_is_not_oriented():
    bad = TET.copy()
    bad[0] = bad[0][::-1]
    t = surface_topology(bad)
    assert t.watertight and not t.oriented and t.genus is None


def test_two_tetrahedra_pinched_at_a_vertex():
    other = TET + 3
    other[other == 3] = 0
    faces = np.vstack([TET, other])
    t = surface_topology(faces)
    assert t.nonmanifold_vertices == 1 and t.nonmanifold_edges == 0 and not t.manifold
    assert t.components == 2
    edges, verts = pinches(faces)
    assert edges.shape == (0, 2) and verts.tolist() == [0]


def test_edge_in_four_faces():
    wing = np.array([[0, 1, 4], [0, 4, 5], [1, 5, 4], [0, 5, 1]])
    faces = np.vstack([TET, wing])
    t = surface_topology(faces)
    assert t.nonmanifold_edges == 1 and t.watertight and not t.manifold
    edges, verts = pinches(faces)
    assert edges.tolist() == [[0, 1]] and verts.size == 0


@pytest.mark.parametrize("make, genus", [("create_sphere", 0), ("create_torus", 1)])
def test_against_pymeshlab(make, genus):
    pymeshlab = pytest.importorskip("pymeshlab")
    ms = pymeshlab.MeshSet()
    getattr(ms, make)()
    ms.meshing_merge_close_vertices()
    f = ms.current_mesh().face_matrix()
    t = surface_topology(f)
    ref = ms.get_topological_measures()
    assert t.genus == ref["genus"] == genus
    assert t.n_edges == ref["edges_number"]
    assert t.boundary_edges == ref["boundary_edges"] == 0
    assert t.components == ref["connected_components_number"] == 1


def test_empty():
    t = surface_topology(np.zeros((0, 3), dtype=np.int64))
    assert t.n_faces == 0 and not t.watertight
