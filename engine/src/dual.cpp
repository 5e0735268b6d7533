#include "lexfilter/dual.hpp"

#include <algorithm>
#include <atomic>
#include <string>
#include <vector>

#include "lexfilter/errors.hpp"
#include "parallel.hpp"

namespace lexfilter {

std::size_t count_listed_faces(const Index* neighbors, std::size_t n_tets, int threads) {
  const std::size_t ranges = threads > 1 ? 4 * std::size_t(threads) : 1;
  std::vector<std::size_t> listed(ranges, 0);
  detail::for_each_range(threads, ranges, n_tets,
                         [&](std::size_t r, std::size_t first, std::size_t last) {
    std::size_t f = 0;  // a counter of its own (no false sharing)
    for (std::size_t i = first; i < last; ++i)
      for (int k = 0; k < 4; ++k) {
        const Index j = neighbors[4 * i + k];
        f += (j < 0 || std::size_t(j) > i);
      }
    listed[r] = f;
  });
  std::size_t f = 0;
  for (const std::size_t k : listed) f += k;
  return f;
}

DualGraph dual_graph(const Index* tets, const Index* nbrs, std::size_t t, int threads) {
  for (std::size_t i = 0; i < 4 * t; ++i)
    if (nbrs[i] < -1 || nbrs[i] >= Index(t))
      throw InvalidInputError("`neighbors` has an index out of range [-1, t)");
  // faces each tetrahedron lists: those towards a larger neighbour or the hull
  std::vector<std::size_t> start(t + 1, 0);
  for (std::size_t i = 0; i < t; ++i) {
    int c = 0;
    for (int k = 0; k < 4; ++k) {
      const Index j = nbrs[4 * i + k];
      c += (j < 0 || std::size_t(j) > i);
    }
    start[i + 1] = start[i] + c;
  }
  DualGraph g;
  g.n_tets = Index(t);
  const std::size_t f = start[t];
  g.triangles.resize(3 * f);
  g.dual_edges.resize(2 * f);
  g.opposite.resize(2 * f);
  std::atomic<std::size_t> bad{t};  // smallest tetrahedron whose neighbour does not list it
  detail::for_each_index(threads, t, [&](std::size_t i) {
    std::size_t e = start[i];
    for (int k = 0; k < 4; ++k) {
      const Index j = nbrs[4 * i + k];
      if (!(j < 0 || std::size_t(j) > i)) continue;
      Index a = tets[4 * i + ((k + 1) & 3)], b = tets[4 * i + ((k + 2) & 3)],
            c = tets[4 * i + ((k + 3) & 3)];
      if (a > b) std::swap(a, b);
      if (b > c) std::swap(b, c);
      if (a > b) std::swap(a, b);
      g.triangles[3 * e] = a;
      g.triangles[3 * e + 1] = b;
      g.triangles[3 * e + 2] = c;
      g.dual_edges[2 * e] = Index(i);
      g.opposite[2 * e] = tets[4 * i + k];
      if (j < 0) {
        g.dual_edges[2 * e + 1] = Index(t);
        g.opposite[2 * e + 1] = -1;
      } else {
        g.dual_edges[2 * e + 1] = j;
        int back = -1;
        for (int m = 0; m < 4; ++m)
          if (nbrs[4 * std::size_t(j) + m] == Index(i)) back = m;
        if (back < 0) {
          std::size_t cur = bad.load();
          while (i < cur && !bad.compare_exchange_weak(cur, i)) {
          }
          back = 0;
        }
        g.opposite[2 * e + 1] = tets[4 * std::size_t(j) + back];
      }
      ++e;
    }
  });
  if (bad.load() < t)
    throw InvalidInputError("`neighbors` is not symmetric: tetrahedron " +
                            std::to_string(bad.load()) +
                            " lists a neighbour that does not list it back");
  return g;
}

}  // namespace lexfilter
