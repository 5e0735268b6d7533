#include "lexfilter/order.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "parallel.hpp"
#include "radix_sort.hpp"


namespace lexfilter {

namespace {

inline void sort3(Index& a, Index& b, Index& c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
}

// |p_i - p_j|^2 for i < j, summed in coordinate order as _order._sqdist
inline double sqdist(const double* p, Index i, Index j) {
  double s = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double d = p[3 * std::size_t(i) + k] - p[3 * std::size_t(j) + k];
    s += d * d;
  }
  return s;
}

// _order._triangle_radii_kernel, expression for expression
inline void radii(const double* p, Index a, Index b, Index c, double& r_b, double& r_c) {
  sort3(a, b, c);
  const double eab = sqdist(p, a, b);
  const double eac = sqdist(p, a, c);
  const double ebc = sqdist(p, b, c);
  // |u x v|^2 = |u|^2 |v|^2 - (u.v)^2, with u = b - a, v = c - a
  double uv = 0.0;
  for (int k = 0; k < 3; ++k)
    uv += (p[3 * std::size_t(b) + k] - p[3 * std::size_t(a) + k]) *
          (p[3 * std::size_t(c) + k] - p[3 * std::size_t(a) + k]);
  const double cross2 = eab * eac - uv * uv;
  const double longest = std::max(std::max(eab, eac), ebc);
  const double rc = cross2 > 0.0 ? std::sqrt(eab * eac * ebc / cross2) * 0.5
                                 : std::numeric_limits<double>::infinity();
  // right or obtuse (or flat): ball on the longest edge
  r_b = (2.0 * longest >= eab + eac + ebc || !std::isfinite(rc)) ? std::sqrt(longest) * 0.5 : rc;
  r_c = rc;
}



}  // namespace

void triangle_radii(const double* points, const Index* triangles, std::size_t m, double* r_b,
                    double* r_c, int threads) {
  detail::for_each_index(threads, m, [&](std::size_t t) {
    const Index* q = triangles + 3 * t;
    radii(points, q[0], q[1], q[2], r_b[t], r_c[t]);
  });
}


std::vector<Index> triangle_order(const double* points, const Index* triangles, std::size_t m,
                                  int threads) {
  // R_B >= 0, so its IEEE bits order as the values do (+0 first)
  std::vector<double> r_c(m);
  std::vector<std::uint64_t> key(m);
  std::vector<Index> order(m);
  detail::for_each_index(threads, m, [&](std::size_t t) {
    const Index* q = triangles + 3 * t;
    double rb;
    radii(points, q[0], q[1], q[2], rb, r_c[t]);
    std::memcpy(&key[t], &rb, sizeof rb);
    order[t] = Index(t);
  });
  detail::radix_sort(key, order);
  // runs of exactly equal R_B by the tie rule of _order._before: R_C
  // descending, sorted triple, then the row
  auto before = [&](Index x, Index y) {
    const double cx = r_c[x], cy = r_c[y];
    if (cx != cy) return cx > cy;
    Index a[3], b[3];
    std::memcpy(a, triangles + 3 * std::size_t(x), sizeof a);
    std::memcpy(b, triangles + 3 * std::size_t(y), sizeof b);
    sort3(a[0], a[1], a[2]);
    sort3(b[0], b[1], b[2]);
    for (int k = 0; k < 3; ++k)
      if (a[k] != b[k]) return a[k] < b[k];
    return x < y;
  };
  for (std::size_t lo = 0; lo < m;) {
    std::size_t hi = lo + 1;
    while (hi < m && key[hi] == key[lo]) ++hi;
    if (hi - lo > 1) std::sort(order.begin() + lo, order.begin() + hi, before);
    lo = hi;
  }
  return order;
}

}  // namespace lexfilter
