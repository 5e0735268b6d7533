#include "lexfilter/reduction.hpp"

#include <algorithm>

namespace lexfilter {

namespace {

// out = sorted symmetric difference of a[0, la) and b[0, lb); returns its size
std::size_t xor_merge(const std::int64_t* a, std::size_t la, const std::int64_t* b,
                      std::size_t lb, std::int64_t* out) {
  std::size_t i = 0, j = 0, n = 0;
  while (i < la && j < lb) {
    if (a[i] < b[j]) {
      out[n++] = a[i++];
    } else if (b[j] < a[i]) {
      out[n++] = b[j++];
    } else {
      ++i, ++j;
    }
  }
  while (i < la) out[n++] = a[i++];
  while (j < lb) out[n++] = b[j++];
  return n;
}

}  // namespace

ColumnReduction reduce_columns(const std::int64_t* indptr, const std::int64_t* indices,
                               std::size_t n_rows, std::size_t n_cols, bool track_v) {
  ColumnReduction red;
  red.r_ptr.assign(n_cols + 1, 0);
  red.v_ptr.assign(n_cols + 1, 0);
  red.low.assign(n_cols, -1);
  red.pivot_of_row.assign(n_rows, -1);
  red.r_ind.reserve(std::size_t(indptr[n_cols]));
  if (track_v) red.v_ind.reserve(n_cols);
  // a column never holds more than n_rows rows (n_cols for V)
  std::vector<std::int64_t> ra(n_rows + 1), rb(n_rows + 1);
  std::vector<std::int64_t> va(track_v ? n_cols + 1 : 1), vb(track_v ? n_cols + 1 : 1);
  for (std::size_t j = 0; j < n_cols; ++j) {
    std::size_t lr = std::size_t(indptr[j + 1] - indptr[j]);
    std::copy(indices + indptr[j], indices + indptr[j + 1], ra.begin());
    std::size_t lv = 0;
    if (track_v) va[lv++] = std::int64_t(j);
    while (lr > 0) {
      const std::int64_t k = red.pivot_of_row[ra[lr - 1]];
      if (k == -1) break;
      // columns left of j are final: R_k is red.r_ind[r_ptr[k], r_ptr[k + 1])
      lr = xor_merge(ra.data(), lr, red.r_ind.data() + red.r_ptr[k],
                     std::size_t(red.r_ptr[k + 1] - red.r_ptr[k]), rb.data());
      ra.swap(rb);
      if (track_v) {
        lv = xor_merge(va.data(), lv, red.v_ind.data() + red.v_ptr[k],
                       std::size_t(red.v_ptr[k + 1] - red.v_ptr[k]), vb.data());
        va.swap(vb);
      }
    }
    red.r_ind.insert(red.r_ind.end(), ra.begin(), ra.begin() + lr);
    red.r_ptr[j + 1] = std::int64_t(red.r_ind.size());
    if (track_v) {
      red.v_ind.insert(red.v_ind.end(), va.begin(), va.begin() + lv);
      red.v_ptr[j + 1] = std::int64_t(red.v_ind.size());
    }
    if (lr > 0) {
      red.low[j] = ra[lr - 1];
      red.pivot_of_row[ra[lr - 1]] = std::int64_t(j);
    }
  }
  if (!track_v) red.v_ptr.clear();
  return red;
}

std::int64_t sweep_columns(std::uint8_t* mask, std::size_t n, const std::int64_t* pivot,
                           const std::int64_t* a_ptr, const std::int64_t* a_ind,
                           const std::int64_t* b_ptr, const std::int64_t* b_ind,
                           std::uint8_t* acc, bool strict) {
  for (std::size_t i = n; i-- > 0;) {
    if (!mask[i]) continue;
    const std::int64_t k = pivot[i];
    if (k == -1) {
      if (strict) return std::int64_t(i);
      continue;
    }
    for (std::int64_t p = a_ptr[k]; p < a_ptr[k + 1]; ++p) mask[a_ind[p]] ^= 1;
    if (b_ptr != nullptr)
      for (std::int64_t p = b_ptr[k]; p < b_ptr[k + 1]; ++p) acc[b_ind[p]] ^= 1;
  }
  return -1;
}

}  // namespace lexfilter
