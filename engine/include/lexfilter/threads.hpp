// How many threads a stage may use.
#pragma once

#include <cstddef>

namespace lexfilter {

// Threads for a stage of `work` items given the caller's request:
// `requested` > 0 is taken as is; 0 means the engine's default, which is
// LEXFILTER_THREADS when set (a positive integer, else InvalidInputError),
// otherwise several threads only when the work is large (>= 500000 items),
// the machine has more than one hardware thread and, where the load is known,
// a core is idle (not busy with other processes: threads.cpp; busy cores
// make CGAL's parallel insertion slower than one thread: 9-13 s against
// 4.3 s at 200k points, 2 loaded cores).
// Results never depend on the count (every parallel stage is bit-identical).
int stage_threads(int requested, std::size_t work);

}  // namespace lexfilter
