"""The engine's seed sources against their NumPy references.

The C++ engine (engine/src/voids.cpp, seeds.cpp, spatial.cpp) computes the
automatic voids, the normal-offset seeds and the k-label regions that
``lexfilter.reconstruct_closed`` uses. Each is checked here against a plain
reference: the NumPy/Python voids of ``_autoseeds`` (filtration values bit for
bit, every reported void's tetrahedron, birth, death, ratio and members), and
the normal / region seeds rebuilt with SciPy's KD-tree and a brute-force
barycentric point location, on both Delaunay backends.
"""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from lexfilter import Reconstructor, reconstruct_closed
from lexfilter._errors import SeedError
from lexfilter.reconstruction._autoseeds import delaunay_radius_values, persistent_voids

from _clouds import sphere, torus

_engine = pytest.importorskip("lexfilter._engine")


def _grid_shell(k, jitter, seed):
    rng = np.random.default_rng(seed)
    g = np.stack(np.meshgrid(*[np.arange(k)] * 3, indexing="ij"), -1).reshape(-1, 3)
    g = g[np.linalg.norm(g - (k - 1) / 2, axis=1) > (k - 1) / 2 - 1.5].astype(float)
    return g + jitter * rng.standard_normal(g.shape)


CLOUDS = {
    "nested-spheres": lambda: np.vstack([sphere(400, radius=0.5, seed=4),
                                         sphere(900, radius=1.0, seed=5)]),
    "torus": lambda: torus(1500, seed=3),
    "grid-shell": lambda: _grid_shell(7, 0.0, 0),          # ties in births and values
    "jittered-grid-shell": lambda: _grid_shell(7, 1e-3, 1),
    "noisy-sphere": lambda: sphere(1200, sigma=0.03, seed=8),
    "tiny-sphere": lambda: sphere(600, seed=9) * 1e-30,    # scaled by a power of two
}


@pytest.mark.parametrize("name", sorted(CLOUDS))
def test_numbering_equals_the_python_reconstructor(name):
    p = CLOUDS[name]()
    rec = Reconstructor(p, backend="qhull")  # NumPy's numbering, no engine involved yet
    c = _engine.ClosedComplex(p)
    np.testing.assert_array_equal(c.point_ids, rec.point_ids)
    np.testing.assert_array_equal(c.local_points, rec.local_points)
    np.testing.assert_array_equal(c.centroid, rec.centroid)
    assert c.scale == rec.scale


@pytest.mark.parametrize("name", sorted(CLOUDS))
def test_filtration_values_bit_for_bit(name, backend):
    rec = Reconstructor(CLOUDS[name](), backend=backend)
    tv, fv = rec.filtration_values  # the engine's
    ref_tv, ref_fv = delaunay_radius_values(rec.local_points, rec.tetrahedralization.tetrahedra,
                                            rec.dual)
    np.testing.assert_array_equal(tv, ref_tv)
    np.testing.assert_array_equal(fv, ref_fv)


@pytest.mark.parametrize("name", sorted(CLOUDS))
def test_voids_and_members_equal_the_reference(name, backend):
    rec = Reconstructor(CLOUDS[name](), backend=backend)
    got = rec.voids(top=8)
    t = rec.tetrahedralization
    ref = persistent_voids(rec.local_points, t.tetrahedra, t.neighbors, rec.dual,
                           values=delaunay_radius_values(rec.local_points, t.tetrahedra,
                                                         rec.dual), top=8)
    assert len(got) == len(ref) > 0
    for g, r in zip(got, ref):
        assert (g.tetrahedron, g.birth, g.death, g.persistence) == \
            (r.tetrahedron, r.birth, r.death, r.persistence)
        np.testing.assert_array_equal(g.members(), r.members())
    ratios = [v.persistence for v in got]
    assert ratios == sorted(ratios, reverse=True)


def _lattice(k):
    g = np.stack(np.meshgrid(*[np.arange(k)] * 3, indexing="ij"), -1).reshape(-1, 3)
    return g.astype(float)


@pytest.mark.parametrize("name", ["noisy-sphere-25k", "lattice-30"])
def test_voids_equal_for_any_thread_count(name):
    # big enough (300k+ triangles) for the radix sort's chunks and the
    # union-find pass on two threads; the lattice's equal values make long
    # runs of equal keys across the chunks
    p = sphere(25000, sigma=0.01, seed=2) if name == "noisy-sphere-25k" else _lattice(30)
    runs = [_engine.ClosedComplex(p, threads=k).voids(16) for k in (1, 2, 3)]
    assert len(runs[0]) > 0
    assert runs[0] == runs[1] == runs[2]
    if name == "noisy-sphere-25k":
        rec = Reconstructor(p, backend="cgal")  # the same numbering and triangulation
        t = rec.tetrahedralization
        ref = persistent_voids(rec.local_points, t.tetrahedra, t.neighbors, rec.dual,
                               values=delaunay_radius_values(rec.local_points, t.tetrahedra,
                                                             rec.dual), top=16)
        assert [v[:4] for v in runs[1]] == \
            [(r.tetrahedron, r.birth, r.death, r.persistence) for r in ref]


def _brute_locate(rec, queries):
    """Tetrahedron of each query by barycentric coordinates over every tetrahedron
    (generic queries: the largest smallest coordinate); -1 beyond the hull."""
    p = rec.local_points
    t = rec.tetrahedralization.tetrahedra
    local = (queries - rec.centroid) * rec.scale
    a = p[t[:, 0]]
    m = np.stack([p[t[:, 1]] - a, p[t[:, 2]] - a, p[t[:, 3]] - a], axis=2)
    ok = np.abs(np.linalg.det(m)) > 0
    inv = np.zeros_like(m)
    inv[ok] = np.linalg.inv(m[ok])
    out = []
    for q in local:
        lam = np.einsum("tij,tj->ti", inv, q - a)
        margin = np.minimum(lam.min(axis=1), 1 - lam.sum(axis=1))
        margin[~ok] = -np.inf
        j = int(np.argmax(margin))
        out.append(j if margin[j] > -1e-12 else -1)
    return np.array(out, dtype=np.int64)


def _reference_normal_seeds(rec, normals, max_seeds):
    length = np.linalg.norm(normals, axis=1)
    idx = np.flatnonzero(length > 0)
    idx = idx[np.linspace(0, idx.size - 1, min(max_seeds, idx.size)).astype(np.int64)]
    dist, _ = cKDTree(rec.local_points).query(rec.local_points[rec.to_internal(idx)], k=2)
    eps = 0.5 * dist[:, 1] / rec.scale
    unit = normals[idx] / length[idx, None]
    inf = rec.dual.infinite
    t_in = _brute_locate(rec, rec.points[idx] - eps[:, None] * unit)
    t_out = _brute_locate(rec, rec.points[idx] + eps[:, None] * unit)
    t_out[t_out < 0] = inf
    t_in = t_in[t_in >= 0]
    clash = np.intersect1d(t_in, t_out)
    return (np.setdiff1d(t_in, clash), np.union1d(np.setdiff1d(t_out, clash), [inf]),
            clash.size)


@pytest.mark.parametrize("name, max_seeds, flip", [
    ("sphere", 4096, 0.0), ("sphere", 97, 0.0), ("sphere", 1, 0.0),
    ("torus", 500, 0.0), ("sphere", 4096, 0.2),  # a fifth of the normals pointing inwards
])
def test_normal_seeds_equal_the_reference(name, max_seeds, flip, backend):
    rng = np.random.default_rng(11)
    if name == "sphere":
        p = sphere(700, sigma=0.01, seed=2)
        normals = p / np.linalg.norm(p, axis=1, keepdims=True)
    else:
        p = torus(900, seed=4)
        ring = p.copy()
        ring[:, 2] = 0
        ring *= 1.0 / np.linalg.norm(ring, axis=1, keepdims=True)
        normals = p - ring
    normals = normals * rng.uniform(0.5, 2.0, (len(p), 1))  # not unit: normalised inside
    normals[rng.random(len(p)) < flip] *= -1
    normals[::50] = 0.0  # zero normals are skipped
    rec = Reconstructor(p, backend=backend)
    r = rec.closed(normals=normals, seeds="normals", max_normal_seeds=max_seeds)
    t_in, t_out, clash = _reference_normal_seeds(rec, normals, max_seeds)
    assert r.seeds.source == "normals" and r.seeds.n_conflicts == clash
    np.testing.assert_array_equal(r.seeds.tetrahedra, np.r_[t_in, t_out])
    np.testing.assert_array_equal(r.seeds.labels, np.r_[np.ones(t_in.size), np.zeros(t_out.size)])


def test_normal_seeds_of_a_duplicated_point_clash():
    """A point with an exact copy is offset by 0 (its nearest other point is the copy):
    both offsets fall in one tetrahedron, which is dropped and counted."""
    p = sphere(500, seed=6)
    p = np.r_[p, p[:1]]
    normals = p / np.linalg.norm(p, axis=1, keepdims=True)
    with pytest.warns(Warning):
        rec = Reconstructor(p, backend="cgal")
        r = rec.closed(normals=normals, seeds="normals")
    t_in, t_out, clash = _reference_normal_seeds(rec, normals, 4096)
    assert clash >= 1 and r.seeds.n_conflicts == clash
    np.testing.assert_array_equal(r.seeds.tetrahedra, np.r_[t_in, t_out])


def test_region_seeds_equal_the_reference(backend):
    p = np.vstack([sphere(600, radius=0.5, seed=1), sphere(1200, radius=1.0, seed=2)])
    groups = [np.array([[0.0, 0.0, 0.0], [0.1, -0.1, 0.05]]), np.array([[0.75, 0.0, 0.0]])]
    outside = np.array([[0.0, 0.0, 3.0], [0.0, 0.0, -2.5]])  # beyond the hull: infinity
    rec = Reconstructor(p, backend=backend)
    r = rec.closed(regions=groups, outside=outside)
    inf = rec.dual.infinite
    out = _brute_locate(rec, outside)
    out[out < 0] = inf
    want_t = [np.union1d(out, [inf])] + [np.unique(_brute_locate(rec, g)) for g in groups]
    want_l = [np.full(w.size, k) for k, w in enumerate(want_t)]
    np.testing.assert_array_equal(r.seeds.tetrahedra, np.concatenate(want_t))
    np.testing.assert_array_equal(r.seeds.labels, np.concatenate(want_l))
    assert r.seeds.source == "regions" and set(np.unique(r.tet_labels)) == {0, 1, 2}
    # two nested surfaces: every label pair is separated
    assert r.topology.watertight and r.topology.components == 2


def test_region_in_the_outside_is_refused_with_todays_message():
    p = sphere(800, seed=3)
    with pytest.raises(SeedError, match=r"`regions\[1\]` seed 0 at \[5.0, 0.0, 0.0\] lies "
                                        r"outside the convex hull"):
        reconstruct_closed(p, regions=[[[0.0, 0, 0]], [[5.0, 0, 0]]])


@pytest.mark.parametrize("seeds, kwargs", [
    ("persistence", {}), ("explicit", {"inside": [[0.0, 0, 0]]}),
    ("normals", {"normals": True}), ("regions", {"regions": [[[0.0, 0, 0]]]}),
])
def test_reseeding_on_the_kept_forest_equals_a_fresh_engine_run(seeds, kwargs):
    """Reconstructor (reuse: the cut on the engine's kept spanning forest) against the
    engine's one-shot reconstruct_closed, seed source by seed source."""
    p = sphere(1500, sigma=0.005, seed=12)
    if kwargs.get("normals") is True:
        kwargs = {"normals": p / np.linalg.norm(p, axis=1, keepdims=True)}
    rec = Reconstructor(p, backend="cgal")  # reuse=True
    rec.closed(inside=[[0.2, 0.0, 0.0]])     # builds the forest
    source = "auto" if seeds == "regions" else seeds
    got = rec.closed(seeds=source, **kwargs)
    want = _engine.reconstruct_closed(p, seeds=source, **kwargs)
    np.testing.assert_array_equal(got.faces, want["faces"])
    np.testing.assert_array_equal(got.tet_labels, want["tet_labels"])
    np.testing.assert_array_equal(got.seeds.tetrahedra, want["seeds"]["tetrahedra"])
    assert got.seeds.message == want["seeds"]["message"]
    assert got.seeds.source == seeds
    assert "forest" not in got.info.timings  # kept from the first call


def test_automatic_labelling_seeds_equal_the_engines_own():
    """seeds="auto" without inside points: the Python API (Reconstructor, the cut on
    its kept complex) and the engine's one-shot reconstruct_closed both run the
    engine's "labelling" source, its trust checks included, and cut the same."""
    p = sphere(1500, sigma=0.002, seed=12)
    got = Reconstructor(p, backend="cgal").closed()
    want = _engine.reconstruct_closed(p)
    assert got.seeds.source == want["seeds"]["source"] == "labelling"
    np.testing.assert_array_equal(got.faces, want["faces"])
    np.testing.assert_array_equal(got.tet_labels, want["tet_labels"])
    key = lambda t, l: sorted(zip(t.tolist(), l.tolist()))  # noqa: E731
    assert key(got.seeds.tetrahedra, got.seeds.labels) == key(want["seeds"]["tetrahedra"],
                                                              want["seeds"]["labels"])
