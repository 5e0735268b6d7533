// LSD radix sort shared by the stages that sort by a 64-bit key (the
// triangle order, the filtration of the voids, the Morton numbering).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lexfilter/delaunay.hpp"

namespace lexfilter::detail {

// LSD radix sort of (key, row) pairs by key, 11 bits a pass; a pass whose
// digit is the same for every key is skipped. Stable: equal keys keep
// their row order.
inline void radix_sort(std::vector<std::uint64_t>& key, std::vector<Index>& row) {
  constexpr int kBits = 11;
  constexpr std::size_t kBuckets = std::size_t(1) << kBits;
  constexpr int kPasses = (64 + kBits - 1) / kBits;
  const std::size_t m = key.size();
  std::vector<std::size_t> count(kPasses * kBuckets, 0);
  for (std::size_t i = 0; i < m; ++i)
    for (int p = 0; p < kPasses; ++p) ++count[p * kBuckets + ((key[i] >> (p * kBits)) & (kBuckets - 1))];
  std::vector<std::uint64_t> key2(m);
  std::vector<Index> row2(m);
  for (int p = 0; p < kPasses; ++p) {
    std::size_t* c = count.data() + p * kBuckets;
    if (m == 0 || c[(key[0] >> (p * kBits)) & (kBuckets - 1)] == m) continue;  // one digit
    std::size_t sum = 0;
    for (std::size_t b = 0; b < kBuckets; ++b) {
      const std::size_t k = c[b];
      c[b] = sum;
      sum += k;
    }
    for (std::size_t i = 0; i < m; ++i) {
      const std::size_t at = c[(key[i] >> (p * kBits)) & (kBuckets - 1)]++;
      key2[at] = key[i];
      row2[at] = row[i];
    }
    key.swap(key2);
    row.swap(row2);
  }
}

}  // namespace lexfilter::detail
