"""Lexicographic optimal chains over Z/2: the paper's algorithms on any complex.

Conventions, once for the whole package:

- a *d-chain* is a set of d-simplices, given as a boolean mask or an index
  array over an ``(m, d + 1)`` int64 array of simplices (vertex indices);
- ``order`` is the total order on the simplices as **indices from smallest to
  largest** (what ``np.argsort`` of a key returns);
- the lexicographic order on chains: C1 < C2 iff the largest simplex of
  C1 Δ C2 lies in C2 (weights ``2**rank``);
- ``low(j)`` of a matrix column is its largest row index, the "pivot" of
  PHAT and Ripser.

Contents: the sparse Z/2 column store and reductions (Alg 1–4), the
lexicographic min cut and its k-label version (Alg 5, union-find), and the
quasilinear co-tree filling (shared/DESIGN.md §4). This package never
imports PyMeshLab.

References
----------
D. Cohen-Steiner, A. Lieutier, J. Vuillamy, *Lexicographic optimal homologous
chains and applications to point cloud triangulations*, SoCG 2020.
"""

from .._lazy import lazy_attributes

__all__ = [
    "lexicographic_optimal_homologous_chain",
    "lexicographic_minimal_filling",
    "cotree_filling",
    "CotreeInfo",
    "lexicographic_min_cut",
    "lexicographic_partition",
    "spanning_forest_labelling",
    "maximum_spanning_forest",
    "partition_on_forest",
    "SpanningForest",
    "MinCut",
    "Partition",
    "Z2Matrix",
    "boundary_matrix",
    "reduce_boundary_matrix",
    "Reduction",
    "total_reduction",
    "find_chain_with_boundary",
    "minimal_chain_with_boundary",
]

# imported on first use: NumPy, the engine, SciPy (the min-cut references) cost an import
__getattr__, __dir__ = lazy_attributes(globals(), {
    "CotreeInfo": "._cotree", "cotree_filling": "._cotree",
    "lexicographic_minimal_filling": "._chains",
    "lexicographic_optimal_homologous_chain": "._chains",
    "MinCut": "._lexmincut", "Partition": "._lexmincut", "SpanningForest": "._lexmincut",
    "lexicographic_min_cut": "._lexmincut", "lexicographic_partition": "._lexmincut",
    "maximum_spanning_forest": "._lexmincut", "partition_on_forest": "._lexmincut",
    "spanning_forest_labelling": "._lexmincut",
    "Reduction": "._reduction", "find_chain_with_boundary": "._reduction",
    "minimal_chain_with_boundary": "._reduction", "reduce_boundary_matrix": "._reduction",
    "total_reduction": "._reduction",
    "Z2Matrix": "._z2", "boundary_matrix": "._z2",
})
