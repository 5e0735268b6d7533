"""The CGAL Delaunay backend (lexfilter.geometry._cgal).

Agreement with scipy's qhull on general-position clouds, validity on
degenerate clouds (grid, cospherical, duplicates), clear errors, and a
canonical output that sequential and parallel insertion share. The backend
is the engine's Delaunay (engine/src/delaunay.cpp, ``lexfilter._engine``).
"""

import numpy as np
import pytest
from scipy.spatial import ConvexHull, Delaunay

from lexfilter._errors import BackendUnavailableError, DegenerateInputError, InvalidInputError
from lexfilter.geometry import _cgal
from lexfilter.geometry._cgal import cgal_available, cgal_delaunay

from _clouds import fibonacci_sphere

SKIP_REASON = ("the engine lexfilter._engine does not import "
               "(apt-get install libcgal-dev libgmp-dev libtbb-dev && "
               "pip install --force-reinstall .)")


@pytest.fixture(scope="module")
def ext():
    # importorskip-style, but also for a built module that fails to import
    # (pytest >= 8.2 importorskip only skips on ModuleNotFoundError)
    try:
        from lexfilter import _engine
    except ImportError as exc:
        pytest.skip(f"{SKIP_REASON}: {exc}")
    return _engine


# ---------------------------------------------------------------- helpers


def signed_volumes(points, tets):
    a, b, c, d = (points[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0


def faces_opposite(tets):
    """(t, 4, 3) sorted vertex triples: face k of tet j omits vertex k."""
    others = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])
    return np.sort(tets[:, others], axis=2)


def check_triangulation(points, tets, nbrs):
    """Assert a valid triangulation of the convex hull; return its hull faces."""
    t = tets.shape[0]
    assert tets.dtype == np.int64 and nbrs.dtype == np.int64
    assert tets.shape == nbrs.shape == (t, 4)
    vol = signed_volumes(points, tets)
    assert (vol > 0).all(), f"{int((vol <= 0).sum())} tetrahedra not positively oriented"
    assert vol.sum() == pytest.approx(ConvexHull(points).volume, rel=1e-9)

    faces = faces_opposite(tets).reshape(-1, 3)
    uniq, inverse, counts = np.unique(faces, axis=0, return_inverse=True,
                                      return_counts=True)
    inverse = inverse.ravel()
    assert counts.max() <= 2, "a triangle is shared by more than two tetrahedra"
    # neighbour across (j, k) must be the other tetrahedron with that face
    owner = np.repeat(np.arange(t), 4)
    order = np.argsort(inverse, kind="stable")
    first = np.full(uniq.shape[0], -1)
    second = np.full(uniq.shape[0], -1)
    starts = np.searchsorted(inverse[order], np.arange(uniq.shape[0]))
    first[:] = owner[order[starts]]
    two = counts == 2
    second[two] = owner[order[starts[two] + 1]]
    other = np.where(first[inverse] == owner, second[inverse], first[inverse])
    np.testing.assert_array_equal(nbrs.reshape(-1), other)
    hull = uniq[counts == 1]
    assert (nbrs == -1).sum() == hull.shape[0]
    return hull


def as_tuple_set(simplices):
    return set(map(tuple, np.sort(simplices, axis=1).tolist()))


def cospherical_integer_points(r=45):
    """All integer points with x^2 + y^2 + z^2 == r^2: exactly cospherical."""
    k = np.arange(-r, r + 1)
    x, y, z = np.meshgrid(k, k, k, indexing="ij")
    on = x * x + y * y + z * z == r * r
    return np.stack([x[on], y[on], z[on]], axis=1).astype(np.float64)


def grid_points(m=5):
    k = np.arange(m, dtype=np.float64)
    return np.stack(np.meshgrid(k, k, k, indexing="ij"), axis=-1).reshape(-1, 3)


# ------------------------------------------------- general position: = qhull


@pytest.mark.parametrize("n", [100, 1000, 5000])
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("parallel", [False, True])
def test_same_tetrahedra_as_qhull(ext, n, seed, parallel):
    rng = np.random.default_rng(seed)
    points = rng.standard_normal((n, 3)) if seed % 2 else rng.random((n, 3))
    tets, nbrs, rep = cgal_delaunay(points, parallel=parallel)
    ref = Delaunay(points)
    assert tets.shape[0] == ref.simplices.shape[0]
    assert as_tuple_set(tets) == as_tuple_set(ref.simplices)
    np.testing.assert_array_equal(rep, np.arange(n))
    hull = check_triangulation(points, tets, nbrs)
    assert as_tuple_set(hull) == as_tuple_set(ConvexHull(points).simplices)


@pytest.mark.parametrize("seed", [3, 4])
def test_same_neighbours_as_qhull(ext, seed):
    """neighbors[j, k] is opposite tets[j, k], as in scipy's Delaunay."""
    points = np.random.default_rng(seed).random((2000, 3))
    tets, nbrs, _ = cgal_delaunay(points)
    ref = Delaunay(points)
    row_of = {s: j for j, s in enumerate(map(tuple, np.sort(ref.simplices, 1).tolist()))}
    ours = [row_of[s] for s in map(tuple, np.sort(tets, 1).tolist())]
    ours = np.array(ours)  # our row -> scipy row
    for j in range(0, tets.shape[0], 7):
        sj = ref.simplices[ours[j]]
        for k in range(4):
            kk = int(np.flatnonzero(sj == tets[j, k])[0])
            theirs = ref.neighbors[ours[j], kk]
            assert (nbrs[j, k] == -1) == (theirs == -1)
            if theirs != -1:
                assert ours[nbrs[j, k]] == theirs


def test_tetrahedron_exact(ext):
    """The unit corner tetrahedron: one positively oriented row, no neighbours."""
    tets, nbrs, rep = cgal_delaunay(np.eye(4, 3))
    np.testing.assert_array_equal(tets, [[0, 1, 3, 2]])
    np.testing.assert_array_equal(nbrs, [[-1, -1, -1, -1]])
    np.testing.assert_array_equal(rep, [0, 1, 2, 3])


# ------------------------------------------------------- degenerate inputs


DEGENERATE = {
    "grid5": lambda: grid_points(5),
    "cube_corners_and_centre": lambda: np.vstack([grid_points(2), [[0.5, 0.5, 0.5]]]),
    "cospherical_integer": cospherical_integer_points,
    "fibonacci_sphere": lambda: fibonacci_sphere(500),
}


@pytest.mark.parametrize("parallel", [False, True])
@pytest.mark.parametrize("name", sorted(DEGENERATE))
def test_degenerate_valid(ext, name, parallel):
    points = DEGENERATE[name]()
    tets, nbrs, rep = cgal_delaunay(points, parallel=parallel)
    check_triangulation(points, tets, nbrs)
    np.testing.assert_array_equal(rep, np.arange(len(points)))
    np.testing.assert_array_equal(np.unique(tets), np.arange(len(points)))


@pytest.mark.parametrize("name", ["grid5", "cospherical_integer"])
def test_degenerate_independent_of_point_order(ext, name):
    """Symbolic perturbation: relabelled input gives the relabelled result."""
    points = DEGENERATE[name]()
    perm = np.random.default_rng(7).permutation(len(points))
    tets, _, _ = cgal_delaunay(points)
    tets_p, _, _ = cgal_delaunay(points[perm])
    assert as_tuple_set(perm[tets_p]) == as_tuple_set(tets)


@pytest.mark.parametrize("parallel", [False, True])
@pytest.mark.parametrize("base", ["random", "grid5"])
def test_duplicates_map_to_twin(ext, base, parallel):
    rng = np.random.default_rng(11)
    single = rng.random((300, 3)) if base == "random" else grid_points(5)
    m = len(single)
    perm = rng.permutation(2 * m)
    points = np.vstack([single, single])[perm]  # every point twice, shuffled
    tets, nbrs, rep = cgal_delaunay(points, parallel=parallel)
    check_triangulation(points, tets, nbrs)
    # twins: input rows i, j with perm[i] % m == perm[j] % m
    source = perm % m
    twin_min = np.full(m, 2 * m)
    np.minimum.at(twin_min, source, np.arange(2 * m))
    np.testing.assert_array_equal(rep, twin_min[source])
    vertices = np.unique(tets)
    np.testing.assert_array_equal(vertices, np.sort(twin_min))
    np.testing.assert_array_equal(vertices, np.flatnonzero(rep == np.arange(2 * m)))
    # the same triangulation as the one without duplicates, relabelled
    tets1, _, _ = cgal_delaunay(single, parallel=parallel)
    inv = np.empty(m, dtype=np.int64)
    inv[source[twin_min]] = twin_min
    assert as_tuple_set(tets) == as_tuple_set(inv[tets1])


def test_negative_zero_is_a_duplicate(ext):
    points = np.vstack([np.eye(4, 3), [[-0.0, 0.0, -0.0]]])
    tets, _, rep = cgal_delaunay(points)
    np.testing.assert_array_equal(rep, [0, 1, 2, 3, 3])
    assert 4 not in tets


# ------------------------------------------------------------- bad input


@pytest.mark.parametrize("points, error, match", [
    (np.zeros((0, 3)), InvalidInputError, "at least 1 points"),
    (np.eye(3), DegenerateInputError, "at least 4 points"),
    (np.c_[np.random.default_rng(0).random((20, 2)), np.ones(20)],
     DegenerateInputError, "coplanar"),
    (np.outer(np.arange(10.0), [1.0, 2.0, 3.0]), DegenerateInputError, "collinear"),
    (np.ones((6, 3)), DegenerateInputError, "identical"),
    (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, np.nan], [1, 1, 1.0]]),
     InvalidInputError, "NaN"),
    (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, np.inf], [1, 1, 1.0]]),
     InvalidInputError, "NaN or infinite"),
    (np.zeros((5, 2)), InvalidInputError, r"shape \(n, 3\)"),
    ([["a", "b", "c"]] * 4, InvalidInputError, "float coordinates"),
])
def test_bad_input(ext, points, error, match):
    with pytest.raises(error, match=match):
        cgal_delaunay(points)


@pytest.mark.parametrize("points, error, match", [
    (np.eye(3), DegenerateInputError, "at least 4 points"),
    (np.c_[np.eye(5)[:, :2], np.zeros(5)], DegenerateInputError, "coplanar"),
    (np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [np.nan, 0, 0]]), InvalidInputError,
     "NaN"),
    (np.zeros((5, 2)), ValueError, r"shape \(n, 3\)"),
])
def test_engine_raises_typed_errors(ext, points, error, match):
    """The raw engine call raises the typed errors (nothing silently repaired)."""
    with pytest.raises(error, match=match):
        ext.delaunay_3d(points, 1)


def test_unavailable_backend_has_install_hint(monkeypatch):
    monkeypatch.setattr(_cgal, "_module", None)
    monkeypatch.setattr(_cgal, "_import_error", ImportError("no module _engine"))
    assert not cgal_available()
    with pytest.raises(BackendUnavailableError,
                       match="apt-get install libcgal-dev libgmp-dev libtbb-dev"):
        cgal_delaunay(np.eye(4, 3))


# ----------------------------------------------------- canonical output


def star_points(rng, n=3000):
    # a centre in every tetrahedron: its bucket of the canonical sort (rows
    # by smallest label, the centre is label 0) holds thousands of rows
    v = rng.standard_normal((n, 3))
    v *= (1 + 0.01 * rng.random((n, 1))) / np.linalg.norm(v, axis=1, keepdims=True)
    return np.vstack([np.zeros((1, 3)), v])


@pytest.mark.parametrize("name", ["random", "grid12", "cospherical_integer", "duplicates",
                                  "star"])
def test_sequential_parallel_identical(ext, name):
    rng = np.random.default_rng(5)
    points = {
        "random": lambda: rng.random((20000, 3)),
        "star": lambda: star_points(rng),
        "grid12": lambda: grid_points(12),
        "cospherical_integer": cospherical_integer_points,
        "duplicates": lambda: np.repeat(rng.random((3000, 3)), 2, axis=0)[
            rng.permutation(6000)],
    }[name]()
    seq = cgal_delaunay(points, parallel=False)
    again = cgal_delaunay(points, parallel=False)
    par = cgal_delaunay(points, parallel=True)
    for a, b, c in zip(seq, again, par):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
    tets = seq[0]
    key = np.sort(tets, axis=1)
    assert (np.diff(key[:, 0]) >= 0).all()
    assert np.all(np.lexsort(key.T[::-1]) == np.arange(len(key)))  # rows sorted
    assert (tets[:, 0] < tets[:, 1]).all() and (tets[:, 1] < tets[:, 2:].min(1)).all()
    if name == "star":
        assert (tets[:, 0] == 0).sum() > 1000
        check_triangulation(points, seq[0], seq[1])


def test_accepts_non_contiguous_and_integer_input(ext):
    points = np.asfortranarray(np.random.default_rng(9).integers(0, 50, (200, 3)))
    ref = cgal_delaunay(np.ascontiguousarray(points, dtype=np.float64))
    got = cgal_delaunay(points)
    for a, b in zip(ref, got):
        np.testing.assert_array_equal(a, b)
