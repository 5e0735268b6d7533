// Index loops on TBB's threads when the engine has TBB and threads > 1.
// Each f(i) must write only its own outputs: results do not depend on the
// thread count.
#pragma once

#include <cstddef>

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

}  // namespace lexfilter::detail
