// Disjoint sets (union-find) with a small tag per set, packed in one int32 array.
//
// Shared by the lexicographic min cut and k-label partition (lexmincut.hpp),
// the co-tree of the maximum spanning tree (cotree.hpp) and any other pass
// of the engine that unites dual vertices in decreasing order.
//
// Layout: one int32 cell per element. A non-root stores its parent (>= 0); a
// root stores the negative code -1 - (((tag + 1) << kRankBits) | rank), so
// its rank and tag (a seed label, -1 for none) live in the root's own cell:
// on graphs of millions of vertices visited in random order a find costs one
// cache miss per level and nothing more (separate parent / rank / label
// arrays cost two to three times as much).
#pragma once

#include <cstddef>
#include <cstdint>

#include "lexfilter/large_array.hpp"

namespace lexfilter {

class PackedDisjointSets {
 public:
  static constexpr int kRankBits = 5;  // union by rank keeps ranks below 32
  static constexpr std::int32_t kRankMask = (1 << kRankBits) - 1;
  // largest tag a set can carry (tags are 0 .. kMaxTag, -1 = none)
  static constexpr std::int32_t kMaxTag = (1 << (31 - kRankBits)) - 2;

  // n singletons with tag -1.
  // Precondition: n < 2^31 - 1 (elements are int32).  Complexity: O(n).
  explicit PackedDisjointSets(std::size_t n) : cells_(n, -1) {}

  std::size_t size() const { return cells_.size(); }

  // The root of x, with path halving (every visited node skips to its
  // grandparent); with union by rank: inverse-Ackermann amortised.
  // Precondition: 0 <= x < size().
  std::int32_t find(std::int32_t x) {
    std::int32_t* c = cells_.data();
    for (;;) {
      const std::int32_t p = c[x];
      if (p < 0) return x;
      const std::int32_t g = c[p];
      if (g < 0) return p;
      c[x] = g;
      x = g;
    }
  }

  // The root of x without compressing its path: concurrent calls are safe
  // (no writes).  Precondition: 0 <= x < size().  O(rank).
  std::int32_t root(std::int32_t x) const {
    while (cells_[x] >= 0) x = cells_[x];
    return x;
  }

  // The tag of a root (-1 for none).  Precondition: root is a root.
  std::int32_t tag(std::int32_t root) const {
    return ((-1 - cells_[root]) >> kRankBits) - 1;
  }

  // Give a root the tag t (-1 <= t <= kMaxTag), keeping its rank.
  void set_tag(std::int32_t root, std::int32_t t) {
    const std::int32_t rank = (-1 - cells_[root]) & kRankMask;
    cells_[root] = code(t, rank);
  }

  // Unite two distinct roots by rank, the union tagged t; returns its root.
  // Preconditions: ra != rb, both roots, -1 <= t <= kMaxTag.  O(1).
  std::int32_t link(std::int32_t ra, std::int32_t rb, std::int32_t t) {
    std::int32_t* c = cells_.data();
    std::int32_t ka = (-1 - c[ra]) & kRankMask;
    const std::int32_t kb = (-1 - c[rb]) & kRankMask;
    if (ka < kb) {
      c[ra] = rb;
      c[rb] = code(t, kb);
      return rb;
    }
    c[rb] = ra;
    if (ka == kb) ++ka;
    c[ra] = code(t, ka);
    return ra;
  }

  // Points every element straight at its root, roots[x] (as root(x)
  // returned it, computed before: no other call in between): finds after
  // it take one step. Writes only x's own cell, so threads may share the
  // elements out.  Precondition: 0 <= lo <= hi <= size().  O(hi - lo).
  void point_at_roots(const std::int32_t* roots, std::size_t lo, std::size_t hi) {
    std::int32_t* c = cells_.data();
    for (std::size_t x = lo; x < hi; ++x)
      if (c[x] >= 0) c[x] = roots[x];
  }

  // Hint that x's cell (then, with prefetch_parent, its parent's) will be
  // read soon: the passes issue these some edges ahead, so that many cache
  // misses are in flight at once.  Any x in range; never faults.
  void prefetch(std::int32_t x) const { __builtin_prefetch(cells_.data() + x, 1); }
  void prefetch_parent(std::int32_t x) const {
    const std::int32_t p = cells_[x];
    if (p >= 0) __builtin_prefetch(cells_.data() + p, 1);
  }

  // out[x] = tag of x's set, for every x; compresses every path fully.
  // L: any signed integer type holding -1 .. the largest tag used.
  // Precondition: out has size() entries.  Complexity: O(n α(n)).
  template <class L>
  void tags_of_all(L* out) {
    std::int32_t* c = cells_.data();
    const std::int32_t n = static_cast<std::int32_t>(size());
    constexpr std::int32_t kAhead = 32;  // parents are random: prefetch them ahead
    for (std::int32_t x = 0; x < n; ++x) {
      if (x + kAhead < n) {
        const std::int32_t q = c[x + kAhead];
        if (q >= 0) __builtin_prefetch(c + q);
      }
      std::int32_t r = x;
      while (c[r] >= 0) r = c[r];
      std::int32_t y = x;
      while (c[y] >= 0 && c[y] != r) {
        const std::int32_t next = c[y];
        c[y] = r;
        y = next;
      }
      out[x] = static_cast<L>(((-1 - c[r]) >> kRankBits) - 1);
    }
  }

 private:
  static std::int32_t code(std::int32_t t, std::int32_t rank) {
    return -1 - (((t + 1) << kRankBits) | rank);
  }

  LargeArray<std::int32_t> cells_;
};

}  // namespace lexfilter
