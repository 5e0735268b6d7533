// engine/src/radix_sort.hpp against std::stable_sort on keys with many ties,
// for 1, 2 and 3 threads (several chunks a pass from 2 threads on); prints
// one line per case and exits 1 on the first difference.
#include <algorithm>
#include <cstdio>
#include <numeric>
#include <random>
#include <vector>

#include "radix_sort.hpp"

using lexfilter::Index;

int main() {
  std::mt19937_64 rng(7);
  const std::size_t m = 300000;  // > 2 << 16: chunks from 2 threads on
  std::vector<std::uint64_t> keys(m);
  for (int low_bit : {0, 32}) {
    // few distinct keys (ties everywhere) spread over every digit
    for (auto& k : keys) k = (rng() % 997) * 0x9E3779B97F4A7C15ull;
    std::vector<Index> expected(m);
    std::iota(expected.begin(), expected.end(), Index(0));
    const std::uint64_t mask = low_bit ? ~((std::uint64_t(1) << low_bit) - 1) : ~std::uint64_t(0);
    std::stable_sort(expected.begin(), expected.end(), [&](Index a, Index b) {
      return (keys[std::size_t(a)] & mask) < (keys[std::size_t(b)] & mask);
    });
    for (int threads : {1, 2, 3}) {
      std::vector<std::uint64_t> k = keys;
      std::vector<Index> row(m);
      std::iota(row.begin(), row.end(), Index(0));
      lexfilter::detail::radix_sort(k, row, low_bit, threads);
      const bool same = row == expected;
      std::printf("low_bit %d threads %d: %s\n", low_bit, threads,
                  same ? "same as std::stable_sort" : "DIFFERS");
      if (!same) return 1;
    }
  }
  return 0;
}
