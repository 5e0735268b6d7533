// Index loops on TBB's threads when the engine has TBB and threads > 1.
// Each f(i) must write only its own outputs: results do not depend on the
// thread count.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

#ifdef CGAL_LINKED_WITH_TBB
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#endif

namespace lexfilter::detail {

// `grain`: indices per task (and the least n worth more than one thread).
template <class F>
void for_each_index(int threads, std::size_t n, const F& f, std::size_t grain = 4096) {
#ifdef CGAL_LINKED_WITH_TBB
  if (threads > 1 && n > grain) {
    tbb::task_arena arena(threads);
    arena.execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, grain),
                        [&f](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t i = r.begin(); i != r.end(); ++i) f(i);
                        });
    });
    return;
  }
#endif
  (void)threads;
  (void)grain;
  for (std::size_t i = 0; i < n; ++i) f(i);
}

// f(r, first, last) on `ranges` contiguous ranges of [0, n), on `threads`
// threads (more ranges than threads balance a busy machine).
template <class F>
void for_each_range(int threads, std::size_t ranges, std::size_t n, const F& f) {
  for_each_index(
      threads, ranges, [&](std::size_t r) { f(r, n * r / ranges, n * (r + 1) / ranges); }, 1);
}

// the same, a range a thread
template <class F>
void for_each_range(int ranges, std::size_t n, const F& f) {
  for_each_range(ranges, std::size_t(ranges), n, f);
}

// A union-find pass whose outcome is the partition alone (not which element
// ends as a root), on `ranges` contiguous ranges of the elements [0, n) at
// once: pass(r, first, last, across) unites the pairs with both ends in
// [first, last), which read and write only those elements' cells when every
// set starts within one range (no locks), and appends the other pairs to
// `across`; unite(pair) takes those afterwards on the calling thread, range
// after range. In a spatial order of the elements few pairs cross.
template <class Pair, class Pass, class Unite>
void unite_in_ranges(int ranges, std::size_t n, const Pass& pass, const Unite& unite) {
  std::vector<std::vector<Pair>> across(std::size_t(std::max(ranges, 1)));
  for_each_range(int(across.size()), n, [&](std::size_t r, std::size_t first, std::size_t last) {
    pass(r, first, last, across[r]);
  });
  for (auto& list : across) {
    for (const Pair& x : list) unite(x);
    std::vector<Pair>().swap(list);
  }
}

}  // namespace lexfilter::detail
