"""The benchmark's test shapes (benchmarks/shapes.py): each truth mesh is a closed,
connected 2-manifold of the genus the shape was built for."""

import numpy as np
import pytest

pytest.importorskip("pymeshlab")
shapes = pytest.importorskip("benchmarks.shapes")

SYNTHETIC = [n for n in shapes.shape_names(include_cgal=False)
             if not n.startswith("pml_") and not n.endswith("_vertices")]
VERTICES = [n for n in shapes.shape_names(include_cgal=False) if n.endswith("_vertices")]
PUBLIC = [n for n in shapes.shape_names(include_cgal=True) if n.startswith(("pml_", "cgal_"))]


def test_at_least_30_closed_shapes():
    assert len(SYNTHETIC) + len(PUBLIC) >= 30


def _measured_genus(v, f):
    import pymeshlab
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=v, face_matrix=f))
    t = ms.get_topological_measures()
    assert t["boundary_edges"] == 0 and t["is_mesh_two_manifold"]
    assert t["connected_components_number"] == 1
    return t["genus"]


@pytest.mark.parametrize("name", SYNTHETIC)
def test_synthetic_truth_genus(name):
    # a coarser marching-cubes grid (8x fewer voxels) keeps this quick; the full
    # grid is checked the same way by every build of the benchmark
    s = shapes.make_shape(name, voxel_scale=2.0)
    assert _measured_genus(s.vertices, s.faces) == s.genus
    designed = {"porous_g56": 56, "porous_g64": 64, "sponge_3x3x3": 81, "ladder_g3": 3,
                "wire_cube_g5": 5}
    if name.startswith("multitorus_g"):
        assert s.genus == int(name[len("multitorus_g"):])
    elif name in designed:
        assert s.genus == designed[name]
    elif "g2" in name:
        assert s.genus == 2
    assert s.points.ndim == 2 and s.points.shape[1] == 3 and np.isfinite(s.points).all()


@pytest.mark.parametrize("name", PUBLIC)
def test_public_mesh_genus(name):
    if name.startswith("cgal_") and not shapes.cgal_available():
        pytest.skip("CGAL's data meshes need Debian's libcgal-demo")
    s = shapes.make_shape(name)
    assert _measured_genus(s.vertices, s.faces) == s.genus
    assert s.points.shape[0] == np.unique(s.faces).size


def test_generators_are_deterministic():
    a = shapes.make_shape("sparse_g2_300a", voxel_scale=2.0)
    b = shapes.make_shape("sparse_g2_300a", voxel_scale=2.0)
    np.testing.assert_array_equal(a.points, b.points)
    assert a.points.shape == (300, 3)


def test_noise_and_outliers_are_added():
    s = shapes.make_shape("g3_noise1_out5", voxel_scale=2.0)
    clean = 4000 * 3
    assert s.points.shape[0] == round(clean / 0.95)
    assert s.noise == 0.01 and s.outliers == 0.05 and not s.dense


def test_dense_criterion():
    s = shapes.make_shape("multitorus_g1", voxel_scale=2.0)
    # 2500 points on a torus of area 4 pi^2 R r: h = sqrt(A / n), f = r = 0.25
    assert s.spacing == pytest.approx(np.sqrt(4 * np.pi ** 2 * 0.6 * 0.25 / 2500), rel=0.05)
    assert s.rho == pytest.approx(s.spacing / 0.25) and s.dense
    assert not shapes.make_shape("sparse_g2_300a", voxel_scale=2.0).dense


def test_unknown_shape_names_the_known_ones():
    with pytest.raises(KeyError, match="multitorus_g0"):
        shapes.make_shape("no_such_shape")


def test_the_48_shapes_keep_their_names_and_order():
    names = shapes.shape_names(include_cgal=True)
    assert names[:48] == SYNTHETIC + PUBLIC
    assert len(SYNTHETIC) == 29 and names[48:] == VERTICES


def test_every_dense_synthetic_family_has_mesh_vertex_variants():
    assert VERTICES == [f"{n}_vertices" for n in shapes.VERTEX_VARIANTS]
    families = {shapes.shape_family(n) for n in shapes.VERTEX_VARIANTS}
    assert families == {"multi-torus", "thin limbs", "porous", "density"}
    assert {shapes.shape_family(n) for n in VERTICES} == {"mesh vertices"}


@pytest.mark.parametrize("name", ["multitorus_g0", "ladder_g3", "pml_bone", "cgal_eight"])
def test_shape_family_without_building(name):
    if name.startswith("cgal_") and not shapes.cgal_available():
        pytest.skip("CGAL's data meshes need Debian's libcgal-demo")
    assert shapes.shape_family(name) == shapes.make_shape(name, voxel_scale=2.0).family


@pytest.mark.parametrize("name", ["multitorus_g2", "ladder_g3", "wire_cube_g5"])
def test_mesh_vertex_cloud_is_the_truth_mesh_vertices(name):
    random = shapes.make_shape(name, voxel_scale=2.0)
    s = shapes.make_shape(f"{name}_vertices", voxel_scale=2.0)
    assert s.family == "mesh vertices" and s.vertex_cloud and not random.vertex_cloud
    assert _measured_genus(s.vertices, s.faces) == s.genus == random.genus
    # every vertex is referenced, and the cloud is exactly the vertices
    assert np.unique(s.faces).size == s.vertices.shape[0]
    np.testing.assert_array_equal(s.points, s.vertices)
    assert s.dense and s.rho <= shapes.VERTEX_RHO + 0.02
    assert s.feature_size == random.feature_size
    # the target edge length gives about the random variant's number of points
    assert 0.8 < s.points.shape[0] / random.points.shape[0] < 1.25


def test_mesh_vertex_density_change_is_ten_to_one():
    s = shapes.make_shape("torus_density10_vertices", voxel_scale=2.0)
    x = s.vertices[s.faces].mean(axis=1)[:, 0]
    density = []
    for part in (x <= 0, x > 0):
        f = s.faces[part]
        density.append(np.unique(f).size / shapes._areas(s.vertices, f).sum())
    assert 7 < density[1] / density[0] < 13
    # the spacing is the sparse half's
    assert s.spacing == pytest.approx(density[0] ** -0.5, rel=0.05)
