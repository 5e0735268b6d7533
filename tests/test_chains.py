"""Lex-OHCP and lex-min filling on general complexes: brute force, invariants, errors.

Chains are compared as Python ints with bit ``rank(σ)`` set for every σ in the
chain, so the lexicographic order on chains *is* the integer order (weights
2^rank): C1 < C2 iff the largest simplex of C1 Δ C2 is in C2.
"""

from itertools import combinations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lexfilter._errors import (InvalidInputError, LexfilterError, NotABoundaryError,
                               NotACycleError)
from lexfilter.core._chains import (facets, lexicographic_minimal_filling,
                                    lexicographic_minimal_filling_mask,
                                    lexicographic_optimal_homologous_chain)
from lexfilter.core._reduction import minimal_chain_with_boundary, reduce_boundary_matrix
from lexfilter.core._z2 import boundary_matrix

METHODS = ("fast", "reference")
N_BRUTE = 200  # random complexes per (problem, dimension)


# ---------------------------------------------------------------- helpers
def choose(rng, n_vertices, k, count):
    cand = np.array(list(combinations(range(n_vertices), k)), dtype=np.int64)
    return cand[np.sort(rng.choice(len(cand), size=min(count, len(cand)), replace=False))]


def face_tuples(s):
    s = tuple(sorted(int(v) for v in s))
    return [s[:i] + s[i + 1:] for i in range(len(s))]


def mask_to_int(mask, rank):
    return sum(1 << int(rank[i]) for i in np.flatnonzero(mask))


def int_to_mask(x, order):
    mask = np.zeros(len(order), dtype=bool)
    for r in range(len(order)):
        if x >> r & 1:
            mask[order[r]] = True
    return mask


def all_subset_sums(vectors):
    """Every sum over Z/2 of a subset of `vectors` (ints), with repetition: 2**len."""
    sums = [0]
    for v in vectors:
        sums += [s ^ v for s in sums]
    return sums


def boundary_ints(simplices, index_of_face):
    return [sum(1 << index_of_face[f] for f in face_tuples(s)) for s in simplices]


def kernel_basis(columns):
    """Basis (as combination ints over column indices) of the kernel of these columns."""
    pivots = {}
    kernel = []
    for j, v in enumerate(columns):
        combo = 1 << j
        while v:
            h = v.bit_length() - 1
            if h not in pivots:
                pivots[h] = (v, combo)
                break
            pv, pc = pivots[h]
            v ^= pv
            combo ^= pc
        if not v:
            kernel.append(combo)
    return kernel


def chain_boundary_rows(simplices, mask):
    """Sorted (d-1)-simplices appearing an odd number of times in ∂(chain)."""
    count = {}
    for s in simplices[mask]:
        for f in face_tuples(s):
            count[f] = count.get(f, 0) ^ 1
    return sorted(f for f, c in count.items() if c)


# ------------------------------------------------------- brute force: Alg 1+2
@pytest.mark.parametrize("d", [1, 2])
@pytest.mark.parametrize("seed", range(N_BRUTE))
def test_homologous_chain_is_lex_min_of_class(seed, d):
    rng = np.random.default_rng(seed)
    n_vertices = int(rng.integers(d + 3, 8))
    cof = choose(rng, n_vertices, d + 2, int(rng.integers(0, 11)))
    extra = choose(rng, n_vertices, d + 1, int(rng.integers(1, 5)))
    simp = sorted({f for c in cof for f in face_tuples(c)} | {tuple(e) for e in extra.tolist()})
    simp = np.array(simp, dtype=np.int64)
    m = len(simp)
    order = rng.permutation(m)
    rank = np.empty(m, dtype=np.int64)
    rank[order] = np.arange(m)
    index_of = {tuple(s): int(rank[i]) for i, s in enumerate(simp.tolist())}
    chain = rng.random(m) < 0.5
    x = mask_to_int(chain, rank)
    # the whole homology class: chain + every subset sum of boundary columns
    klass = [x ^ b for b in all_subset_sums(boundary_ints(cof, index_of))]
    expected = min(klass)
    for method in METHODS:
        got = lexicographic_optimal_homologous_chain(simp, cof, order, chain, method=method)
        assert got.dtype == bool and got.shape == (m,)
        assert mask_to_int(got, rank) == expected
    # an index array gives the same answer
    got = lexicographic_optimal_homologous_chain(simp, cof, order, np.flatnonzero(chain))
    np.testing.assert_array_equal(got, int_to_mask(expected, order))


# ----------------------------------------------------- brute force: Alg 4+3
@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("seed", range(N_BRUTE))
def test_filling_is_lex_min_with_boundary(seed, d):
    rng = np.random.default_rng(10_000 + seed)
    # few vertices and many simplices, so that most draws have d-cycles
    n_vertices = int(rng.integers(d + 3, 8))
    simp = choose(rng, n_vertices, d + 1, int(rng.integers(4, 15)))
    m = len(simp)
    order = rng.permutation(m)
    rank = np.empty(m, dtype=np.int64)
    rank[order] = np.arange(m)
    faces = sorted({f for s in simp for f in face_tuples(s)})
    face_index = {f: i for i, f in enumerate(faces)}
    # every chain (bit r = simplex of rank r) with its boundary (bit = face index)
    cols = boundary_ints(simp[order], face_index)
    chains = all_subset_sums([1 << r for r in range(m)])
    bdry = all_subset_sums(cols)
    x = chains[int(rng.integers(1, len(chains)))]
    target = bdry[chains.index(x)]
    if target == 0:  # a cycle: its lex-min filling is the empty chain
        x = 1 << int(rng.integers(0, m))
        target = bdry[chains.index(x)]
    expected = min(c for c, b in zip(chains, bdry) if b == target)
    cycle = np.array([faces[i] for i in range(len(faces)) if target >> i & 1])
    for method in METHODS:
        got = lexicographic_minimal_filling(simp, order, cycle, method=method)
        assert got.dtype == bool and got.shape == (m,)
        assert mask_to_int(got, rank) == expected
        assert chain_boundary_rows(simp, got) == sorted(map(tuple, cycle.tolist()))
    # Alg 3 alone, started from the arbitrary chain x rather than from Alg 4's
    # Γ0 (which is supported on pivot columns, hence already lex-minimal)
    bm = boundary_matrix(np.array(faces), simp[order], np.arange(len(faces)))
    for method in METHODS:
        red = reduce_boundary_matrix(bm, track_v=True, method=method)
        x_mask = np.array([bool(x >> r & 1) for r in range(m)])
        got = minimal_chain_with_boundary(x_mask, red, method=method)
        assert sum(1 << r for r in np.flatnonzero(got)) == expected
    # a (d-1)-cycle that bounds nothing must be refused
    boundaries = set(bdry)
    sub = sorted({g for f in faces for g in face_tuples(f)})
    sub_index = {g: i for i, g in enumerate(sub)}
    for z in kernel_basis(boundary_ints(faces, sub_index)):
        if z not in boundaries:
            bad = np.array([faces[i] for i in range(len(faces)) if z >> i & 1])
            for method in METHODS:
                with pytest.raises(NotABoundaryError, match="not a boundary in this complex"):
                    lexicographic_minimal_filling(simp, order, bad, method=method)
            break


# ------------------------------------------------------------- exact cases
def test_square_filling_prefers_smaller_triangles():
    # both triangulations of the square 0-1-2-3 (plus their union, a 2-sphere)
    tri = np.array([[0, 1, 2], [0, 2, 3], [0, 1, 3], [1, 2, 3]])
    square = [[0, 1], [1, 2], [2, 3], [3, 0]]
    assert lexicographic_minimal_filling(tri, [2, 3, 0, 1], square).nonzero()[0].tolist() == [2, 3]
    assert lexicographic_minimal_filling(tri, [0, 2, 1, 3], square).nonzero()[0].tolist() == [0, 1]
    # the largest triangle 1-2-3 is avoided if at all possible
    assert lexicographic_minimal_filling(tri, [0, 1, 2, 3], square).nonzero()[0].tolist() == [0, 1]


def test_octahedron_hemisphere(octahedron):
    o = octahedron
    # equator 2-4-3-5 bounds the hemispheres around 0 and around 1
    equator = [[2, 4], [3, 4], [3, 5], [2, 5]]
    order = np.arange(8)  # the four triangles on 0 are the smallest
    got = lexicographic_minimal_filling(o.triangles, order, equator)
    assert got.nonzero()[0].tolist() == [0, 1, 2, 3]
    got = lexicographic_minimal_filling(o.triangles, order[::-1], equator)
    assert got.nonzero()[0].tolist() == [4, 5, 6, 7]


def test_homology_on_tetrahedron_boundary(tetrahedron_boundary):
    t = tetrahedron_boundary
    # a single edge is homologous to the path through the other two triangle edges
    order = np.array([5, 4, 3, 2, 1, 0])  # edge 0-1 is the largest
    got = lexicographic_optimal_homologous_chain(t.edges, t.triangles, order, [0])
    # 0-1 ~ 0-2 + 1-2 (ranks 4, 2) ~ 0-3 + 1-3 (ranks 3, 1): the latter, edges 2 and 4
    assert got.nonzero()[0].tolist() == [2, 4]
    # no cofaces: the chain is already optimal
    got = lexicographic_optimal_homologous_chain(t.edges, np.zeros((0, 3)), order, [0])
    assert got.nonzero()[0].tolist() == [0]


def test_empty_cycle_gives_empty_filling(square_with_diagonal):
    s = square_with_diagonal
    got = lexicographic_minimal_filling(s.triangles, [0, 1], np.zeros((0, 2)))
    assert got.tolist() == [False, False]


def test_mask_variant_matches(square_with_diagonal):
    s = square_with_diagonal
    faces, inc = facets(s.triangles)
    assert faces.tolist() == [[0, 1], [0, 2], [0, 3], [1, 2], [2, 3]]
    mask = np.array([True, False, True, True, True])  # the square's boundary
    got = lexicographic_minimal_filling_mask(s.triangles, [1, 0], mask, incidence=inc)
    assert got.tolist() == [True, True]


# ---------------------------------------------------------- property tests
def random_filling_problem(seed, d, n_vertices=8, n_simplices=40):
    rng = np.random.default_rng(seed)
    simp = choose(rng, n_vertices, d + 1, n_simplices)
    order = rng.permutation(len(simp))
    x = rng.random(len(simp)) < 0.3
    cycle = np.array(chain_boundary_rows(simp, x), dtype=np.int64).reshape(-1, d)
    return simp, order, cycle


def random_homology_problem(seed, d, n_vertices=8, n_cofaces=25):
    rng = np.random.default_rng(seed)
    cof = choose(rng, n_vertices, d + 2, n_cofaces)
    simp = np.array(sorted({f for c in cof for f in face_tuples(c)}), dtype=np.int64)
    order = rng.permutation(len(simp))
    chain = rng.random(len(simp)) < 0.4
    return simp, cof, order, chain


def relabel(rng, n_vertices, *arrays):
    """Permute vertex labels and shuffle vertices inside each row."""
    sigma = rng.permutation(n_vertices)
    out = []
    for a in arrays:
        b = sigma[a]
        out.append(np.take_along_axis(b, rng.permuted(np.tile(np.arange(b.shape[1]),
                                                              (b.shape[0], 1)), axis=1), 1))
    return out


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), d=st.sampled_from([2, 3]))
def test_property_filling_boundary_is_the_cycle(seed, d):
    simp, order, cycle = random_filling_problem(seed, d)
    got = lexicographic_minimal_filling(simp, order, cycle)
    assert chain_boundary_rows(simp, got) == sorted(map(tuple, cycle.tolist()))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), d=st.sampled_from([1, 2]))
def test_property_homologous_chain_differs_by_a_boundary(seed, d):
    simp, cof, order, chain = random_homology_problem(seed, d)
    got = lexicographic_optimal_homologous_chain(simp, cof, order, chain)
    index = {tuple(s): i for i, s in enumerate(simp.tolist())}
    cols = boundary_ints(cof, index)
    diff = mask_to_int(got ^ chain, np.arange(len(simp)))
    # diff lies in the span of the boundary columns: it reduces to 0
    basis = {}
    for v in cols:
        while v and (v.bit_length() - 1) in basis:
            v ^= basis[v.bit_length() - 1]
        if v:
            basis[v.bit_length() - 1] = v
    while diff and (diff.bit_length() - 1) in basis:
        diff ^= basis[diff.bit_length() - 1]
    assert diff == 0
    # and it is never larger than the input
    rank = np.empty(len(simp), dtype=np.int64)
    rank[order] = np.arange(len(simp))
    assert mask_to_int(got, rank) <= mask_to_int(chain, rank)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), d=st.sampled_from([2, 3]))
def test_property_filling_invariant_under_relabelling(seed, d):
    simp, order, cycle = random_filling_problem(seed, d)
    got = lexicographic_minimal_filling(simp, order, cycle)
    rng = np.random.default_rng(seed + 1)
    perm = rng.permutation(len(simp))  # new row i is old row perm[i]
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    new_simp, new_cycle = relabel(rng, 8, simp[perm], cycle[rng.permutation(len(cycle))])
    got2 = lexicographic_minimal_filling(new_simp, inv[order], new_cycle)
    np.testing.assert_array_equal(got2, got[perm])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), d=st.sampled_from([1, 2]))
def test_property_homology_invariant_under_relabelling(seed, d):
    simp, cof, order, chain = random_homology_problem(seed, d)
    got = lexicographic_optimal_homologous_chain(simp, cof, order, chain)
    rng = np.random.default_rng(seed + 1)
    perm = rng.permutation(len(simp))
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    new_simp, new_cof = relabel(rng, 8, simp[perm], cof[rng.permutation(len(cof))])
    got2 = lexicographic_optimal_homologous_chain(new_simp, new_cof, inv[order], chain[perm])
    np.testing.assert_array_equal(got2, got[perm])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_property_deterministic_and_methods_agree(seed):
    simp, order, cycle = random_filling_problem(seed, 2)
    runs = [lexicographic_minimal_filling(simp, order, cycle, method=m)
            for m in ("fast", "fast", "reference")]
    for r in runs[1:]:
        np.testing.assert_array_equal(r, runs[0])
    simp, cof, order, chain = random_homology_problem(seed, 1)
    runs = [lexicographic_optimal_homologous_chain(simp, cof, order, chain, method=m)
            for m in ("fast", "fast", "reference")]
    for r in runs[1:]:
        np.testing.assert_array_equal(r, runs[0])


# -------------------------------------------------------------- bad input
SQ_EDGES = [[0, 1], [1, 2], [2, 3], [0, 3], [0, 2]]
SQ_TRI = [[0, 1, 2], [0, 2, 3]]
SQ_BDRY = [[0, 1], [1, 2], [2, 3], [0, 3]]


@pytest.mark.parametrize("kwargs, match", [
    (dict(simplices=[0, 1, 2]), r"`simplices` must be a 2-dimensional"),
    (dict(simplices=[[0, 1], [1, -2], [2, 3], [0, 3], [0, 2]]), r"`simplices` has a negative"),
    (dict(simplices=[[0, 1], [1, 1], [2, 3], [0, 3], [0, 2]]), r"`simplices` is not simplicial"),
    (dict(simplices=[[0, 1], [1, 0], [2, 3], [0, 3], [0, 2]]), r"`simplices` lists the simplex \[0, 1\] twice"),
    (dict(simplices=np.zeros((0, 2), dtype=np.int64), order=[], chain=[]), r"`simplices` is empty"),
    (dict(simplices=[[0.5, 1], [1, 2], [2, 3], [0, 3], [0, 2]]), r"`simplices` must hold integer"),
    (dict(cofaces=[[0, 1]]), r"`cofaces` must have shape \(r, 3\)"),
    (dict(cofaces=[[0, 1, 3]]), r"`cofaces` is not part of a simplicial complex.*face \[1, 3\]"),
    (dict(order=[0, 1, 2, 3]), r"`order` must rank all 5"),
    (dict(order=[0, 1, 2, 3, 3]), r"`order` is not a permutation"),
    (dict(order=[0, 1, 2, 3, 5]), r"`order` has index 5, out of range"),
    (dict(chain=[True, False]), r"`chain` as a boolean mask must have shape \(5,\)"),
    (dict(chain=[7]), r"`chain` has index 7"),
    (dict(chain=[1, 1]), r"`chain` lists a simplex index more than once"),
    (dict(method="gpu"), r"`method` must be 'fast' or 'reference'"),
])
def test_homologous_chain_bad_input(kwargs, match):
    args = dict(simplices=SQ_EDGES, cofaces=SQ_TRI, order=np.arange(5), chain=[4])
    args.update(kwargs)
    with pytest.raises(InvalidInputError, match=match):
        lexicographic_optimal_homologous_chain(
            args["simplices"], args["cofaces"], args["order"], args["chain"],
            method=args.get("method", "fast"))


@pytest.mark.parametrize("kwargs, match", [
    (dict(simplices=[[0], [1]], order=[0, 1], cycle=[[0]]), r"simplices need at least 2"),
    (dict(simplices=[[0, 1, 2], [2, 1, 0]]), r"`simplices` lists the simplex \[0, 1, 2\] twice"),
    (dict(order=[1, 1]), r"`order` is not a permutation"),
    (dict(cycle=[[0, 1, 2]]), r"`cycle` must have shape \(r, 2\)"),
    (dict(cycle=[[0, 1], [1, 0], [1, 2], [0, 2]]), r"`cycle` lists the simplex \[0, 1\] twice"),
    (dict(cycle=[[0, 0]]), r"`cycle` is not simplicial"),
    (dict(method=None), r"`method` must be 'fast' or 'reference'"),
])
def test_filling_bad_input(kwargs, match):
    args = dict(simplices=SQ_TRI, order=[0, 1], cycle=SQ_BDRY)
    args.update(kwargs)
    with pytest.raises(InvalidInputError, match=match):
        lexicographic_minimal_filling(args["simplices"], args["order"], args["cycle"],
                                      method=args.get("method", "fast"))


def test_filling_not_a_cycle():
    with pytest.raises(NotACycleError, match=r"`cycle` is not a cycle.*\[0\]"):
        lexicographic_minimal_filling(SQ_TRI, [0, 1], [[0, 1], [1, 2]])


def test_filling_cycle_off_the_complex():
    with pytest.raises(NotABoundaryError, match=r"\[1, 3\] is not a face of any simplex"):
        lexicographic_minimal_filling(SQ_TRI, [0, 1], [[0, 1], [1, 3], [0, 3]])


@pytest.mark.parametrize("method", METHODS)
def test_filling_cycle_that_does_not_bound(method, octahedron):
    o = octahedron
    annulus = o.triangles[1:7]  # without 0-2-4 and 1-3-5
    with pytest.raises(NotABoundaryError, match="not a boundary in this complex"):
        lexicographic_minimal_filling(annulus, np.arange(6), [[0, 2], [2, 4], [0, 4]],
                                      method=method)


def test_errors_are_value_errors():
    with pytest.raises(ValueError):
        lexicographic_minimal_filling(SQ_TRI, [0, 0], SQ_BDRY)
    assert issubclass(NotABoundaryError, LexfilterError)
