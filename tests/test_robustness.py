"""Hostile input, degenerate geometry, untrusted files and determinism (issue 8).

Every bad-input class listed in docs/robustness.md has a test here (or in
tests/test_fuzz.py); each fixed bug has a regression test marked so.
"""

import os
import subprocess
import sys

import numpy as np
import pytest

import lexfilter
from lexfilter import (BoundaryError, DegenerateInputError, FileFormatError, FilterScriptError,
                       InvalidInputError, LexfilterError, LexfilterWarning, NotABoundaryError,
                       SeedError, reconstruct_closed, reconstruct_open)
from lexfilter.core import (cotree_filling, lexicographic_min_cut, lexicographic_minimal_filling,
                            lexicographic_optimal_homologous_chain, lexicographic_partition)
from lexfilter.core._z2 import simplex_codes
from lexfilter.geometry._delaunay import _cgal_built, delaunay_3d
from lexfilter.io._mlx import read_filter_script, write_filter_script
from lexfilter.io._pickpoints import read_pickpoints
from lexfilter.io._xml import MAX_XML_BYTES, parse_xml

from _clouds import sphere

# every backend that is built (qhull always; CGAL when the extension compiled)
BACKENDS = (["cgal"] if _cgal_built() else []) + ["qhull"]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# ---------------------------------------------------------------- tiny inputs
EDGES = np.array([[0, 1], [1, 2], [2, 3], [3, 0], [0, 2]])
TET_TRI = np.array([[0, 1, 2], [0, 1, 3], [0, 2, 3], [1, 2, 3]])
SQ_EDGES = np.array([[0, 1], [1, 2], [2, 3], [0, 3], [0, 2]])
SQ_TRI = np.array([[0, 1, 2], [0, 2, 3]])


def _core_calls():
    """name -> (function, valid keyword arguments)."""
    return {
        "lmc": (lexicographic_min_cut, dict(n_vertices=4, edges=EDGES, order=np.arange(5),
                                            sources=[0], sinks=[2])),
        "partition": (lexicographic_partition, dict(n_vertices=4, edges=EDGES,
                                                    order=np.arange(5), seeds=[0, 2],
                                                    labels=[0, 1])),
        "cotree": (cotree_filling, dict(n_dual_vertices=2, dual_edges=np.array([[0, 1]] * 4),
                                        triangles=TET_TRI, order=[0, 1, 2, 3],
                                        cycle_edges=[[0, 1], [1, 2], [0, 2]])),
        "homologous": (lexicographic_optimal_homologous_chain,
                       dict(simplices=SQ_EDGES, cofaces=SQ_TRI, order=np.array([2, 3, 0, 1, 4]),
                            chain=[0, 1])),
        "filling": (lexicographic_minimal_filling,
                    dict(simplices=np.array([[0, 1, 2], [0, 2, 3], [0, 1, 3], [1, 2, 3]]),
                         order=np.array([2, 3, 0, 1]),
                         cycle=[[0, 1], [1, 2], [2, 3], [0, 3]])),
    }


def _hostile(good):
    g = np.asarray(good)
    ro = g.copy()
    ro.setflags(write=False)
    return {
        "ragged": [[0, 1], [2]] if g.ndim > 1 else [[0], [1, 2]],
        "object_str": np.array(["a"] * g.size, dtype=object).reshape(g.shape),
        "string": "0 1 2",
        "dict": {},
        "generator": (x for x in np.atleast_1d(g).tolist()),
        "none": None,
        "bool": g.astype(bool),
        "float_fraction": g.astype(float) + 0.5,
        "nan": np.full(g.shape, np.nan),
        "inf": np.full(g.shape, np.inf),
        "negative": -g - 1,
        "huge": g + 2 ** 40,
        "uint64_max": np.full(g.shape, 2 ** 64 - 1, dtype=np.uint64),
        "complex": g.astype(complex),
        "extra_dim": g[None],
        "transposed": g.T if g.ndim > 1 else np.atleast_1d(g)[:, None],
    }


CORE = _core_calls()
HOSTILE_CASES = [(name, arg, kind) for name, (_, kw) in CORE.items() for arg in kw
                 for kind in _hostile(kw[arg])]


@pytest.mark.parametrize("name,arg,kind", HOSTILE_CASES)
def test_core_hostile_arrays_raise_lexfilter_errors(name, arg, kind):
    """Only LexfilterError (a ValueError) escapes, never numpy/numba internals."""
    fn, kw = CORE[name]
    bad = _hostile(kw[arg])[kind]
    try:
        fn(**dict(kw, **{arg: bad}))
    except LexfilterError as exc:
        assert str(exc)  # a message, naming something
    # some hostile values are legal (e.g. a transposed square array); those
    # must simply not crash


@pytest.mark.parametrize("name", sorted(CORE))
def test_core_ragged_names_the_argument(name):
    """Regression: ragged lists crashed inside np.asarray with NumPy's message."""
    fn, kw = CORE[name]
    arg = next(iter(k for k in kw if np.ndim(kw[k]) >= 1))
    with pytest.raises(InvalidInputError, match=f"`{arg}` could not be read"):
        fn(**dict(kw, **{arg: [[0, 1], [2]]}))


@pytest.mark.parametrize("name", sorted(CORE))
@pytest.mark.parametrize("layout", ["list", "int32", "fortran", "noncontiguous", "readonly"])
def test_core_accepted_layouts_same_answer_and_inputs_untouched(name, layout):
    fn, kw = CORE[name]
    ref = fn(**kw)

    def convert(v):
        if np.ndim(v) == 0:
            return v
        a = np.asarray(v)
        if layout == "list":
            return a.tolist()
        if layout == "int32":
            return a.astype(np.int32)
        if layout == "fortran":
            return np.asfortranarray(a)
        if layout == "noncontiguous":
            return np.repeat(a, 2, axis=0)[::2]
        r = a.copy()
        r.setflags(write=False)
        return r

    args = {k: convert(v) for k, v in kw.items()}
    before = {k: np.array(v, copy=True) for k, v in args.items() if np.ndim(v)}
    got = fn(**args)
    for k, v in before.items():
        assert np.array_equal(np.asarray(args[k]), v), f"{k} was modified"
    if isinstance(ref, np.ndarray):
        assert np.array_equal(got, ref)
    else:
        assert np.array_equal(got.cut, ref.cut)


def test_cotree_huge_cycle_vertex_is_a_clear_error():
    """Regression: a cycle vertex id of 2**40 made np.bincount allocate 8 TiB (MemoryError)."""
    fn, kw = CORE["cotree"]
    with pytest.raises(InvalidInputError, match="`cycle_edges` has index"):
        fn(**dict(kw, cycle_edges=np.array(kw["cycle_edges"]) + 2 ** 40))
    with pytest.raises(NotABoundaryError, match="not edges of any triangle"):
        fn(**dict(kw, cycle_edges=[[0, 10 ** 6], [10 ** 6, 10 ** 6 + 1], [0, 10 ** 6 + 1]]))


def test_huge_integral_float_indices_do_not_wrap():
    """Regression (found by the long fuzz run): 1e19 as a float index wrapped to
    -2**63 in the int64 cast and was reported as a negative index."""
    fn, kw = CORE["lmc"]
    with pytest.raises(InvalidInputError, match="beyond the int64 range"):
        fn(**dict(kw, sources=[1e19]))


def test_simplex_codes_exact_for_huge_vertex_ids():
    """Regression: the prefix-rank fallback computed rank * base in int64 and overflowed."""
    h = 2 ** 62
    a = np.array([[0, 1, h], [0, 2, h], [1, 2, h], [0, 1, 2], [1, h - 1, h], [2, 3, 4]])
    (code,) = simplex_codes(a)
    want = sorted(range(len(a)), key=lambda i: tuple(a[i]))
    assert np.argsort(code).tolist() == want
    assert np.unique(code).size == len(a)


# ---------------------------------------------------------------- pipelines

@pytest.fixture(scope="module")
def cloud():
    return sphere(300, seed=4)


def _pts_variants(p):
    return {
        "ragged": [[0.0, 1.0, 2.0], [2.0]],
        "object_str": np.array([[1, "a", 3]] + p.tolist()[1:], dtype=object),
        "string": p.astype(str),
        "bool": p > 0,
        "complex": p.astype(complex),
        "dict": {},
        "generator": (x for x in p.tolist()),
        "nan": np.where(np.arange(p.size).reshape(p.shape) == 4, np.nan, p),
        "inf": np.where(np.arange(p.size).reshape(p.shape) == 4, -np.inf, p),
        "beyond_1e50": np.where(np.arange(p.size).reshape(p.shape) == 4, 1e300, p),
        "shape_2d": p[:, :2],
        "flat": p.ravel(),
        "extra_dim": p[None],
    }


POINT_ARGS = ["points", "inside", "outside", "normals", "regions", "open_points"]


@pytest.mark.parametrize("arg", POINT_ARGS)
@pytest.mark.parametrize("kind", sorted(_pts_variants(np.zeros((4, 3)))))
def test_pipeline_point_arguments(cloud, arg, kind):
    """Regression (seeds): ragged/str/dict/generator seeds crashed in np.asarray, complex
    coordinates were silently truncated to their real part, coordinates ~1e300 gave an
    IndexError in the point locator and an overflow in cKDTree."""
    bad = _pts_variants(cloud)[kind]
    if arg in ("inside", "outside", "regions") and kind in ("shape_2d", "flat", "extra_dim"):
        bad = _pts_variants(cloud[:5] * 0.1)[kind]
    with pytest.raises(LexfilterError) as info:
        if arg == "points":
            reconstruct_closed(bad, backend="qhull")
        elif arg == "open_points":
            reconstruct_open(bad, boundary=[0, 1, 2, 0], backend="qhull")
        elif arg == "regions":
            reconstruct_closed(cloud, regions=[bad], backend="qhull")
        elif arg == "outside":
            reconstruct_closed(cloud, inside=[0, 0, 0], outside=bad, backend="qhull")
        else:
            reconstruct_closed(cloud, **{arg: bad}, backend="qhull")
    assert isinstance(info.value, (InvalidInputError, SeedError))
    assert "`" in str(info.value)  # names the argument


@pytest.mark.parametrize("kind,match", [("complex", "complex dtype"), ("bool", "bool dtype"),
                                        ("string", "string dtype"),
                                        ("beyond_1e50", r"beyond ±1e\+50")])
def test_points_refused_not_repaired(cloud, kind, match):
    with pytest.raises(InvalidInputError, match=match):
        reconstruct_closed(_pts_variants(cloud)[kind], backend="qhull")


@pytest.mark.parametrize("kwargs,match", [
    (dict(min_persistence="a"), "`min_persistence` must be a real number"),
    (dict(min_persistence=None), "`min_persistence` must be a real number"),
    (dict(min_persistence=np.nan), "`min_persistence` must be finite"),
    (dict(min_persistence=0.5), "`min_persistence` must be >= 1"),
    (dict(min_point_share=np.nan), "`min_point_share` must be finite"),
    (dict(min_point_share=1.5), "`min_point_share` must be <= 1"),
    (dict(min_point_share="x"), "`min_point_share` must be a real number"),
    (dict(make_manifold="yes"), "`make_manifold` must be True or False"),
    (dict(make_manifold=None), "`make_manifold` must be True or False"),
    (dict(insert_skipped_points="yes"), "`insert_skipped_points` must be True or False"),
    (dict(seeds=np.array(["auto", "x"])), "`seeds` must be one of"),
    (dict(seeds=None), "`seeds` must be one of"),
    (dict(backend=["qhull"]), "`backend` must be"),
])
def test_closed_scalar_parameters(cloud, kwargs, match):
    """Regression: strings/None crashed with TypeError deep in the seeds; NaN silently
    disabled the point-share warning; 'yes' was taken as True."""
    kwargs.setdefault("backend", "qhull")
    with pytest.raises(InvalidInputError, match=match):
        reconstruct_closed(cloud, inside=[0, 0, 0], **kwargs)


@pytest.mark.parametrize("kwargs,exc,match", [
    (dict(boundary=[]), BoundaryError, "`boundary` is empty"),
    (dict(boundary=3), BoundaryError, "must be a closed polyline"),
    (dict(boundary={}), BoundaryError, "must be a closed polyline"),
    (dict(boundary="0120"), BoundaryError, "must be a closed polyline"),
    (dict(boundary=[[0, [1], 2, 0]]), InvalidInputError, r"`boundary\[0\]` could not be read"),
    (dict(boundary=np.zeros((2, 2, 2), dtype=int)), BoundaryError, "shape"),
    (dict(boundary=[0.5, 1, 2, 0.5]), InvalidInputError, "integer indices"),
    (dict(boundary=[-1, 1, 2, -1]), InvalidInputError, "negative index"),
    (dict(boundary=[2 ** 40, 1, 2, 2 ** 40]), InvalidInputError, "out of range"),
    (dict(boundary=[True, False, True, True]), InvalidInputError, "integer indices"),
    (dict(boundary=[0, 1, 2]), BoundaryError, "not closed"),
    (dict(boundary_edges=[[0, 1], [2]]), InvalidInputError, "`boundary_edges` could not be read"),
    (dict(boundary_vertices=[np.nan, 1, 2]), InvalidInputError, "integer indices"),
    (dict(boundary=[0, 1, 2, 0], complex="cech", radius="a"), InvalidInputError, "`radius`"),
    (dict(boundary=[0, 1, 2, 0], complex="cech", radius=[1]), InvalidInputError, "`radius`"),
    (dict(boundary=[0, 1, 2, 0], complex="cech", radius=np.inf), InvalidInputError, "`radius`"),
    (dict(boundary=[0, 1, 2, 0], complex=None), InvalidInputError, "`complex` must be one of"),
    (dict(boundary=[0, 1, 2, 0], make_manifold="x"), InvalidInputError, "`make_manifold`"),
])
def test_open_bad_boundaries_and_parameters(cloud, kwargs, exc, match):
    """Regression: empty/scalar/dict/ragged boundaries and non-numeric radii crashed with
    ValueError/TypeError from NumPy."""
    with pytest.raises(exc, match=match):
        reconstruct_open(cloud, backend="qhull", **kwargs)


@pytest.mark.parametrize("line,vertex", [([5, 1, 5, 5], 5), ([3, 1, 3, 2, 3], 3)])
def test_boundary_visiting_a_vertex_twice_names_it(cloud, line, vertex):
    """Regression (found by benchmarks/fuzz_long.py): the repeated vertex was looked up
    as body[vertex id]: an IndexError, or the wrong vertex named."""
    with pytest.raises(BoundaryError, match=f"visits vertex {vertex} twice"):
        reconstruct_open(cloud, boundary=line, backend="qhull")


@pytest.mark.parametrize("layout", ["list", "int32", "float32", "fortran", "noncontiguous",
                                    "readonly", "object"])
def test_pipeline_accepts_layouts_and_never_writes_inputs(cloud, layout):
    base = cloud.astype(np.float32).astype(np.float64)  # float32-exact values
    conv = {"list": lambda a: a.tolist(), "int32": lambda a: np.round(a * 1000).astype(np.int32),
            "float32": lambda a: a.astype(np.float32), "fortran": np.asfortranarray,
            "noncontiguous": lambda a: np.repeat(a, 2, axis=0)[::2],
            "readonly": lambda a: a.copy(), "object": lambda a: a.astype(object)}[layout]
    ref_pts = np.round(base * 1000) if layout == "int32" else base
    pts = conv(base)
    inside = np.zeros((1, 3))
    normals = ref_pts.copy()
    if isinstance(pts, np.ndarray):
        pts.setflags(write=False)
    for a in (inside, normals):
        a.setflags(write=False)
    snapshot = np.array(pts, dtype=np.float64, copy=True)
    ref = reconstruct_closed(ref_pts, inside=[[0, 0, 0]], backend="qhull")
    got = reconstruct_closed(pts, inside=inside, backend="qhull")
    assert np.array_equal(got.faces, ref.faces)
    got_n = reconstruct_closed(pts, normals=normals, backend="qhull")
    assert got_n.topology.watertight
    op = reconstruct_open(pts, boundary=np.array([0, 1, 2, 0], dtype=np.int32), backend="qhull")
    assert op.faces.shape[0] >= 1
    assert np.array_equal(np.array(pts, dtype=np.float64), snapshot)


def test_empty_meshset_is_a_clear_error():
    """Regression: the filters on an empty MeshSet raised PyMeshLab's 'no current Mesh'."""
    pymeshlab = pytest.importorskip("pymeshlab")
    with pytest.raises(pymeshlab.PyMeshLabException, match="at least one mesh loaded"):
        pymeshlab.MeshSet().generate_surface_reconstruction_lexicographic_closed()  # native
    ms = _python_filters(pymeshlab)()  # the Python implementation of the manifest
    with pytest.raises(InvalidInputError, match="the MeshSet has no layer"):
        ms.generate_surface_reconstruction_lexicographic_closed()
    with pytest.raises(InvalidInputError, match="the MeshSet has no layer"):
        ms.generate_surface_reconstruction_lexicographic_open()


def _python_filters(pymeshlab):
    """A MeshSet subclass bound to the Python implementation of our two filters
    (pymeshlab.MeshSet has the native ones when the plugin can do everything)."""
    from lexfilter.meshlab import register

    class PythonFilters(pymeshlab.MeshSet):
        pass

    register(PythonFilters)
    return PythonFilters


def test_filter_parameters_validated(cloud):
    pymeshlab = pytest.importorskip("pymeshlab")
    with pytest.raises(pymeshlab.InvalidEnumException, match="not valid"):  # native: PyMeshLab's
        native = pymeshlab.MeshSet()
        native.add_mesh(pymeshlab.Mesh(vertex_matrix=cloud))
        native.generate_surface_reconstruction_lexicographic_closed(seedsource=7)
    ms = _python_filters(pymeshlab)()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=cloud))
    for kw, match in [(dict(seedsource=7), "is not one of"), (dict(minpersistence="a"),
                                                               "expected a number"),
                      (dict(minpersistence=np.nan), "NaN"), (dict(bogus=1), "no parameter"),
                      (dict(makemanifold="maybe"), "expected a bool"),
                      (dict(insertskippedpoints=2), "expected a bool")]:
        with pytest.raises(FilterScriptError, match=match):
            ms.generate_surface_reconstruction_lexicographic_closed(**kw)
    with pytest.raises(InvalidInputError, match="`min_persistence` must be >= 1"):
        ms.generate_surface_reconstruction_lexicographic_closed(minpersistence=-1.0)
    assert ms.mesh_number() == 1  # nothing added on failure


# ---------------------------------------------------------------- degenerate geometry

@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kind,match", [
    ("coplanar", "coplanar"), ("collinear", "collinear|coplanar"),
    ("identical", "identical|coplanar|scale"), ("three", "at least 4 points")])
def test_flat_clouds_refused(backend, kind, match):
    p = sphere(200, seed=1)
    pts = {"coplanar": p * [1, 1, 0], "collinear": np.outer(np.arange(30.0), [1, 2, 3]),
           "identical": np.ones((10, 3)), "three": p[:3]}[kind]
    with pytest.raises(DegenerateInputError, match=match):
        reconstruct_closed(pts, inside=[0, 0, 0], backend=backend)


@pytest.mark.parametrize("backend", BACKENDS)
def test_many_duplicates_reported_and_same_surface(backend):
    """Regression (qhull): exact duplicates made qhull keep two copies of a point as
    vertices (flat tetrahedra) and drop another point; now deduplicated first."""
    p = sphere(400, seed=2)
    dup = np.r_[p, p[:300], p[:100]]  # 400 extra copies
    ref = reconstruct_closed(p, inside=[0, 0, 0], backend=backend)
    with pytest.warns(LexfilterWarning, match="400 of 800 points are not vertices"):
        got = reconstruct_closed(dup, inside=[0, 0, 0], backend=backend)
    assert got.info.dropped_points.size == 400
    # which copy of a duplicate stays a vertex is the backend's choice (CGAL: the first,
    # qhull: any); copies of p[i] are rows i, 400 + i, 700 + i
    canon = lambda f: np.unique(np.sort(f, axis=1), axis=0)  # noqa: E731
    assert np.array_equal(canon(got.faces % 400), canon(ref.faces))


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("offset,scale", [(1e6, 1.0), (1e6, 1e-3), (0.0, 1e-9), (0.0, 1e9),
                                          (-3e7, 1e2)])
def test_offsets_and_scales_give_the_same_surface(backend, offset, scale):
    p = sphere(500, seed=5)
    ref = reconstruct_closed(p, inside=[0, 0, 0], backend=backend)
    q = p * scale + offset
    got = reconstruct_closed(q, inside=[[offset] * 3], backend=backend)
    assert got.topology.watertight and got.topology.genus == 0
    assert got.info.points_used == 500
    assert np.allclose(got.info.translation, q.mean(axis=0))
    assert np.array_equal(got.faces, ref.faces)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("far", [1e3, 1e5])
def test_far_outliers_stay_outside(backend, far):
    p = sphere(500, seed=6)
    q = np.r_[p, [[far, 0, 0], [0, -far, 0], [0, 0, 10 * far]]]
    r = reconstruct_closed(q, inside=[0, 0, 0], backend=backend)
    assert r.topology.watertight and r.topology.genus == 0
    if backend == "qhull" and far == 1e5:
        # documented limit: at 1e5 x the object size qhull's inexact arithmetic leaves
        # ~100 non-Delaunay tetrahedra: the explicit-seed surface misses some points and
        # the automatic seed lands on a sliver; the user is warned (CGAL is exact)
        assert np.unique(r.faces).max() < 500
        with pytest.warns(LexfilterWarning, match="not vertices of the Delaunay"):
            reconstruct_closed(q, backend=backend)
        return
    assert np.unique(r.faces).tolist() == list(range(500))
    # the persistence voids still find the void (seeds="auto" before issue 19)
    auto = reconstruct_closed(q, backend=backend, seeds="persistence")
    assert np.array_equal(auto.faces, r.faces)
    labelled = reconstruct_closed(q, backend=backend)  # the labelling: the same sphere
    assert labelled.topology.watertight and labelled.topology.genus == 0
    assert np.unique(labelled.faces).tolist() == list(range(500))


def _cube_grid(k):
    return np.stack(np.meshgrid(*[np.arange(float(k))] * 3, indexing="ij"), -1).reshape(-1, 3)


def _octa_shell():
    """All signed permutations of (1, 2, 3): 48 exactly cospherical points."""
    from itertools import permutations, product
    return np.array(sorted({tuple(s * np.array(p)) for p in permutations([1, 2, 3])
                            for s in product([1, -1], repeat=3)}), dtype=np.float64)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("kind", ["grid", "cospherical"])
def test_massive_ties_deterministic_bit_for_bit(backend, kind):
    pts = _cube_grid(6) if kind == "grid" else _octa_shell()
    inside = [[2.4, 2.6, 2.5]] if kind == "grid" else [[0.1, 0.2, 0.3]]
    runs = [reconstruct_closed(pts, inside=inside, backend=backend, min_point_share=0)
            for _ in range(3)]
    assert all(r.faces.tobytes() == runs[0].faces.tobytes() for r in runs)
    assert all(r.tet_labels.tobytes() == runs[0].tet_labels.tobytes() for r in runs)
    assert runs[0].topology.watertight
    if kind == "cospherical":  # convex position: the hull, all 48 points
        assert np.unique(runs[0].faces).size == 48


@pytest.mark.skipif(not _cgal_built(), reason="CGAL extension not built")
def test_cgal_triangulation_permutation_invariant_even_with_ties():
    """CGAL's symbolic perturbation does not depend on insertion order: a cospherical
    grid is triangulated the same way after relabelling (qhull does not promise this)."""
    g = _cube_grid(7)
    perm = np.random.default_rng(3).permutation(len(g))
    canon = lambda t: np.unique(np.sort(t, axis=1), axis=0)  # noqa: E731
    a = delaunay_3d(g, backend="cgal").tetrahedra
    b = delaunay_3d(g[perm], backend="cgal").tetrahedra
    assert np.array_equal(canon(a), canon(perm[b]))


def test_exact_unit_sphere_with_automatic_seeds():
    """Exactly cospherical points: every circumradius ties up to rounding. The automatic
    seed is the whole void component before it fills (a single 'oldest' tetrahedron was
    an arbitrary surface sliver and gave a 4-face cut), so the full sphere comes out."""
    rng = np.random.default_rng(0)
    p = rng.normal(size=(500, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    auto = reconstruct_closed(p, backend="qhull")
    assert auto.topology.watertight and auto.info.points_used == 500
    r = reconstruct_closed(p, inside=[0, 0, 0], backend="qhull")
    assert r.topology.watertight and r.info.points_used == 500


# ---------------------------------------------------------------- determinism

def _canon_faces(faces):
    """Rotate each oriented triangle to start at its smallest vertex (keeps orientation)."""
    f = np.asarray(faces)
    k = np.argmin(f, axis=1)
    return np.stack([f[np.arange(len(f)), (k + i) % 3] for i in range(3)], axis=1)


@pytest.mark.parametrize("backend", BACKENDS)
def test_closed_permutation_invariant_on_tie_free_input(backend):
    p = sphere(600, seed=7)
    perm = np.random.default_rng(8).permutation(600)
    a = reconstruct_closed(p, inside=[0, 0, 0], backend=backend)
    b = reconstruct_closed(p[perm], inside=[0, 0, 0], backend=backend)
    # same oriented triangles in the same (increasing-order) sequence, after relabelling
    assert np.array_equal(_canon_faces(a.faces), _canon_faces(perm[b.faces]))
    auto_a = reconstruct_closed(p, backend=backend)
    auto_b = reconstruct_closed(p[perm], backend=backend)
    assert np.array_equal(_canon_faces(auto_a.faces), _canon_faces(perm[auto_b.faces]))


@pytest.mark.parametrize("backend", BACKENDS)
def test_open_permutation_invariant_on_tie_free_input(backend):
    p = sphere(400, seed=9)
    p = p[p[:, 2] > -0.3]
    ring = np.flatnonzero(np.abs(p[:, 2] + 0.2) < 0.1)
    ring = ring[np.argsort(np.arctan2(p[ring, 1], p[ring, 0]))]
    boundary = np.r_[ring, ring[:1]]
    perm = np.random.default_rng(10).permutation(len(p))
    inv = np.argsort(perm)
    a = reconstruct_open(p, boundary, backend=backend)
    b = reconstruct_open(p[perm], inv[boundary], backend=backend)
    assert np.array_equal(_canon_faces(a.faces), _canon_faces(perm[b.faces]))
    again = reconstruct_open(p, boundary, backend=backend)
    assert again.faces.tobytes() == a.faces.tobytes()


def test_cli_output_bytes_identical_across_runs(tmp_path):
    pytest.importorskip("pymeshlab")
    pts = sphere(400, seed=11)
    src = tmp_path / "cloud.xyz"
    np.savetxt(src, pts)
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    outs = []
    for i in range(2):
        out = tmp_path / f"out{i}.ply"
        subprocess.run([sys.executable, "-m", "lexfilter", "closed", str(src), "-o", str(out),
                        "-q"], check=True, env=env, cwd=tmp_path, timeout=300)
        outs.append(out.read_bytes())
    assert outs[0] == outs[1]  # PyMeshLab's binary PLY writer has no timestamp


# ---------------------------------------------------------------- untrusted files

LAUGHS = ('<?xml version="1.0"?>\n<!DOCTYPE {root} [<!ENTITY a "aaaaaaaaaa">'
          + "".join(f'<!ENTITY {c} "{("&" + p + ";") * 10}">'
                    for p, c in zip("abcdefgh", "bcdefghi"))
          + ']>\n<{root}><point x="1" y="2" z="3" name="&i;"/></{root}>\n')
EXTERNAL = ('<?xml version="1.0"?>\n<!DOCTYPE {root} [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
            '\n<{root}><point x="1" y="2" z="3" name="&x;"/></{root}>\n')
EXTERNAL_DTD = '<!DOCTYPE {root} SYSTEM "http://example.com/x.dtd">\n<{root}/>\n'
PARAM_ENTITY = '<!DOCTYPE {root} [<!ENTITY % p SYSTEM "http://example.com/x">%p;]>\n<{root}/>\n'

UNTRUSTED = {
    "billion_laughs": (LAUGHS, "refused for safety"),
    "external_entity": (EXTERNAL, "refused for safety"),
    "external_dtd": (EXTERNAL_DTD, "refused for safety"),
    "parameter_entity": (PARAM_ENTITY, "refused for safety"),
    "billion_laughs_utf16": (LAUGHS, "refused for safety"),
    "external_entity_utf16": (EXTERNAL, "refused for safety"),
    "billion_laughs_utf16be": (LAUGHS.replace('<?xml version="1.0"?>\n', ""), "refused for safety"),
    "external_dtd_utf16be": (EXTERNAL_DTD, "refused for safety"),
    "malformed": ("<{root}><point x='1'", "not well-formed"),
    "wrong_root": ("<Other><point x='1' y='2' z='3'/></Other>", "expected <{root}>"),
    "binary_garbage": (None, "not well-formed"),
    "empty": ("", "not well-formed"),
}


@pytest.mark.parametrize("kind", sorted(UNTRUSTED))
@pytest.mark.parametrize("root", ["PickedPoints", "FilterScript"])
def test_untrusted_xml_refused(tmp_path, kind, root):
    """Regression (utf16): the byte-level entity check missed UTF-16 files, whose
    entities ElementTree then expanded."""
    text, match = UNTRUSTED[kind]
    path = tmp_path / "f.xml"
    if text is None:
        path.write_bytes(np.random.default_rng(0).integers(0, 256, 4096, dtype=np.uint8)
                         .tobytes())
    else:
        text = text.format(root=root)
        # utf16: with a BOM; utf16be: no BOM, no XML declaration (found by the first bytes)
        encoding = {"utf16": "utf-16", "utf16be": "utf-16-be"}.get(kind.rsplit("_", 1)[-1],
                                                                    "utf-8")
        path.write_bytes(text.encode(encoding))
    reader = read_pickpoints if root == "PickedPoints" else read_filter_script
    with pytest.raises(FileFormatError, match=match.format(root=root)):
        reader(path)


@pytest.mark.parametrize("encoding", ["utf-8", "utf-16", "utf-16-be"])
def test_meshlab_bare_doctype_is_read_in_any_encoding(tmp_path, encoding):
    path = tmp_path / "s.pp"
    path.write_bytes('<!DOCTYPE PickedPoints>\n<PickedPoints><point x="1" y="2" z="3" '
                     'name="in"/></PickedPoints>\n'.encode(encoding))
    np.testing.assert_array_equal(read_pickpoints(path).points, [[1.0, 2.0, 3.0]])


def test_xml_refusals_are_defusedxml_s():
    """Issue 20 item 10: the parser is defusedxml's, not a hand-written expat pass."""
    from defusedxml.ElementTree import DefusedXMLParser

    from lexfilter.io import _xml

    assert issubclass(_xml._MeshLabXMLParser, DefusedXMLParser)
    with pytest.raises(FileFormatError, match="declares entities .*; refused for safety"):
        parse_xml(None, what="PickPoints file",
                  text='<!DOCTYPE P [<!ENTITY a "b">]><P>&a;</P>')


def test_oversize_xml_refused_before_reading(tmp_path):
    path = tmp_path / "big.pp"
    with open(path, "wb") as fh:
        fh.truncate(MAX_XML_BYTES + 1)  # sparse: no disk used
    with pytest.raises(FileFormatError, match="over the .*-byte limit"):
        read_pickpoints(path)
    with pytest.raises(FileFormatError, match="over the .*-byte limit"):
        read_filter_script(path)


def test_dtd_words_in_attribute_text_are_not_refused():
    """Regression: SYSTEM "..." anywhere (e.g. in a point name) was refused as an entity."""
    root = parse_xml(None, what="PickPoints file", root_tag="PickedPoints",
                     text='<PickedPoints><point name="SYSTEM \'A\' PUBLIC \'B\'"/></PickedPoints>')
    assert root[0].get("name") == "SYSTEM 'A' PUBLIC 'B'"


@pytest.mark.parametrize("attrs,match", [('x="nan" y="0" z="0"', "NaN/inf"),
                                         ('x="1e999" y="0" z="0"', "NaN/inf"),
                                         ('x="a" y="0" z="0"', "no numeric"),
                                         ('y="0" z="0"', "no numeric")])
def test_pickpoints_bad_coordinates(tmp_path, attrs, match):
    path = tmp_path / "s.pp"
    path.write_text(f"<PickedPoints><point {attrs} name='in'/></PickedPoints>")
    with pytest.raises(FileFormatError, match=match):
        read_pickpoints(path)


def test_script_contents_are_never_executed(tmp_path):
    marker = tmp_path / "pwned"
    payload = f"__import__('os').system('touch {marker}')"
    script = tmp_path / "evil.mlx"
    script.write_text(f'<FilterScript><filter name="{payload}">'
                      f'<Param type="RichString" name="{payload}" value="{payload}"/>'
                      f'</filter></FilterScript>')
    pymeshlab = pytest.importorskip("pymeshlab")
    ms = pymeshlab.MeshSet()
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=sphere(50)))
    with pytest.raises(FilterScriptError, match="unknown filter"):
        lexfilter.apply_filter_script(ms, script)
    assert not marker.exists()


@pytest.mark.parametrize("ppfile", ["../seeds.pp", "/etc/passwd", "a/../../x.pp"])
def test_write_script_refuses_paths_outside_the_working_folder(tmp_path, ppfile):
    work = tmp_path / "work"
    work.mkdir()
    step = ("Lexicographic closed reconstruction", dict(seedsource="pickpoints", ppfile=ppfile))
    with pytest.raises(FilterScriptError, match="outside the working folder"):
        write_filter_script(work / "s.mlx", [step], base_dir=work)
    with pytest.raises(FilterScriptError, match="outside the working folder"):
        write_filter_script(tmp_path / "s.mlx", [step[0:1] + ({},)], base_dir=work)
    assert not (work / "s.mlx").exists()
    ok = write_filter_script(work / "s.mlx", [step], base_dir=work, allow_outside=True)
    assert os.path.exists(ok)
