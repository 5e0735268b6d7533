// LSD radix sort shared by the stages that sort by a 64-bit key (the
// triangle order, the filtration of the voids, the Morton numbering).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lexfilter/delaunay.hpp"

namespace lexfilter::detail {

// LSD radix sort of (key, row) pairs by the key's bits from low_bit up (all
// 64 by default; the voids sort on the top 32), 11 bits a pass; a pass whose
// digit is the same for every key is skipped. Stable: equal keys (in those
// bits) keep their row order.
inline void radix_sort(std::vector<std::uint64_t>& key, std::vector<Index>& row, int low_bit = 0) {
  constexpr int kBits = 11;
  constexpr std::size_t kBuckets = std::size_t(1) << kBits;
  const int passes = (64 - low_bit + kBits - 1) / kBits;
  const std::size_t m = key.size();
  if (m == 0) return;
  auto digit = [low_bit](std::uint64_t k, int p) {
    return std::size_t((k >> (low_bit + p * kBits)) & (kBuckets - 1));
  };
  std::vector<std::size_t> count(std::size_t(passes) * kBuckets, 0);
  for (std::size_t i = 0; i < m; ++i)
    for (int p = 0; p < passes; ++p) ++count[std::size_t(p) * kBuckets + digit(key[i], p)];
  std::vector<std::uint64_t> key2(m);
  std::vector<Index> row2(m);
  for (int p = 0; p < passes; ++p) {
    std::size_t* c = count.data() + std::size_t(p) * kBuckets;
    if (c[digit(key[0], p)] == m) continue;  // one digit
    std::size_t sum = 0;
    for (std::size_t b = 0; b < kBuckets; ++b) {
      const std::size_t k = c[b];
      c[b] = sum;
      sum += k;
    }
    for (std::size_t i = 0; i < m; ++i) {
      const std::size_t at = c[digit(key[i], p)]++;
      key2[at] = key[i];
      row2[at] = row[i];
    }
    key.swap(key2);
    row.swap(row2);
  }
}

}  // namespace lexfilter::detail
