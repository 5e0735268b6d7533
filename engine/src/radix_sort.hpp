// LSD radix sort shared by the stages that sort by a 64-bit key (the
// triangle order, the filtration of the voids, the Morton numbering).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "lexfilter/delaunay.hpp"
#include "parallel.hpp"

namespace lexfilter::detail {

namespace radix_detail {

constexpr int kBits = 11;
constexpr std::size_t kBuckets = std::size_t(1) << kBits;

// passes over the key's bits from low_bit up, and the digit of pass p
inline int passes_from(int low_bit) { return (64 - low_bit + kBits - 1) / kBits; }
inline std::size_t digit(std::uint64_t key, int low_bit, int p) {
  return std::size_t((key >> (low_bit + p * kBits)) & (kBuckets - 1));
}

// one thread: every pass's counts from one scan of the keys
inline void sort_sequential(std::vector<std::uint64_t>& key, std::vector<Index>& row,
                            int low_bit) {
  const int passes = passes_from(low_bit);
  const std::size_t m = key.size();
  auto digit = [low_bit](std::uint64_t k, int p) { return radix_detail::digit(k, low_bit, p); };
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

}  // namespace radix_detail

// LSD radix sort of (key, row) pairs by the key's bits from low_bit up (all
// 64 by default; the voids sort on the top 32), 11 bits a pass; a pass whose
// digit is the same for every key is skipped. Stable: equal keys (in those
// bits) keep their row order. threads > 1: each pass counts and scatters
// contiguous chunks on the threads, each chunk's keys going after those of
// the chunks before it in every bucket: the order of the sequential sort.
inline void radix_sort(std::vector<std::uint64_t>& key, std::vector<Index>& row, int low_bit = 0,
                       int threads = 1) {
  using radix_detail::kBuckets;
  const int passes = radix_detail::passes_from(low_bit);
  const std::size_t m = key.size();
  if (m == 0) return;
  auto digit = [low_bit](std::uint64_t k, int p) { return radix_detail::digit(k, low_bit, p); };
  // chunks of at least 1 << 16 keys, so small sorts stay on one thread
  const std::size_t most = threads > 1 ? 4 * std::size_t(threads) : 1;
  const std::size_t chunks = std::max<std::size_t>(1, std::min(most, m >> 16));
  if (chunks == 1) return radix_detail::sort_sequential(key, row, low_bit);
  auto chunk_begin = [&](std::size_t c) { return c * m / chunks; };
  std::vector<std::size_t> count(chunks * kBuckets);
  std::vector<std::uint64_t> key2(m);
  std::vector<Index> row2(m);
  for (int p = 0; p < passes; ++p) {
    std::fill(count.begin(), count.end(), 0);
    for_each_index(threads, chunks, [&](std::size_t c) {
      std::size_t* h = count.data() + c * kBuckets;
      for (std::size_t i = chunk_begin(c); i < chunk_begin(c + 1); ++i) ++h[digit(key[i], p)];
    }, 1);
    // bucket-major, chunk-minor offsets
    std::size_t sum = 0;
    bool one_digit = false;
    for (std::size_t b = 0; b < kBuckets; ++b) {
      std::size_t in_bucket = 0;
      for (std::size_t c = 0; c < chunks; ++c) {
        const std::size_t k = count[c * kBuckets + b];
        count[c * kBuckets + b] = sum;
        sum += k;
        in_bucket += k;
      }
      one_digit = one_digit || in_bucket == m;
    }
    if (one_digit) continue;
    for_each_index(threads, chunks, [&](std::size_t c) {
      std::size_t* at = count.data() + c * kBuckets;
      for (std::size_t i = chunk_begin(c); i < chunk_begin(c + 1); ++i) {
        const std::size_t to = at[digit(key[i], p)]++;
        key2[to] = key[i];
        row2[to] = row[i];
      }
    }, 1);
    key.swap(key2);
    row.swap(row2);
  }
}

}  // namespace lexfilter::detail
