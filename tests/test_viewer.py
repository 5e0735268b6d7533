"""The seeding viewer: SeedingSession without a GPU, SeedingViewer on polyscope's mock backend."""

import numpy as np
import pytest

from lexfilter import InvalidInputError, SeedError
from lexfilter.io import read_pickpoints, split_seeds
from lexfilter.viewer import SeedingSession, SeedingViewer


def sphere(n, seed=0):
    p = np.random.default_rng(seed).normal(size=(n, 3))
    return p / np.linalg.norm(p, axis=1, keepdims=True)


@pytest.fixture(scope="module")
def cloud():
    return sphere(3000)


@pytest.fixture
def session(cloud):
    return SeedingSession(cloud, backend="qhull", path="/tmp/ball.ply")


def equator(points, k=8):
    a = 2 * np.pi * np.arange(k) / k
    target = np.c_[np.cos(a), np.sin(a), np.zeros(k)]
    return [int(np.argmin(np.linalg.norm(points - t, axis=1))) for t in target]


# --- SeedingSession --------------------------------------------------------------------------

def test_click_seeds_land_inside_and_outside(session, cloud):
    v = int(np.argmax(cloud[:, 0]))  # seen from +x, looking along -x
    inside = session.seed_from_click("inside", v, [-1.0, 0.0, 0.0])
    outside = session.seed_from_click("outside", v, [-1.0, 0.0, 0.0])
    assert np.linalg.norm(inside) < 0.3  # halfway to the back of the sphere
    assert 1.0 < np.linalg.norm(outside) < 1.0 + session.spacing
    assert session.seed_from_click("boundary", v, [-1.0, 0.0, 0.0]) == v


def test_inside_click_on_a_silhouette_is_refused(session, cloud):
    v = int(np.argmax(cloud[:, 0]))
    with pytest.raises(InvalidInputError, match="does not meet the cloud again"):
        session.seed_from_click("inside", v, [1.0, 0.0, 0.0])  # looking away from the cloud


def test_add_undo_clear(session):
    session.add_seed("inside", [0.0, 0.0, 0.0])
    session.add_seed("outside", [0.0, 0.0, 2.0])
    session.add_seed("boundary", 5)
    session.add_seed("boundary", session.points[7] + 1e-4)  # snaps to vertex 7
    np.testing.assert_array_equal(session.boundary, [5, 7])
    assert session.undo() == "boundary"
    assert session.undo() == "boundary"
    assert session.undo() == "outside"
    assert session.status == "1 inside, 0 outside, 0 boundary"
    session.add_seed("boundary", 3)
    session.clear("boundary")
    assert session.inside.shape == (1, 3) and session.boundary.size == 0
    session.clear()
    assert session.undo() is None and session.inside.shape == (0, 3)


@pytest.mark.parametrize("kind, value, kwargs, match", [
    ("sideways", [0, 0, 0], {}, "seed kind must be one of"),
    ("inside", 4, {}, "needs `view_dir`"),
    ("inside", [0, 0, np.nan], {}, "3 finite coordinates"),
    ("boundary", 10 ** 6, {}, "out of range"),
    ("inside", 4, {"view_dir": [0, 0, 0]}, "non-zero finite vector"),
])
def test_bad_seeds(session, kind, value, kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        session.add_seed(kind, value, **kwargs)


def test_repeated_boundary_vertex_refused(session):
    session.add_seed("boundary", 3)
    with pytest.raises(InvalidInputError, match="already a boundary vertex"):
        session.add_seed("boundary", 3)


def test_closed_rerun_reuses_the_delaunay(session, cloud):
    session.add_seed("inside", [0.0, 0.0, 0.0])
    first = session.run("closed")
    assert first.topology.watertight and first.topology.genus == 0
    assert first.faces.shape[0] == 2 * cloud.shape[0] - 4
    assert {"delaunay", "dual_graph", "order", "orientation"} <= set(
        session.reconstructor.timings)
    session.undo()
    session.add_seed("inside", [0.1, 0.2, 0.0])
    second = session.run("closed")
    assert "delaunay" not in second.info.timings and "order" not in second.info.timings
    np.testing.assert_array_equal(np.sort(np.sort(first.faces, 1), 0),
                                  np.sort(np.sort(second.faces, 1), 0))
    assert session.status.startswith("closed: 5996 faces, watertight, genus 0")


def test_closed_without_inside_seed_uses_persistence(session):
    assert session.run("closed").seeds.source == "persistence"


def test_open_patch_bounded_by_clicked_polyline(session, cloud):
    loop = equator(cloud)
    for v in loop:
        session.add_seed("boundary", v)
    res = session.run("open")
    assert res.topology.boundary_loops == 1 and res.topology.euler_characteristic == 1
    assert set(loop) <= set(res.boundary_edges.ravel().tolist())


def test_run_errors(session):
    session.add_seed("boundary", 1)
    with pytest.raises(InvalidInputError, match="at least 3 boundary vertices"):
        session.run("open")
    with pytest.raises(InvalidInputError, match="`mode` must be one of"):
        session.run("sideways")
    session.add_seed("inside", [0.0, 0.0, 5.0])
    with pytest.raises(SeedError, match="outside the convex hull"):
        session.run("closed")
    assert session.result is None


def test_progress_reports_each_stage_once(session):
    session.add_seed("inside", [0.0, 0.0, 0.0])
    lines = []
    session.run("closed", progress=lines.append)
    assert [ln.split(" (")[0] for ln in lines[:4]] == [
        "Delaunay triangulation", "dual graph", "sorting the triangles", "orienting tetrahedra"]
    lines.clear()
    session.run("closed", progress=lines.append)
    assert lines == ["lexicographic min cut (union-find)..."]


def test_saved_pp_feeds_the_closed_filter(session, tmp_path):
    pymeshlab = pytest.importorskip("pymeshlab")
    session.add_seed("inside", [0.0, 0.0, 0.0])
    session.add_seed("outside", [0.0, 0.0, 3.0])
    pp = session.save_pp(str(tmp_path / "ball_picked_points.pp"))
    picked = read_pickpoints(pp)
    assert picked.names == ("in1", "out1")
    inside, outside = split_seeds(picked)
    np.testing.assert_array_equal(inside, session.inside)
    np.testing.assert_array_equal(outside, session.outside)
    mine = session.run("closed")
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=session.points))
    ms.generate_surface_reconstruction_lexicographic_closed(seedsource="pickpoints", ppfile=pp)
    np.testing.assert_array_equal(np.sort(np.sort(ms.current_mesh().face_matrix(), 1), 0),
                                  np.sort(np.sort(mine.faces, 1), 0))


def test_boundary_pp_round_trip(session, cloud, tmp_path):
    for v in equator(cloud):
        session.add_seed("boundary", v)
    pp = session.save_pp(str(tmp_path / "b.pp"), which="boundary")
    other = SeedingSession(cloud, backend="qhull")
    other.load_pp(pp, which="boundary")
    np.testing.assert_array_equal(other.boundary, session.boundary)


def test_save_mesh_round_trip(session, tmp_path):
    pymeshlab = pytest.importorskip("pymeshlab")
    with pytest.raises(InvalidInputError, match="run a reconstruction first"):
        session.save_mesh(str(tmp_path / "none.ply"))
    session.add_seed("inside", [0.0, 0.0, 0.0])
    session.run("closed")
    path = session.save_mesh(str(tmp_path / "mesh.ply"))
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(path)
    np.testing.assert_array_equal(ms.current_mesh().face_matrix(), session.faces)
    assert ms.current_mesh().vertex_number() == session.points.shape[0]


def test_default_paths(session):
    assert session.default_path("seeds") == "/tmp/ball_picked_points.pp"
    assert session.default_path("mesh") == "/tmp/ball_lexicographic_closed.ply"


# --- SeedingViewer on polyscope's mock backend ----------------------------------------------

@pytest.fixture(scope="module")
def ps():
    polyscope = pytest.importorskip("polyscope", reason="needs polyscope (lexfilter[viewer])")
    try:
        polyscope.init("openGL_mock")
    except Exception as exc:  # older polyscope without the mock backend
        pytest.skip(f"polyscope has no openGL_mock backend: {exc}")
    polyscope.set_frame_tick_limit_fps_mode("ignore_limits")  # every frame_tick runs a frame
    yield polyscope
    polyscope.remove_all_structures()


def facing_vertex(ps, points):
    """The cloud vertex nearest to the camera (it faces the camera)."""
    cam = np.asarray(ps.get_view_camera_parameters().get_position())
    return int(np.argmin(np.linalg.norm(points - cam, axis=1)))


def test_viewer_clicks_run_and_show_mesh(ps, cloud, tmp_path):
    ps.remove_all_structures()
    session = SeedingSession(cloud, backend="qhull", path=str(tmp_path / "ball.ply"))
    viewer = SeedingViewer(session)
    viewer.register()
    ps.frame_tick()  # draws the widgets once
    assert ps.has_point_cloud("cloud")
    v = facing_vertex(ps, cloud)
    viewer.set_kind("inside")
    viewer.on_cloud_click(v)  # what the callback does with polyscope's pick
    viewer.set_kind("outside")
    viewer.on_cloud_click(v)
    ps.frame_tick()
    assert ps.has_point_cloud("inside seeds") and ps.has_point_cloud("outside seeds")
    assert viewer.on_run("closed")
    viewer.wait(60)
    ps.frame_tick()
    assert viewer.message == ""
    assert ps.has_surface_mesh("reconstruction")
    assert session.result.topology.watertight and session.faces.shape[0] == 5996
    viewer.on_save_mesh()
    viewer.on_save_seeds()
    assert viewer.message.startswith("saved ")
    assert (tmp_path / "ball_lexicographic_closed.ply").exists()
    assert (tmp_path / "ball_picked_points.pp").exists()


def test_viewer_open_patch_and_errors_in_status(ps, cloud):
    ps.remove_all_structures()
    session = SeedingSession(cloud, backend="qhull")
    viewer = SeedingViewer(session)
    viewer.register()
    viewer.set_kind("boundary")
    loop = equator(cloud)
    viewer.on_cloud_click(loop[0])
    viewer.on_cloud_click(loop[0])
    assert "already a boundary vertex" in viewer.message
    viewer.on_run("open")
    viewer.wait(60)
    assert "at least 3 boundary vertices" in viewer.message and session.status == "run failed"
    for v in loop[1:]:
        viewer.on_cloud_click(v)
    ps.frame_tick()
    assert ps.has_curve_network("boundary polyline")
    viewer.on_run("open")
    viewer.wait(60)
    ps.frame_tick()
    assert ps.has_surface_mesh("reconstruction")
    assert session.result.topology.boundary_loops == 1
    viewer.on_undo()
    viewer.on_clear()
    ps.frame_tick()
    assert not ps.has_point_cloud("boundary seeds")
