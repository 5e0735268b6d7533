"""The C++ engine's geometry and closed pipeline against the Python API.

The engine's own front door (``lexfilter._engine.reconstruct_closed``, what
the MeshLab plugins call: engine/src/closed.cpp from the raw points) must
give, on every cloud, the faces of ``lexfilter.reconstruct_closed(...,
backend="cgal")`` with explicit markers row for row: the same sorted
triples, the same orientation, the same (triangle) order and rotation. Both
now run the engine's ClosedComplex, so this checks the two entry points
(numbering, seeds, output) agree; the independent oracle of the faces is
the numba pipeline's frozen output (tests/test_golden_outputs.py). The
stages are checked one by one against their Python references (``_order``,
``_dual``, ``_topology``, scipy's qhull).
"""

import warnings

import numpy as np
import pytest
from scipy.spatial import Delaunay

from lexfilter import reconstruct_closed
from lexfilter._errors import (DegenerateInputError, InvalidInputError, LexfilterError,
                               LexfilterWarning, SeedError)
from lexfilter.geometry._dual import delaunay_dual_graph
from lexfilter.geometry._order import triangle_order
from lexfilter.reconstruction._topology import surface_topology

import _references
from _clouds import sphere, torus

_engine = pytest.importorskip("lexfilter._engine")


# ---------------------------------------------------------------- clouds


def grid_shell(k):
    """Integer points on the surface of a k^3 cube: cospherical and equal-radius ties."""
    g = np.stack(np.meshgrid(*[np.arange(k)] * 3, indexing="ij"), -1).reshape(-1, 3)
    on = (g == 0).any(1) | (g == k - 1).any(1)
    return g[on].astype(np.float64)


def with_duplicates(points, seed, share=0.05):
    rng = np.random.default_rng(seed)
    extra = points[rng.choice(len(points), int(share * len(points)), replace=False)]
    out = np.r_[points, extra]
    return out[rng.permutation(len(out))]


def two_spheres(n, seed):
    a = sphere(n // 2, seed=seed)
    b = sphere(n - n // 2, seed=seed + 1, center=(3.0, 0.0, 0.0))
    return np.r_[a, b]


# (name, points, inside markers, outside markers)
def _cases():
    cases = []
    for seed in range(12):
        n = [500, 1500, 4000][seed % 3]
        sigma = [0.0005, 0.002, 0.01, 0.03][seed % 4]
        cases.append((f"sphere-{seed}", sphere(n, sigma=sigma, seed=seed), [[0, 0, 0]], None))
    for seed in range(6):  # far from the origin: the centroid translation matters
        p = sphere(2000, seed=100 + seed) * 50 + np.array([1e4, -3e3, 7e2])
        cases.append((f"far-sphere-{seed}", p, [[1e4, -3e3, 7e2]], None))
    for seed in range(6):
        p = torus(3000, seed=seed)
        cases.append((f"torus-{seed}", p, [[1.0, 0, 0], [-1.0, 0, 0]], [[0, 0, 0]]))
    for k in (5, 7, 9, 12):
        c = (k - 1) / 2
        cases.append((f"grid-shell-{k}", grid_shell(k), [[c + 0.1, c + 0.2, c + 0.3]], None))
    for seed in range(6):
        cases.append((f"duplicates-{seed}", with_duplicates(sphere(2000, seed=seed), seed),
                      [[0, 0, 0]], None))
    for seed in range(6):
        rng = np.random.default_rng(seed)
        p = sphere(2500, sigma=0.005, seed=200 + seed)
        inside = rng.normal(size=(5, 3))
        inside *= rng.uniform(0.05, 0.6, (5, 1)) / np.linalg.norm(inside, axis=1, keepdims=True)
        outside = rng.normal(size=(4, 3))
        outside = outside / np.linalg.norm(outside, axis=1, keepdims=True) * 1.5
        cases.append((f"random-markers-{seed}", p, inside, outside))
    for seed in range(4):
        cases.append((f"two-spheres-{seed}", two_spheres(3000, seed),
                      [[0, 0, 0], [3, 0, 0]], [[1.5, 0, 0]]))
    return cases


CASES = _cases()


def python_closed(points, inside, outside):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LexfilterWarning)
        return reconstruct_closed(points, inside=inside, outside=outside, backend="cgal")


@pytest.mark.parametrize("name, points, inside, outside", CASES, ids=[c[0] for c in CASES])
def test_closed_equals_python_pipeline(name, points, inside, outside):
    ref = python_closed(points, inside, outside)
    got = _engine.reconstruct_closed(points, np.asarray(inside, dtype=float),
                                     None if outside is None else np.asarray(outside, float))
    faces = got["faces"]
    assert faces.shape == ref.faces.shape and faces.shape[0] > 0
    # sorted triples, orientation, order and rotation: one array comparison
    np.testing.assert_array_equal(faces.astype(np.int64), ref.faces)
    assert got["topology"] == ref.topology.as_dict()
    assert got["seed_message"] == ref.seeds.message
    assert got["points_used"] == ref.info.points_used
    np.testing.assert_array_equal(got["dropped_points"], ref.info.dropped_points)
    assert got["n_tetrahedra"] == ref.info.n_tetrahedra
    assert got["n_triangles"] == ref.info.n_triangles
    assert got["inside_seeds"] == np.count_nonzero(ref.seeds.labels == 1)
    assert got["outside_seeds"] == np.count_nonzero(ref.seeds.labels == 0)


def test_faces_face_outwards_on_a_sphere():
    """Independent of the Python pipeline: every face's normal points away from the centre."""
    p = sphere(3000, sigma=0.001, seed=3)
    f = _engine.reconstruct_closed(p, np.zeros(3))["faces"]
    a, b, c = p[f[:, 0]], p[f[:, 1]], p[f[:, 2]]
    normal = np.cross(b - a, c - a)
    assert (np.einsum("ij,ij->i", normal, (a + b + c) / 3) > 0).all()


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_closed_same_for_any_thread_count(threads):
    p = torus(20000, seed=4)
    base = _engine.reconstruct_closed(p, np.array([1.0, 0, 0]), threads=1)
    got = _engine.reconstruct_closed(p, np.array([1.0, 0, 0]), threads=threads)
    np.testing.assert_array_equal(got["faces"], base["faces"])


def _pinching_torus(n=40000):
    """A noisy torus whose labelling's cut pinches (tests/test_labelling_pinches.py's
    torus_noise1, larger): ``seeds="auto"`` reruns the cut around its pinches."""
    rng = np.random.default_rng(1)
    u, v = rng.uniform(0, 2 * np.pi, size=(2, n))
    p = np.c_[(1 + 0.35 * np.cos(v)) * np.cos(u), (1 + 0.35 * np.cos(v)) * np.sin(u),
              0.35 * np.sin(v)]
    return p + rng.normal(scale=0.01, size=p.shape)


def test_clean_ups_same_for_any_thread_count():
    """make_manifold and insert_skipped_points read the vertex -> tetrahedra lists,
    built on ranges of tetrahedra from two threads on (interpolate.cpp,
    vertex_tetrahedra): the same faces, labels and reports as on one thread."""
    p = _pinching_torus()
    kw = {"make_manifold": True, "insert_skipped_points": True}
    one = _engine.reconstruct_closed(p, np.array([1.0, 0, 0]), threads=1, **kw)
    assert one["n_tetrahedra"] > 1 << 16  # the ranges are taken from 2**16 tetrahedra
    assert one["insertion"]["points_inserted"] > 0
    for threads in (2, 3):
        got = _engine.reconstruct_closed(p, np.array([1.0, 0, 0]), threads=threads, **kw)
        for key in ("faces", "tet_labels"):
            np.testing.assert_array_equal(got[key], one[key])
        for key in ("repair", "insertion", "topology"):
            assert got[key] == one[key], key


# the plain cut builds its faces on a second thread from this many triangles
# on (closed.cpp, kAlongsideTriangles), handed over in runs of kFaceCutRun,
# the worker woken every kWakeRuns runs
_ALONGSIDE_TRIANGLES, _CUT_RUN, _WAKE_RUNS = 16 * 4096, 4096, 8


@pytest.mark.parametrize("seeds", ["explicit", "auto"])
def test_cut_faces_built_alongside_same_for_any_thread_count(seeds, monkeypatch):
    """On two threads or more the cut's faces are built on the second one while the
    union-find runs (closed.cpp, FacesAlongside): the faces, their order, rotation
    and orientation, the local faces' topology, the labels and the seed report are
    those of one thread. ``auto`` also takes the labelling's pinch rounds, each a
    cut with its faces built alongside."""
    p = _pinching_torus()
    kw = {"inside": [[1.0, 0.0, 0.0]]} if seeds == "explicit" else {}
    runs = {}
    for threads in ("1", "2", "3"):
        monkeypatch.setenv("LEXFILTER_THREADS", threads)
        runs[threads] = _engine.ClosedComplex(p).reconstruct(seeds=seeds, **kw)
    one = runs["1"]
    assert one["n_triangles"] >= _ALONGSIDE_TRIANGLES  # the threaded path is taken
    assert len(one["faces"]) > 2 * _WAKE_RUNS * _CUT_RUN  # woken while the cut runs
    if seeds == "auto":
        assert "around pinches of the cut" in one["seed_message"]
    for threads in ("2", "3"):
        got = runs[threads]
        for key in ("faces", "tet_labels"):
            np.testing.assert_array_equal(got[key], one[key])
        for key in ("topology", "points_used", "seed_message", "inside_seeds",
                    "outside_seeds"):
            assert got[key] == one[key], key
        assert list(got["timings"]) == list(one["timings"])


def test_an_error_after_the_cut_stops_the_face_thread():
    """A progress callback that raises when the cut stage ends (the face thread
    still holds the last run and the ordering) ends the call with its error: the
    thread is stopped and joined (else the process would abort), and the complex
    gives the same faces on the next call."""
    p = _pinching_torus(10000)
    inside = [[1.0, 0.0, 0.0]]
    complex_ = _engine.ClosedComplex(p, threads=2)

    def progress(stage, seconds):
        if stage == "cut" and seconds is not None:
            raise RuntimeError("stopped after the cut")

    with pytest.raises(RuntimeError, match="stopped after the cut"):
        complex_.reconstruct(seeds="explicit", inside=inside, progress=progress)
    got = complex_.reconstruct(seeds="explicit", inside=inside)
    want = _engine.ClosedComplex(p, threads=1).reconstruct(seeds="explicit", inside=inside)
    assert want["n_triangles"] >= _ALONGSIDE_TRIANGLES
    np.testing.assert_array_equal(got["faces"], want["faces"])
    np.testing.assert_array_equal(got["tet_labels"], want["tet_labels"])


# ---------------------------------------------------------------- Delaunay


@pytest.mark.parametrize("seed", range(5))
def test_delaunay_same_tetrahedra_as_qhull(seed):
    p = np.random.default_rng(seed).random((3000, 3))
    tets, nbrs, rep, _, _ = _engine.delaunay_3d(p, 1)
    ref = Delaunay(p).simplices
    as_set = lambda t: set(map(tuple, np.sort(t, axis=1)))  # noqa: E731
    assert as_set(tets) == as_set(ref)
    np.testing.assert_array_equal(rep, np.arange(len(p)))


@pytest.mark.parametrize("name", ["random", "grid-shell", "duplicates"])
def test_delaunay_bit_identical_for_any_thread_count(name, monkeypatch):
    rng = np.random.default_rng(8)
    p = {"random": lambda: rng.random((30000, 3)), "grid-shell": lambda: grid_shell(14),
         "duplicates": lambda: np.repeat(rng.random((5000, 3)), 2, axis=0)}[name]()
    q = rng.random((50, 3))
    runs = [_engine.delaunay_3d(p, t, q) for t in (1, 2, 4)]
    monkeypatch.setenv("LEXFILTER_THREADS", "3")
    runs.append(_engine.delaunay_3d(p, 0, q))
    assert runs[-1][4] == 3  # the environment variable is honoured
    for run in runs[1:]:
        for a, b in zip(runs[0][:4], run[:4]):
            np.testing.assert_array_equal(a, b)


def test_default_threads_rule(monkeypatch):
    monkeypatch.delenv("LEXFILTER_THREADS", raising=False)
    assert _engine.stage_threads(0, 1000) == 1  # small work: never parallel by default
    assert _engine.stage_threads(5, 1000) == 5  # an explicit request is taken
    monkeypatch.setenv("LEXFILTER_THREADS", "2")
    assert _engine.stage_threads(0, 1000) == 2
    monkeypatch.setenv("LEXFILTER_THREADS", "two")
    with pytest.raises(InvalidInputError, match="LEXFILTER_THREADS must be a positive integer"):
        _engine.stage_threads(0, 1000)


def test_own_busy_threads_are_not_competition(monkeypatch):
    """Regression: stage_threads counted this process's own runnable threads (NumPy's BLAS
    threads spinning after a matrix product, any computing thread) as other work, and the
    whole pipeline then ran on one thread on an idle machine."""
    import os
    import threading
    if (os.cpu_count() or 1) < 2:
        pytest.skip("one core")
    monkeypatch.delenv("LEXFILTER_THREADS", raising=False)
    a = np.random.default_rng(0).random(2_000_000)
    stop = threading.Event()

    def spin():  # np.sort releases the GIL: this thread is runnable while it sorts
        while not stop.is_set():
            np.sort(a)

    pairs = []
    for _ in range(5):
        alone = _engine.stage_threads(0, 10**7)
        t = threading.Thread(target=spin)
        t.start()
        try:
            with_own = _engine.stage_threads(0, 10**7)
        finally:
            stop.set()
            t.join()
            stop.clear()
        pairs.append((alone, with_own))
    # another process's load shows in both calls of a pair; the own thread must not
    assert sum(w >= a for a, w in pairs) >= 3, pairs


def test_located_seed_contains_the_query():
    rng = np.random.default_rng(2)
    p = rng.random((2000, 3))
    q = np.r_[rng.random((200, 3)) * 0.9 + 0.05, [[5.0, 5, 5]]]
    tets, _, _, located, _ = _engine.delaunay_3d(p, 1, q)
    assert located[-1] == -1  # beyond the hull
    for x, t in zip(q[:-1], located[:-1]):
        a, b, c, d = p[tets[t]]
        lam = np.linalg.solve(np.c_[b - a, c - a, d - a], x - a)
        assert lam.min() >= -1e-12 and lam.sum() <= 1 + 1e-12


# ---------------------------------------------------------------- order, dual, topology


def delaunay_triangles(points):
    t = Delaunay(points).simplices
    tri = np.concatenate([t[:, [0, 1, 2]], t[:, [0, 1, 3]], t[:, [0, 2, 3]], t[:, [1, 2, 3]]])
    return np.unique(np.sort(tri, axis=1), axis=0)


@pytest.mark.parametrize("name", ["random", "grid", "grid-shell", "sphere"])
def test_order_ranks_identical_to_python(name):
    rng = np.random.default_rng(11)
    if name == "grid":  # many exactly equal R_B and R_C: the tie rules decide
        p = np.stack(np.meshgrid(*[np.arange(6.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
        p += rng.normal(size=p.shape) * 1e-9 * (rng.random(p.shape) < 0.1)
    else:
        p = {"random": lambda: rng.random((800, 3)), "grid-shell": lambda: grid_shell(8),
             "sphere": lambda: sphere(800, seed=1) + 100.0}[name]()
    tri = delaunay_triangles(p)
    tri = tri[rng.permutation(len(tri))]
    tri = np.take_along_axis(tri, rng.permuted(np.tile([0, 1, 2], (len(tri), 1)), axis=1), 1)
    want = _references.triangle_order(p, tri)
    np.testing.assert_array_equal(_engine.triangle_order(p, tri), want)
    np.testing.assert_array_equal(_engine.triangle_order(p, tri, threads=2), want)
    np.testing.assert_array_equal(triangle_order(p, tri), want)
    rb, rc = _engine.triangle_radii(p, tri)
    ref_rb, ref_rc = _references.triangle_radii(p, tri)
    np.testing.assert_array_equal(rb, ref_rb)  # bit for bit, not approximately
    np.testing.assert_array_equal(rc, ref_rc)


def test_order_has_ties_to_break():
    """The grid case above does exercise the tie rules (equal R_B, equal R_C)."""
    p = np.stack(np.meshgrid(*[np.arange(6.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    rb, rc = _engine.triangle_radii(p, delaunay_triangles(p))
    assert np.unique(rb).size < rb.size / 10
    keys = np.unique(np.c_[rb, rc], axis=0)
    assert keys.shape[0] < rb.size / 10


@pytest.mark.parametrize("seed", range(3))
def test_dual_graph_identical_to_python(seed):
    p = sphere(2000, seed=seed)
    tets, nbrs, _, _, _ = _engine.delaunay_3d(p, 1)
    tri, edges, opp, n_tets = _engine.dual_graph(tets, nbrs)
    ref_tri, ref_edges, ref_opp, ref_n = _references.dual_graph(tets, nbrs)
    assert n_tets == ref_n
    np.testing.assert_array_equal(tri, ref_tri)
    np.testing.assert_array_equal(edges, ref_edges)
    np.testing.assert_array_equal(opp, ref_opp)
    checked = delaunay_dual_graph(tets, nbrs)  # the validating front end: the same arrays
    np.testing.assert_array_equal(checked.opposite, ref_opp)


def test_dual_graph_refuses_asymmetric_neighbours():
    tets, nbrs, _, _, _ = _engine.delaunay_3d(sphere(200, seed=0), 1)
    nbrs = nbrs.copy()
    j = int(np.flatnonzero((nbrs >= 0).any(1))[0])
    k = int(np.flatnonzero(nbrs[j] >= 0)[0])
    nbrs[j, k] = (nbrs[j, k] + 1) % len(tets) if nbrs[j, k] + 1 != j else (j + 2) % len(tets)
    with pytest.raises(InvalidInputError, match="`neighbors` is not symmetric"):
        _engine.dual_graph(tets, nbrs)


def _meshes():
    tet = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    rng = np.random.default_rng(0)
    return {
        "tetrahedron": tet,
        "two-tetrahedra": np.r_[tet, tet + 4],
        "open": tet[:3],
        "flipped-face": np.r_[tet[:3], [[1, 3, 2]]],
        "pinched": np.r_[tet, tet + 3],  # two tetrahedra sharing vertex 3
        "nonmanifold-edge": np.r_[tet, [[0, 1, 4], [0, 1, 5]]],
        "random": rng.integers(0, 30, (60, 3)),
        "sphere-surface": python_closed(sphere(800, seed=2), [[0, 0, 0]], None).faces,
        "torus-surface": python_closed(torus(2000, seed=1), [[1, 0, 0]], None).faces,
    }


@pytest.mark.parametrize("name", list(_meshes()))
def test_topology_identical_to_python(name):
    faces = _meshes()[name]
    if name == "random":  # drop faces repeating a vertex (not a triangle)
        faces = faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
                      & (faces[:, 0] != faces[:, 2])]
    assert _engine.surface_topology(faces) == surface_topology(faces).as_dict()


# ---------------------------------------------------------------- errors


def _python_error(points, inside, outside=None):
    with pytest.raises(LexfilterError) as info:
        python_closed(points, inside, outside)
    return info.value


@pytest.mark.parametrize("points, inside, error", [
    (np.r_[sphere(100, seed=0), [[np.nan, 0, 0]]], [[0, 0, 0]], InvalidInputError),
    (np.r_[sphere(100, seed=0), [[0, np.inf, 0]], [[np.inf, 0, 0]]], [[0, 0, 0]],
     InvalidInputError),
    (np.r_[sphere(100, seed=0), [[0, 2e50, 0]]], [[0, 0, 0]], InvalidInputError),
    (np.eye(3), [[0, 0, 0]], DegenerateInputError),
    (np.c_[np.random.default_rng(0).random((50, 2)), np.zeros(50)], [[0.5, 0.5, 0]],
     DegenerateInputError),
    (sphere(300, seed=1), [[0, 0, 0], [3.0, 0, 0]], SeedError),
    (sphere(300, seed=1), [[1e-05, 2.5e16, 100000.0]], SeedError),
    (sphere(300, seed=1), [[0.125, -0.0, 1e16]], SeedError),
])
def test_errors_match_python(points, inside, error):
    ref = _python_error(points, inside)
    assert type(ref) is error
    with pytest.raises(error) as info:
        _engine.reconstruct_closed(points, np.asarray(inside, dtype=float))
    assert str(info.value) == str(ref)


def test_inside_and_outside_in_one_tetrahedron():
    p = sphere(300, seed=1)
    inside, outside = [[0.01, 0.02, 0.03]], [[0.011, 0.02, 0.03]]
    ref = _python_error(p, inside, outside)
    with pytest.raises(SeedError) as info:
        _engine.reconstruct_closed(p, np.asarray(inside), np.asarray(outside))
    # the tetrahedron's number is in each pipeline's own numbering
    # (the Python one numbers the points along a Morton curve first)
    prefix = "seeds with different labels (0 and 1) fall in the same place, tetrahedron "
    assert str(ref).startswith(prefix) and str(info.value).startswith(prefix)
    assert str(info.value).endswith("; move one of them")


def test_no_inside_marker_uses_the_labelling():
    # issue 19: without an inside marker the engine seeds from its labelling
    r = _engine.reconstruct_closed(sphere(300, seed=1), None)
    assert r["seed_message"].startswith("inside/outside labelling")
    assert r["topology"]["watertight"] and r["topology"]["genus"] == 0


@pytest.mark.parametrize("name", ["grid-shell", "far-sphere", "duplicates"])
def test_reconstructor_stages_from_the_engine_equal_the_references(name):
    """The Reconstructor's engine-backed dual graph and order (Morton-numbered
    internally, ties on the input numbering) equal the NumPy references."""
    from lexfilter.reconstruction import Reconstructor

    p = {"grid-shell": lambda: grid_shell(9),
         "far-sphere": lambda: sphere(3000, seed=5) * 10 + 1e4,
         "duplicates": lambda: with_duplicates(sphere(2000, seed=6), 6)}[name]()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LexfilterWarning)
        rec = Reconstructor(p, backend="cgal", reuse=False)
        tt = rec.tetrahedralization
    ref_tri, ref_edges, ref_opp, _ = _references.dual_graph(tt.tetrahedra, tt.neighbors)
    for a, b in [(rec.dual.triangles, ref_tri), (rec.dual.dual_edges, ref_edges),
                 (rec.dual.opposite, ref_opp)]:
        np.testing.assert_array_equal(a, b)
    # the order on the caller's numbering: points and triangles back in input rows
    in_input = np.empty_like(rec.local_points)
    in_input[rec.point_ids] = rec.local_points
    np.testing.assert_array_equal(
        rec.order, _references.triangle_order(in_input, rec.point_ids[ref_tri]))


# ---------------------------------------------------------------- oriented faces

_OUTWARD = np.array([[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]])  # face opposite vertex k


def reference_oriented_faces(complex_, labels):
    """ClosedComplex.oriented_faces in NumPy: the triangles whose two sides differ in
    label, in the triangle order, facing out of the higher label (into the finite
    tetrahedron when the outside is higher), input rows, smallest index first."""
    tets = complex_.tetrahedralization()[0]
    _, edges, opposite, n_tets = complex_.dual_graph()
    rows = complex_.order()
    u, v = edges[rows, 0], edges[rows, 1]
    keep = labels[u] != labels[v]
    rows, u, v = rows[keep], u[keep], v[keep]
    outside_higher = (labels[v] > labels[u]) & (v == n_tets)
    first = (labels[u] > labels[v]) | outside_higher
    x = np.where(first, u, v)
    o = np.where(first, opposite[rows, 0], opposite[rows, 1])
    k = np.argmax(tets[x] == o[:, None], axis=1)
    faces = np.take_along_axis(tets[x], _OUTWARD[k], axis=1)
    faces[outside_higher] = faces[outside_higher][:, [0, 2, 1]]
    faces = complex_.point_ids[faces]
    shift = np.argmin(faces, axis=1)
    return np.take_along_axis(faces, (shift[:, None] + np.arange(3)) % 3, axis=1)


@pytest.mark.parametrize("seed", range(4))
def test_oriented_faces_of_any_labelling_equal_the_reference(seed):
    """Random labellings, the outside labelled lowest, highest or in between."""
    rng = np.random.default_rng(seed)
    c = _engine.ClosedComplex(sphere(1500, seed=seed), threads=1)
    t = c.tetrahedralization()[0].shape[0]
    labels = np.r_[rng.integers(0, 3, t), [0, 2, 1, 2][seed]].astype(np.int32)
    got = c.oriented_faces(labels)
    assert got.shape[0] > 0
    np.testing.assert_array_equal(got, reference_oriented_faces(c, labels))


def test_oriented_faces_of_the_outside_reverse_the_hull():
    """The hull between the tetrahedra and the outside, both ways round: the same
    triangles in the same order, opposite orientations (out of the higher side)."""
    c = _engine.ClosedComplex(sphere(800, seed=9), threads=1)
    t = c.tetrahedralization()[0].shape[0]
    out = c.oriented_faces(np.r_[np.ones(t), [0]].astype(np.int32))
    into = c.oriented_faces(np.r_[np.zeros(t), [1]].astype(np.int32))
    assert out.shape[0] > 0
    np.testing.assert_array_equal(into, out[:, [0, 2, 1]])


def test_oriented_faces_of_the_cut_equal_the_reconstruction():
    c = _engine.ClosedComplex(torus(6000, seed=2), threads=1)
    r = c.reconstruct(seeds="explicit", inside=np.array([[1.0, 0.0, 0.0]]))
    labels = np.r_[r["tet_labels"], [0]].astype(np.int32)
    np.testing.assert_array_equal(c.oriented_faces(labels), r["faces"])
@pytest.mark.parametrize("name", ["sphere", "grid-shell"])
def test_plain_cut_needs_no_dual_graph_and_agrees_with_it(name):
    """The plain cut (no reuse, no clean-up) runs on face codes: the complex
    builds no dual graph (56 bytes a triangle) until something walks it; the
    dual-graph paths (the forest of reuse, oriented_faces of the labels) give
    the same faces."""
    p = {"sphere": lambda: sphere(2000, seed=3), "grid-shell": lambda: grid_shell(9)}[name]()
    inside = p.mean(axis=0)[None, :]
    c = _engine.ClosedComplex(p)
    plain = c.reconstruct(seeds="explicit", inside=inside)
    stages = [s for s, _ in c.stage_timings()]
    assert "order" in stages and "dual_graph" not in stages
    labels = np.r_[plain["tet_labels"], 0].astype(np.int32)  # the outside: label 0
    np.testing.assert_array_equal(c.oriented_faces(labels), plain["faces"])
    assert "dual_graph" in [s for s, _ in c.stage_timings()]
    reused = c.reconstruct(seeds="explicit", inside=inside, reuse=True)
    np.testing.assert_array_equal(reused["faces"], plain["faces"])
    assert plain["n_triangles"] == c.dual_graph()[0].shape[0]


@pytest.mark.parametrize("name", ["noisy-sphere", "grid-shell", "torus"])
def test_contracted_cut_equals_the_cut_on_the_spanning_forest(name):
    """The plain cut unites each tetrahedron with its largest neighbour before
    its pass (lexicographic_partition_of_faces_contracted); the reused
    complex cuts on the maximum spanning forest of the whole order: many
    markers on both sides (seed tetrahedra everywhere, ties on the grid)
    give the same faces and labels."""
    p = {"noisy-sphere": lambda: sphere(3000, sigma=0.02, seed=8),
         "grid-shell": lambda: grid_shell(9).astype(float),
         "torus": lambda: torus(3000, seed=4)}[name]()
    rng = np.random.default_rng(6)
    tets = _engine.delaunay_3d(p, threads=1)[0]
    for trial in range(3):
        # markers at the centroids of 80 distinct tetrahedra, half of them each side
        chosen = rng.choice(len(tets), 80, replace=False)
        at = p[tets[chosen]].mean(axis=1)
        inside, outside = at[:40], at[40:]
        c = _engine.ClosedComplex(p)
        plain = c.reconstruct(seeds="explicit", inside=inside, outside=outside)
        assert "forest" not in [s for s, _ in c.stage_timings()]
        reused = c.reconstruct(seeds="explicit", inside=inside, outside=outside, reuse=True)
        assert "forest" in [s for s, _ in c.stage_timings()]
        assert plain["faces"].shape[0] > 0
        np.testing.assert_array_equal(plain["faces"], reused["faces"])
        np.testing.assert_array_equal(plain["tet_labels"], reused["tet_labels"])
