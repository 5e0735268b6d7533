"""Both Delaunay backends give the same reconstructions on general-position clouds."""

import os

import numpy as np
import pytest

from lexfilter import BackendUnavailableError, reconstruct_closed, reconstruct_open
from lexfilter.geometry._delaunay import _cgal_built, delaunay_3d

from _clouds import core_circle, sphere, torus

needs_cgal = pytest.mark.skipif(not _cgal_built(), reason="CGAL extension not built "
                                "(apt-get install libcgal-dev libgmp-dev libtbb-dev, reinstall)")


def _face_set(faces):
    return {tuple(f) for f in np.sort(faces, axis=1)}


@needs_cgal
@pytest.mark.parametrize("seed", range(3))
def test_closed_identical_on_both_backends(seed):
    p = torus(8000, seed=seed)
    q = reconstruct_closed(p, inside=core_circle(4), backend="qhull")
    c = reconstruct_closed(p, inside=core_circle(4), backend="cgal")
    assert q.info.backend == "qhull" and c.info.backend == "cgal"
    assert _face_set(q.faces) == _face_set(c.faces)
    assert np.array_equal(q.faces, c.faces)  # same order and orientation too
    auto_q = reconstruct_closed(p, backend="qhull")
    auto_c = reconstruct_closed(p, backend="cgal")
    assert np.array_equal(auto_q.faces, auto_c.faces)


@needs_cgal
@pytest.mark.parametrize("seed", range(3))
def test_open_identical_on_both_backends(seed):
    p = sphere(6000, seed=seed)
    cap = np.flatnonzero(np.abs(p[:, 2] - 0.6) < 0.02)
    ang = np.arctan2(p[cap, 1], p[cap, 0])
    loop = cap[np.argsort(ang)]
    q = reconstruct_open(p, np.r_[loop, loop[0]], backend="qhull")
    c = reconstruct_open(p, np.r_[loop, loop[0]], backend="cgal")
    assert np.array_equal(q.faces, c.faces)
    assert q.routed_segments == c.routed_segments


@needs_cgal
def test_auto_means_cgal_when_built():
    assert delaunay_3d(sphere(100), backend="auto").backend == "cgal"


@needs_cgal
def test_degenerate_grid_valid_on_cgal():
    g = np.stack(np.meshgrid(*[np.arange(6.0)] * 3, indexing="ij"), -1).reshape(-1, 3)
    r = reconstruct_closed(g, inside=[[2.5, 2.5, 2.5]], backend="cgal")
    assert r.topology.watertight and r.topology.oriented


def test_cgal_requested_but_missing(monkeypatch):
    import lexfilter.geometry._delaunay as d
    monkeypatch.setattr(d, "_cgal_built", lambda: False)
    with pytest.raises(BackendUnavailableError, match="libcgal-dev"):
        reconstruct_closed(sphere(100), backend="cgal")
    assert d.delaunay_3d(sphere(100), backend="auto").backend == "qhull"


@pytest.mark.skipif(not os.environ.get("LEXFILTER_REQUIRE_CGAL"),
                    reason="set LEXFILTER_REQUIRE_CGAL=1 (CI does) to require the CGAL backend")
def test_cgal_backend_was_built_when_required():
    # CI installs libcgal-dev: a build that silently fell back to qhull must fail there
    assert _cgal_built()
