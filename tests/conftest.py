"""Tiny exact fixtures with their full simplex lists spelled out, and random complexes.

Run the tests from the repository root with ``python3 -m pytest tests``.
"""

from itertools import combinations
from types import SimpleNamespace

import numpy as np
import pytest


def pytest_collection_modifyitems(items):
    """Under pytest-xdist (README: ``-n auto --dist loadgroup``), every test of the
    MeshLab host modules runs on one worker: they (re)build the plugins in the one
    ``build/plugin-<host>`` tree and start MeshLab, which keeps one settings file;
    two workers doing that at once would race. Without xdist the mark does nothing."""
    for item in items:
        if item.path.name.startswith("test_meshlab_"):
            item.add_marker(pytest.mark.xdist_group("meshlab_hosts"))


@pytest.fixture
def tetrahedron_boundary():
    """The boundary of a tetrahedron: a 2-sphere with 4 vertices, 6 edges, 4 triangles."""
    return SimpleNamespace(
        vertices=np.array([[0], [1], [2], [3]], dtype=np.int64),
        edges=np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]], dtype=np.int64),
        triangles=np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]], dtype=np.int64),
    )


@pytest.fixture
def octahedron():
    """The octahedron surface; antipodal (non-adjacent) pairs are 0-1, 2-3, 4-5.

    6 vertices, 12 edges, 8 triangles.
    """
    return SimpleNamespace(
        vertices=np.arange(6, dtype=np.int64).reshape(6, 1),
        edges=np.array([[0, 2], [0, 3], [0, 4], [0, 5], [1, 2], [1, 3], [1, 4], [1, 5],
                        [2, 4], [2, 5], [3, 4], [3, 5]], dtype=np.int64),
        triangles=np.array([[0, 2, 4], [0, 2, 5], [0, 3, 4], [0, 3, 5],
                            [1, 2, 4], [1, 2, 5], [1, 3, 4], [1, 3, 5]], dtype=np.int64),
    )


@pytest.fixture
def square_with_diagonal():
    """The unit square 0-1-2-3 split by the diagonal 0-2: 4 vertices, 5 edges, 2 triangles."""
    return SimpleNamespace(
        points=np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]),
        vertices=np.array([[0], [1], [2], [3]], dtype=np.int64),
        edges=np.array([[0, 1], [1, 2], [2, 3], [0, 3], [0, 2]], dtype=np.int64),
        triangles=np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64),
        boundary=np.array([[0, 1], [1, 2], [2, 3], [0, 3]], dtype=np.int64),
    )


def _random_simplices(rng, n_vertices, k, p):
    cand = np.array(list(combinations(range(n_vertices), k)), dtype=np.int64)
    return cand[rng.random(len(cand)) < p]


def _faces(simplices):
    """Sorted distinct facets of sorted simplices."""
    s = np.asarray(simplices, dtype=np.int64)
    if s.shape[0] == 0:
        return np.zeros((0, s.shape[1] - 1), dtype=np.int64)
    f = np.concatenate([np.delete(s, i, axis=1) for i in range(s.shape[1])])
    return np.unique(f, axis=0)


@pytest.fixture
def random_complex():
    """Factory: a random complex closed under faces, as its d- and (d+1)-simplices.

    ``random_complex(rng, d, n_vertices, p_top, p_extra)`` draws
    (d+1)-simplices with probability `p_top` and extra d-simplices with
    probability `p_extra`; returns ``(simplices, cofaces)``, both sorted rows,
    ``simplices`` = every d-simplex of the closure.
    """
    def make(rng, d, n_vertices, p_top, p_extra):
        top = _random_simplices(rng, n_vertices, d + 2, p_top)
        extra = _random_simplices(rng, n_vertices, d + 1, p_extra)
        simp = np.unique(np.concatenate([_faces(top), extra]), axis=0) \
            if top.size or extra.size else np.zeros((0, d + 1), np.int64)
        return simp, top
    return make


@pytest.fixture
def faces_of():
    """Factory: the sorted distinct facets of an array of sorted simplices."""
    return _faces


def _available_backends():
    from lexfilter.geometry._delaunay import _cgal_built
    return ["qhull", "cgal"] if _cgal_built() else ["qhull"]


@pytest.fixture(params=_available_backends())
def backend(request):
    """Each pipeline test runs on every Delaunay backend that is built (qhull always)."""
    return request.param


@pytest.fixture
def fast_backend():
    """The fastest built backend, for the few large-cloud tests (both are compared elsewhere)."""
    return _available_backends()[-1]
