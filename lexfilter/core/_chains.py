"""Lexicographic optimal chains on a general simplicial complex (paper §4-5).

Arrays in, arrays out. The one convention used project-wide: a total order on
``m`` simplices is given as ``order``, an ``(m,)`` int64 array of indices
into ``simplices`` **from the smallest to the largest** -- what
``np.argsort(keys)`` returns and what
:func:`lexfilter.geometry.simplex_order` returns. The *rank* of simplex
``order[r]`` is ``r``. Chains over Z/2 are boolean masks over ``simplices``
in their input order (an index array is accepted as input too).

The lexicographic order on chains: C1 < C2 iff the largest simplex of
C1 Δ C2 belongs to C2; equivalently C1 has the smaller weight
``sum(2**rank)``.
"""

import numpy as np

from .._errors import InvalidInputError, NotABoundaryError, NotACycleError
from ._reduction import (find_chain_with_boundary, minimal_chain_with_boundary,
                         reduce_boundary_matrix, total_reduction)
from ._validation import as_array, as_chain_mask, as_order, as_simplices
from ._z2 import boundary_from_facets, facet_indices, simplex_codes

__all__ = [
    "lexicographic_optimal_homologous_chain",
    "lexicographic_minimal_filling",
    "lexicographic_minimal_filling_mask",
    "facets",
]


# ---------------------------------------------------------------- validation
def _validate_simplices(simplices, name, *, min_vertices=1):
    arr = as_simplices(simplices, name, min_vertices=min_vertices)
    s = np.sort(arr, axis=1)
    (code,) = simplex_codes(s)
    srt = np.argsort(code, kind="stable")
    dup = np.flatnonzero(code[srt][1:] == code[srt][:-1])
    if dup.size:
        i, j = sorted((int(srt[dup[0]]), int(srt[dup[0] + 1])))
        raise InvalidInputError(
            f"`{name}` lists the simplex {s[i].tolist()} twice (rows {i} and {j})")
    return arr


def _validate_optional_simplices(value, name, width):
    """(r, width) simplices, possibly empty (an empty array of any shape is accepted)."""
    value = as_array(value, name)
    if value.size == 0:
        return np.zeros((0, width), dtype=np.int64)
    arr = _validate_simplices(value, name)
    if arr.shape[1] != width:
        raise InvalidInputError(
            f"`{name}` must have shape (r, {width}) to match `simplices`, "
            f"got shape {arr.shape}")
    return arr


def _validate_method(method):
    if method not in ("fast", "reference"):
        raise InvalidInputError(
            f"`method` must be 'fast' or 'reference', got {method!r}")


def facets(simplices):
    """The distinct facets of a set of simplices, sorted, and the incidence.

    Parameters
    ----------
    simplices : (m, d + 1) int64

    Returns
    -------
    faces : (f, d) int64
        Distinct facets, each row sorted ascending, rows in lexicographic
        order.
    incidence : (m, d + 1) int64
        ``incidence[j, i]`` = row of `faces` of the facet of ``simplices[j]``
        that omits its ``i``-th smallest vertex.
    """
    s = np.sort(np.asarray(simplices, dtype=np.int64), axis=1)
    m, w = s.shape
    all_faces = np.empty((m, w, w - 1), dtype=np.int64)
    for i in range(w):
        all_faces[:, i, :] = np.delete(s, i, axis=1)
    all_faces = all_faces.reshape(m * w, w - 1)
    (code,) = simplex_codes(all_faces)
    uniq, first, inverse = np.unique(code, return_index=True, return_inverse=True)
    return all_faces[first], inverse.reshape(m, w).astype(np.int64)


# ------------------------------------------------------------------- Alg 1+2
def lexicographic_optimal_homologous_chain(simplices, cofaces, order, chain, *,
                                           method="fast"):
    """The lex-minimal d-chain homologous to `chain` (Lex-OHCP).

    Parameters
    ----------
    simplices : (m, d + 1) int64
        All d-simplices of the complex (vertex indices; order inside a row is
        irrelevant), distinct.
    cofaces : (k, d + 2) int64
        All (d+1)-simplices of the complex; each of their facets must be in
        `simplices`. May be empty (then the answer is `chain` itself).
    order : (m,) int64
        Indices of `simplices` from the smallest to the largest (what
        ``np.argsort`` returns; the project-wide convention).
    chain : (m,) bool or (r,) int64
        The input d-chain over Z/2, as a mask over `simplices` or as indices
        into it.
    method : {"fast", "reference"}, default "fast"
        The C++ engine's or the pure-Python reduction; the results are identical.

    Returns
    -------
    (m,) bool
        Mask over `simplices` (input order) of the lexicographically minimal
        chain Γ with Γ - `chain` a boundary.

    Raises
    ------
    InvalidInputError
        Wrong shapes or dtypes, negative indices, a repeated vertex inside a
        simplex, a simplex listed twice, `order` not a permutation, empty
        `simplices`, or a coface whose facet is not in `simplices`.

    Notes
    -----
    Algorithm 1 reduces ∂_{d+1} (rows = d-simplices at their rank, columns =
    `cofaces`) to R with distinct lows; Algorithm 2 sweeps the chain from its
    largest simplex down, adding the column of R whose low is the current
    simplex. The non-zero R columns are an echelon basis of im ∂_{d+1}, so the
    result is the unique member of ``chain + im ∂_{d+1}`` vanishing on every
    low, which is the lex-minimal one: the largest simplex where two members
    differ is the low of their (boundary) difference.

    References
    ----------
    D. Cohen-Steiner, A. Lieutier, J. Vuillamy, *Lexicographic optimal
    homologous chains and applications to point cloud triangulations*,
    SoCG 2020, Algorithms 1 and 2.

    Examples
    --------
    A square 0-1-2-3 split by the diagonal 0-2 into two triangles; edges
    ordered by their index, so the diagonal (index 4) is the largest edge.
    The path 0-1-2 is homologous to 0-3-2 and to nothing smaller.

    >>> import numpy as np
    >>> edges = np.array([[0, 1], [1, 2], [2, 3], [0, 3], [0, 2]])
    >>> triangles = np.array([[0, 1, 2], [0, 2, 3]])
    >>> order = np.array([2, 3, 0, 1, 4])  # 2-3 < 0-3 < 0-1 < 1-2 < 0-2
    >>> lexicographic_optimal_homologous_chain(edges, triangles, order, [0, 1]).nonzero()[0]
    array([2, 3])
    """
    _validate_method(method)
    simp = _validate_simplices(simplices, "simplices")
    m, w = simp.shape
    cof = _validate_optional_simplices(cofaces, "cofaces", w + 1)
    order = as_order(order, m)
    mask = as_chain_mask(chain, m)
    rank = np.empty(m, dtype=np.int64)
    rank[order] = np.arange(m, dtype=np.int64)
    if cof.shape[0] == 0:
        return mask
    fidx = facet_indices(simp, cof, col_name="cofaces", row_name="simplices")
    red = reduce_boundary_matrix(boundary_from_facets(rank[fidx], m), method=method)
    rows = total_reduction(mask[order], red, method=method)
    out = np.empty(m, dtype=bool)
    out[order] = rows
    return out


# ------------------------------------------------------------------- Alg 4+3
def lexicographic_minimal_filling_mask(simplices, order, cycle_mask, *, faces=None,
                                       incidence=None, method="fast"):
    """Lower-level :func:`lexicographic_minimal_filling` with the cycle as a mask.

    Parameters
    ----------
    simplices : (m, d + 1) int64
    order : (m,) int64
        Indices of `simplices`, smallest first.
    cycle_mask : (f,) bool
        Mask over ``faces`` (the (d-1)-simplices, from :func:`facets`).
    faces, incidence : optional
        The output of ``facets(simplices)``, if already computed; only
        `incidence` is used.
    method : {"fast", "reference"}

    Returns
    -------
    (m,) bool
        Mask over `simplices` of the lex-minimal chain with boundary the
        cycle.

    Raises
    ------
    NotABoundaryError
        If the cycle bounds no d-chain of the complex.

    Notes
    -----
    Inputs are trusted (no validation beyond shapes): this is the entry point
    for callers that have validated already.
    """
    _validate_method(method)
    simp = np.asarray(simplices, dtype=np.int64)
    m = simp.shape[0]
    order = np.asarray(order, dtype=np.int64)
    if incidence is None:
        faces, incidence = facets(simp)
    n_faces = int(incidence.max()) + 1 if incidence.size else 0
    cycle_mask = np.asarray(cycle_mask, dtype=bool)
    if cycle_mask.shape != (n_faces,):
        raise InvalidInputError(
            f"`cycle_mask` must have shape ({n_faces},), got {cycle_mask.shape}")
    inc = incidence[order]  # columns = simplices in the total order
    # rows: faces by first appearance in the column order -- a filtration-like
    # order that keeps fill-in low; the result does not depend on it
    first = np.full(n_faces, m, dtype=np.int64)
    np.minimum.at(first, inc.reshape(-1),
                  np.repeat(np.arange(m, dtype=np.int64), inc.shape[1]))
    row_order = np.argsort(first, kind="stable")
    row_rank = np.empty(n_faces, dtype=np.int64)
    row_rank[row_order] = np.arange(n_faces, dtype=np.int64)
    red = reduce_boundary_matrix(boundary_from_facets(row_rank[inc], n_faces),
                                 track_v=True, method=method)
    try:
        gamma0 = find_chain_with_boundary(cycle_mask[row_order], red, method=method)
    except NotABoundaryError:
        raise NotABoundaryError(
            "`cycle` is not a boundary in this complex: no chain of `simplices` "
            "has it as its boundary") from None
    gamma = minimal_chain_with_boundary(gamma0, red, method=method)
    out = np.empty(m, dtype=bool)
    out[order] = gamma
    return out


def lexicographic_minimal_filling(simplices, order, cycle, *, method="fast"):
    """The lex-minimal d-chain whose boundary is the (d-1)-cycle `cycle`.

    Parameters
    ----------
    simplices : (m, d + 1) int64
        All d-simplices of the complex (d >= 1), distinct. Their faces are
        the (d-1)-simplices of the complex.
    order : (m,) int64
        Indices of `simplices` from the smallest to the largest (what
        ``np.argsort`` returns; the project-wide convention).
    cycle : (r, d) int64
        The (d-1)-simplices of the cycle as vertex tuples (an edge list when
        d = 2), each listed once. May be empty (the answer is then empty).
    method : {"fast", "reference"}, default "fast"
        The C++ engine's or the pure-Python reduction; the results are identical.

    Returns
    -------
    (m,) bool
        Mask over `simplices` (input order) of the lexicographically minimal
        chain Γ with ∂Γ = `cycle`.

    Raises
    ------
    InvalidInputError
        Bad shapes or dtypes, negative indices, repeated vertices, duplicate
        simplices or cycle simplices, `order` not a permutation, empty
        `simplices`, or `cycle` of the wrong width.
    NotACycleError
        If d >= 2 and ∂(`cycle`) is not zero.
    NotABoundaryError
        If a simplex of `cycle` is not a face of any simplex of `simplices`,
        or the cycle does not bound in this complex.

    Notes
    -----
    Algorithm 1 reduces ∂_d with columns = `simplices` in the total order,
    keeping V with R = ∂V. Algorithm 4 reduces the cycle by the non-zero
    columns of R, accumulating the matching V columns into Γ0 with
    ∂Γ0 = `cycle` (failing if a low is left without a pivot column).
    Algorithm 3 then sweeps Γ0 from its largest simplex down, adding the
    cycle V_j (R_j = 0, low(V_j) = j) whenever simplex j is in the chain.
    The result is the unique member of ``Γ0 + ker ∂_d`` that vanishes on
    every j with R_j = 0, i.e. the lex-minimal chain with that boundary.

    References
    ----------
    D. Cohen-Steiner, A. Lieutier, J. Vuillamy, *Lexicographic optimal
    homologous chains and applications to point cloud triangulations*,
    SoCG 2020, Algorithms 3 and 4.

    Examples
    --------
    The two triangulations of the square 0-1-2-3 are both in the complex;
    with the order ranking the ones on the diagonal 1-3 first, they win.

    >>> import numpy as np
    >>> triangles = np.array([[0, 1, 2], [0, 2, 3], [0, 1, 3], [1, 2, 3]])
    >>> order = np.array([2, 3, 0, 1])
    >>> square = [[0, 1], [1, 2], [2, 3], [0, 3]]
    >>> lexicographic_minimal_filling(triangles, order, square).nonzero()[0]
    array([2, 3])
    """
    _validate_method(method)
    simp = _validate_simplices(simplices, "simplices", min_vertices=2)
    m, w = simp.shape
    order = as_order(order, m)
    cyc = _validate_optional_simplices(cycle, "cycle", w - 1)
    if cyc.shape[0] == 0:
        return np.zeros(m, dtype=bool)
    if w - 1 >= 2:
        # ∂(cycle) must vanish: every (d-2)-face appears an even number of times
        _, cyc_inc = facets(cyc)
        odd = np.flatnonzero(np.bincount(cyc_inc.reshape(-1)) % 2)
        if odd.size:
            sub, _ = facets(cyc)
            raise NotACycleError(
                f"`cycle` is not a cycle: its boundary contains {odd.size} "
                f"simplex(es), e.g. {sub[odd[0]].tolist()}")
    faces, incidence = facets(simp)
    cyc_sorted = np.sort(cyc, axis=1)
    face_code, cyc_code = simplex_codes(faces, cyc_sorted)
    pos = np.searchsorted(face_code, cyc_code)  # faces are sorted by code
    pos_c = np.minimum(pos, face_code.size - 1)
    found = (pos < face_code.size) & (face_code[pos_c] == cyc_code)
    if not found.all():
        bad = int(np.flatnonzero(~found)[0])
        raise NotABoundaryError(
            f"`cycle` is not a boundary in this complex: its simplex "
            f"{cyc_sorted[bad].tolist()} is not a face of any simplex of `simplices`")
    cycle_mask = np.zeros(faces.shape[0], dtype=bool)
    cycle_mask[pos_c] = True
    return lexicographic_minimal_filling_mask(simp, order, cycle_mask,
                                              incidence=incidence, method=method)
