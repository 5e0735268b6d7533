// The paper's Algorithms 1-4 over Z/2 on sparse columns (compressed sparse
// column arrays: column j is indices[indptr[j] .. indptr[j + 1]), rows
// strictly increasing). lexfilter/core/_reduction.py wraps them and keeps a
// plain-Python reference that makes the same column additions in the same
// order; the results are identical, array for array.
//
// "low(j)" is the largest row of column j (PHAT's "pivot").
//
// Cohen-Steiner, Lieutier, Vuillamy, Lexicographic optimal homologous
// chains and applications to point cloud triangulations, SoCG 2020.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lexfilter {

struct ColumnReduction {
  std::vector<std::int64_t> r_ptr, r_ind;  // R, (n_cols + 1) and (nnz)
  std::vector<std::int64_t> v_ptr, v_ind;  // V with R = D V; empty unless track_v
  std::vector<std::int64_t> low;           // (n_cols,), -1 for a zero column
  std::vector<std::int64_t> pivot_of_row;  // (n_rows,), -1 when no column has that low
};

// Algorithm 1, the standard reduction: for j = 0, 1, ...: while R_j != 0 and
// some k < j has low(R_k) = low(R_j), add R_k to R_j (and V_k to V_j). No
// clearing or twist (V must stay exact). Worst case O(n_cols^3) time; the
// columns are sorted merges, so O(nnz(R) + nnz(V)) memory.
ColumnReduction reduce_columns(const std::int64_t* indptr, const std::int64_t* indices,
                               std::size_t n_rows, std::size_t n_cols, bool track_v);

// The top-down sweep shared by Algorithms 2, 3 and 4: for i = n - 1 .. 0,
// if mask[i]: k = pivot[i]; add column A_k to mask (and B_k to acc when
// b_ptr is not null); if k == -1, skip, or stop when `strict`. Column A_k
// must have low i. Returns -1, or the row where a strict sweep stopped.
// O(n + the entries of the columns added).
std::int64_t sweep_columns(std::uint8_t* mask, std::size_t n, const std::int64_t* pivot,
                           const std::int64_t* a_ptr, const std::int64_t* a_ind,
                           const std::int64_t* b_ptr, const std::int64_t* b_ind,
                           std::uint8_t* acc, bool strict);

}  // namespace lexfilter
