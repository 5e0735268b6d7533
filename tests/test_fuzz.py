"""Property-based fuzzing of the loaders and core entry points (issue 8).

Random valid and invalid inputs; the only exceptions allowed out are
LexfilterError subclasses (and LexfilterWarning warnings). Each test is
bounded (max_examples, no deadline) so the file runs in about a minute;
benchmarks/fuzz_long.py runs the same strategies for as long as you like.
"""

import os
import warnings

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from lexfilter import LexfilterError, LexfilterWarning  # noqa: E402
from lexfilter.core import (cotree_filling, lexicographic_min_cut,  # noqa: E402
                            lexicographic_minimal_filling, lexicographic_optimal_homologous_chain,
                            lexicographic_partition)
from lexfilter.io._mlx import read_filter_script  # noqa: E402
from lexfilter.io._pickpoints import read_pickpoints  # noqa: E402
from lexfilter.reconstruction import reconstruct_closed, reconstruct_open  # noqa: E402

# benchmarks/fuzz_long.py sets LEXFILTER_FUZZ_EXAMPLES (and random seeds) before import
_LONG = os.environ.get("LEXFILTER_FUZZ_EXAMPLES")
FUZZ = settings(max_examples=int(_LONG or 250), deadline=None, derandomize=not _LONG,
                database=None, suppress_health_check=list(HealthCheck))

# ---------------------------------------------------------------- strategies

ints = st.one_of(st.integers(-3, 12), st.integers(-2 ** 63, 2 ** 63 - 1), st.sampled_from(
    [0, 1, 2 ** 31, 2 ** 40]))
scalars = st.one_of(ints, st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
                    st.none(), st.text(max_size=3))


def index_arrays(width=None):
    """Mostly well-formed small index arrays, sometimes hostile."""
    rows = st.integers(0, 8)
    good = rows.flatmap(lambda m: st.lists(
        st.lists(st.integers(0, 7), min_size=width or 1, max_size=width or 1),
        min_size=m, max_size=m)) if width else st.lists(st.integers(0, 7), max_size=8)
    weird = st.one_of(
        st.lists(st.lists(ints, max_size=4), max_size=5),  # ragged, huge, negative
        st.lists(scalars, max_size=5), scalars,
        st.builds(lambda a, dt: np.asarray(a).astype(dt),
                  st.lists(st.integers(0, 7), max_size=6),
                  st.sampled_from([np.float64, np.int32, np.uint8, bool, np.complex128, object])))
    return st.one_of(good, good, good, weird)


def allowed(fn, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LexfilterWarning)
        try:
            return fn(*args, **kwargs)
        except LexfilterError:
            return None


# ---------------------------------------------------------------- core

@FUZZ
@given(n=st.one_of(st.integers(-1, 9), scalars), edges=index_arrays(2), order=index_arrays(),
       a=index_arrays(), b=index_arrays())
def test_fuzz_lexicographic_min_cut(n, edges, order, a, b):
    allowed(lexicographic_min_cut, n, edges, order, a, b)


@FUZZ
@given(st.data())
def test_fuzz_lexicographic_min_cut_valid(data):
    n = data.draw(st.integers(2, 9))
    m = data.draw(st.integers(0, 20))
    edges = np.array(data.draw(st.lists(st.lists(st.integers(0, n - 1), min_size=2, max_size=2),
                                        min_size=m, max_size=m)), dtype=np.int64).reshape(-1, 2)
    order = np.array(data.draw(st.permutations(range(m))), dtype=np.int64)
    src = data.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=3))
    snk = data.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=3))
    r = allowed(lexicographic_min_cut, n, edges, order, src, snk)
    if r is not None:  # a cut separates: no uncut edge joins the two sides
        side = r.side
        uncut = ~r.cut
        assert not np.any((side[edges[uncut, 0]] == 0) & (side[edges[uncut, 1]] == 1))


@FUZZ
@given(n=st.one_of(st.integers(-1, 9), scalars), edges=index_arrays(2), order=index_arrays(),
       seeds=index_arrays(), labels=index_arrays())
def test_fuzz_lexicographic_partition(n, edges, order, seeds, labels):
    allowed(lexicographic_partition, n, edges, order, seeds, labels)


@FUZZ
@given(n=st.one_of(st.integers(-1, 9), scalars), dual=index_arrays(2), tri=index_arrays(3),
       order=index_arrays(), cycle=index_arrays(2))
def test_fuzz_cotree_filling(n, dual, tri, order, cycle):
    allowed(cotree_filling, n, dual, tri, order, cycle)


@FUZZ
@given(simp=index_arrays(2), cof=index_arrays(3), order=index_arrays(), chain=index_arrays())
def test_fuzz_lexicographic_optimal_homologous_chain(simp, cof, order, chain):
    allowed(lexicographic_optimal_homologous_chain, simp, cof, order, chain)


@FUZZ
@given(simp=index_arrays(3), order=index_arrays(), cycle=index_arrays(2))
def test_fuzz_lexicographic_minimal_filling(simp, order, cycle):
    allowed(lexicographic_minimal_filling, simp, order, cycle)


@FUZZ
@given(st.data())
def test_fuzz_cotree_on_real_tetrahedralizations(data):
    """Valid inputs: random tiny clouds, random vertex cycles; co-tree = exact reduction."""
    from lexfilter.geometry._delaunay import delaunay_3d
    from lexfilter.geometry._dual import delaunay_dual_graph
    from lexfilter.geometry._order import triangle_order

    n = data.draw(st.integers(5, 12))
    seed = data.draw(st.integers(0, 2 ** 32 - 1))
    pts = np.random.default_rng(seed).normal(size=(n, 3))
    t = allowed(delaunay_3d, pts, backend=data.draw(st.sampled_from(["cgal", "qhull"])))
    if t is None:
        return
    d = delaunay_dual_graph(t.tetrahedra, t.neighbors)
    order = triangle_order(pts, d.triangles)
    k = data.draw(st.integers(3, 5))
    loop = data.draw(st.lists(st.integers(0, n - 1), min_size=k, max_size=k, unique=True))
    edges = np.array([[loop[i], loop[(i + 1) % k]] for i in range(k)])
    got = allowed(cotree_filling, d.n_dual_vertices, d.dual_edges, d.triangles, order, edges)
    ref = allowed(lexicographic_minimal_filling, d.triangles, order, edges)
    assert (got is None) == (ref is None)
    if got is not None:
        assert np.array_equal(got, ref)


# ---------------------------------------------------------------- pipelines

coords = st.one_of(st.floats(-2, 2), st.floats(allow_nan=True, allow_infinity=True),
                   st.sampled_from([0.0, 1e-300, 1e60, -1e60, 1e6]))


@FUZZ
@given(st.data())
def test_fuzz_reconstruct_closed_tiny(data):
    n = data.draw(st.integers(0, 14))
    clean = data.draw(st.booleans())
    cell = st.floats(-1, 1) if clean else coords
    pts = data.draw(st.one_of(
        st.lists(st.lists(cell, min_size=3, max_size=3), min_size=n, max_size=n),
        st.lists(st.lists(cell, max_size=4), max_size=6)))
    inside = data.draw(st.one_of(st.none(), st.lists(st.lists(coords, min_size=3, max_size=3),
                                                     max_size=2), scalars))
    seeds = data.draw(st.sampled_from(["auto", "explicit", "persistence", "normals", "bad"]))
    backend = data.draw(st.sampled_from(["cgal", "qhull"]))
    allowed(reconstruct_closed, pts, inside=inside, seeds=seeds, backend=backend,
            min_point_share=0)


@FUZZ
@given(st.data())
def test_fuzz_reconstruct_open_tiny(data):
    n = data.draw(st.integers(4, 14))
    pts = np.random.default_rng(data.draw(st.integers(0, 999))).normal(size=(n, 3))
    k = data.draw(st.integers(0, 6))
    line = data.draw(st.lists(st.integers(-1, n), min_size=k, max_size=k))
    how = data.draw(st.sampled_from(["boundary", "boundary_vertices", "boundary_edges"]))
    value = data.draw(st.one_of(st.just(line + line[:1]), st.just(line), index_arrays(2),
                                scalars))
    kw = {how: value}
    if data.draw(st.booleans()):
        kw.update(complex="cech", radius=data.draw(st.one_of(st.floats(0, 3), scalars)))
    allowed(reconstruct_open, pts, backend=data.draw(st.sampled_from(["cgal", "qhull"])), **kw)


# ---------------------------------------------------------------- loaders

attr = st.text(alphabet=st.characters(blacklist_categories=("Cs",)), max_size=12)
xml_chunks = st.sampled_from([
    "<PickedPoints>", "</PickedPoints>", "<FilterScript>", "</FilterScript>", "<point ",
    'x="1" y="2" z="3"', 'active="0"', 'name="out"', "/>", ">", "<filter name=",
    '"Lexicographic closed reconstruction"', '<Param type="RichEnum" name="seedsource" ',
    'value="3"', '<Param type="RichFloat" name="minpersistence" value="nan"',
    "<!DOCTYPE PickedPoints>", '<!ENTITY a "b">', "&a;", "&amp;", "<![CDATA[x]]>",
    "<?xml version='1.0'?>", "\x00", "\xff", " ", "\n", '"', "'", "<", "&"])


@FUZZ
@given(parts=st.lists(st.one_of(xml_chunks, attr), max_size=25),
       enc=st.sampled_from(["utf-8", "utf-16", "latin-1"]), raw=st.binary(max_size=200),
       use_raw=st.booleans())
def test_fuzz_loaders(tmp_path_factory, parts, enc, raw, use_raw):
    path = tmp_path_factory.mktemp("fz") / "f.xml"
    data = raw if use_raw else "".join(parts).encode(enc, errors="replace")
    path.write_bytes(data)
    r = allowed(read_pickpoints, path)
    if r is not None:
        assert r.points.dtype == np.float64 and np.isfinite(r.points).all()
    allowed(read_filter_script, path)


@FUZZ
@given(st.lists(st.tuples(st.one_of(st.floats(), attr), st.one_of(st.floats(), attr),
                          st.one_of(st.floats(), attr), st.sampled_from(["0", "1", "x", ""])),
                max_size=5))
def test_fuzz_pickpoints_points(tmp_path_factory, rows):
    from xml.sax.saxutils import quoteattr

    body = "".join(f"<point x={quoteattr(str(x))} y={quoteattr(str(y))} z={quoteattr(str(z))} "
                   f"active={quoteattr(a)} name='p'/>" for x, y, z, a in rows)
    path = tmp_path_factory.mktemp("pp") / "s.pp"
    path.write_text(f"<!DOCTYPE PickedPoints>\n<PickedPoints>{body}</PickedPoints>",
                    encoding="utf-8")
    r = allowed(read_pickpoints, path)
    if r is not None:
        assert np.isfinite(r.points).all()
