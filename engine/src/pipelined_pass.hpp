// The greedy union-find passes over edges in rank order, largest first, with
// their loads in flight ahead of the unions (lexmincut.cpp's cuts and
// forests, cotree.cpp's parity pass, voids.cpp's elder rule). `Sets` is any
// disjoint-set forest with prefetch(x) and prefetch_parent(x); step(slot)
// runs the finds and unions of one edge, in rank order, m - 1 down to 0, on
// the calling thread.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <thread>

#include "lexfilter/dual.hpp"
#include "lexfilter/large_array.hpp"

namespace lexfilter::detail {

// Edges are visited in a software pipeline, `kAhead` ranks deep: the edge
// row of rank p - 2 kAhead is prefetched, the row of rank p - kAhead is read
// (its ends' cells prefetched), the parents of rank p - kAhead / 2 are
// prefetched, and rank p is processed on warm lines. The loads of different
// edges are independent, so many cache misses are in flight at once.
constexpr std::int64_t kAhead = 32;
constexpr std::int64_t kRing = 2 * kAhead;  // slots of ranks p - kAhead .. p; a power of two

struct Slot {
  std::int64_t e;
  std::int32_t u, v;
};

// The pass itself over any edge source: src.edge_at(p) is the edge of rank
// p, src.prefetch_row(e) hints its row, src.ends(e, u, v) reads its ends.
template <class Source, class Sets, class Step>
void pipelined_pass(const Source& src, std::int64_t m, Sets& sets, Step&& step) {
  Slot ring[kRing];
  auto load = [&](std::int64_t p) {
    const std::uint64_t e = src.edge_at(p);
    Slot& s = ring[p & (kRing - 1)];
    s.e = static_cast<std::int64_t>(e);
    src.ends(e, s.u, s.v);
    sets.prefetch(s.u);
    sets.prefetch(s.v);
  };
  for (std::int64_t p = m - 1; p >= std::max<std::int64_t>(m - kAhead, 0); --p) load(p);
  for (std::int64_t p = m - 1; p >= 0; --p) {
    const std::int64_t far = p - 2 * kAhead;
    if (far >= 0) src.prefetch_row(src.edge_at(far));
    if (p - kAhead >= 0) load(p - kAhead);
    const std::int64_t mid = p - kAhead / 2;
    if (mid >= 0) {
      const Slot& s = ring[mid & (kRing - 1)];
      sets.prefetch_parent(s.u);
      sets.prefetch_parent(s.v);
    }
    step(ring[p & (kRing - 1)]);
  }
}

// The same pass on two threads, for graphs whose edge rows are read in
// random order (an arbitrary `edges` array; the voids' triangles in value
// order): a helper thread gathers the edges of rank m-1 down to 0 into
// blocks of slots (the random reads of the rows, their index checks, and
// mark(e) for each edge), while this thread runs step over the filled
// blocks, in the same order: results are those of pipelined_pass, bit for
// bit. Each core keeps its own misses in flight (rows on one, union-find
// cells on the other). An exception of the helper (a bad index) stops both
// and is rethrown here after the join.
constexpr std::int64_t kBlock = 8192;   // slots per block (128 KiB)
constexpr std::int64_t kBlocks = 4;     // blocks in the ring
constexpr std::int64_t kRowAhead = 64;  // ranks between a row's prefetch and its read

// Waits until ready() holds or stop is set; spins briefly, then yields (the
// other thread may share this core on a busy machine).
template <class Ready>
void wait_for(const std::atomic<bool>& stop, Ready&& ready) {
  for (int spins = 0; !ready() && !stop.load(std::memory_order_acquire); ++spins) {
#if defined(__x86_64__) || defined(__i386__)
    if (spins < 64) {
      __builtin_ia32_pause();
      continue;
    }
#endif
    std::this_thread::yield();
  }
}

template <class Source, class Sets, class Mark, class Step>
void two_thread_pass(const Source& src, std::int64_t m, Sets& sets, Mark&& mark, Step&& step) {
  LargeArray<Slot> ring(static_cast<std::size_t>(kBlock * kBlocks));
  const std::int64_t n_blocks = (m + kBlock - 1) / kBlock;
  std::atomic<std::int64_t> filled{0}, done{0};  // blocks gathered, blocks united
  std::atomic<bool> stop{false};
  std::exception_ptr error;
  std::thread gatherer([&] {
    try {
      for (std::int64_t p = m - 1; p >= std::max<std::int64_t>(m - kRowAhead, 0); --p)
        src.prefetch_row(src.edge_at(p));
      for (std::int64_t b = 0; b < n_blocks; ++b) {
        wait_for(stop, [&] { return b - done.load(std::memory_order_acquire) < kBlocks; });
        if (stop.load(std::memory_order_acquire)) return;
        Slot* slots = ring.data() + (b % kBlocks) * kBlock;
        const std::int64_t hi = m - b * kBlock, cnt = std::min(kBlock, hi);
        for (std::int64_t i = 0; i < cnt; ++i) {
          const std::int64_t p = hi - 1 - i;
          if (p >= kRowAhead) src.prefetch_row(src.edge_at(p - kRowAhead));
          const std::uint64_t e = src.edge_at(p);
          Slot& s = slots[i];
          s.e = static_cast<std::int64_t>(e);
          src.ends(e, s.u, s.v);  // checks e and its ends
          mark(e);
        }
        filled.store(b + 1, std::memory_order_release);
      }
    } catch (...) {
      error = std::current_exception();
      stop.store(true, std::memory_order_release);
    }
  });
  struct Join {  // the helper is stopped and joined on every way out
    std::atomic<bool>& stop;
    std::thread& t;
    ~Join() {
      stop.store(true, std::memory_order_release);
      t.join();
    }
  };
  {
    Join join{stop, gatherer};
    constexpr std::int64_t kCellAhead = kAhead, kParentAhead = kAhead / 2;
    for (std::int64_t b = 0; b < n_blocks; ++b) {
      wait_for(stop, [&] { return filled.load(std::memory_order_acquire) > b; });
      if (stop.load(std::memory_order_acquire)) break;
      const Slot* slots = ring.data() + (b % kBlocks) * kBlock;
      const std::int64_t cnt = std::min(kBlock, m - b * kBlock);
      for (std::int64_t i = 0; i < std::min(kCellAhead, cnt); ++i) {
        sets.prefetch(slots[i].u);
        sets.prefetch(slots[i].v);
      }
      for (std::int64_t i = 0; i < cnt; ++i) {
        if (i + kCellAhead < cnt) {
          sets.prefetch(slots[i + kCellAhead].u);
          sets.prefetch(slots[i + kCellAhead].v);
        }
        if (i + kParentAhead < cnt) {
          sets.prefetch_parent(slots[i + kParentAhead].u);
          sets.prefetch_parent(slots[i + kParentAhead].v);
        }
        step(slots[i]);
      }
      done.store(b + 1, std::memory_order_release);
    }
  }
  if (error) std::rethrow_exception(error);
}

// The passes' view of a face-code order: code c = 4 t + i is the face of
// tetrahedron t opposite its vertex i, between t and its neighbour i (the
// outside dual vertex across the hull)
struct FaceEdges {
  const FaceCode* order;
  const Index* neighbors;
  std::int32_t outside;
  std::uint64_t edge_at(std::int64_t p) const { return order[p]; }
  void prefetch_row(std::uint64_t c) const { __builtin_prefetch(neighbors + c); }
  void ends(std::uint64_t c, std::int32_t& u, std::int32_t& v) const {
    u = static_cast<std::int32_t>(c >> 2);
    const Index j = neighbors[c];
    v = j < 0 ? outside : j;
  }
};

}  // namespace lexfilter::detail
