#include "lexfilter/order.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "parallel.hpp"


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

namespace {

// Circumcentre of the k points p[idx[0..k)] in their affine hull into
// center; returns r^2, or +inf when flat (_order._circumsphere).
double circumsphere(const double* p, const Index* idx, int k, double* center) {
  constexpr int kDim = 3;
  const int m = k - 1;
  double G[3][3], rhs[3], q[3][kDim], y[3] = {0.0, 0.0, 0.0};
  const double* p0 = p + 3 * std::size_t(idx[0]);
  for (int i = 0; i < m; ++i)
    for (int d = 0; d < kDim; ++d) q[i][d] = p[3 * std::size_t(idx[i + 1]) + d] - p0[d];
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) {
      double s = 0.0;
      for (int d = 0; d < kDim; ++d) s += q[i][d] * q[j][d];
      G[i][j] = s;
    }
    rhs[i] = 0.5 * G[i][i];
  }
  // Gaussian elimination with partial pivoting; a tiny pivot means flat
  double scale = 0.0;
  for (int i = 0; i < m; ++i) scale = std::max(scale, G[i][i]);
  for (int col = 0; col < m; ++col) {
    int piv = col;
    for (int r = col + 1; r < m; ++r)
      if (std::abs(G[r][col]) > std::abs(G[piv][col])) piv = r;
    if (std::abs(G[piv][col]) <= 1e-14 * scale) return std::numeric_limits<double>::infinity();
    if (piv != col) {
      for (int c = 0; c < m; ++c) std::swap(G[col][c], G[piv][c]);
      std::swap(rhs[col], rhs[piv]);
    }
    for (int r = col + 1; r < m; ++r) {
      const double f = G[r][col] / G[col][col];
      for (int c = col; c < m; ++c) G[r][c] -= f * G[col][c];
      rhs[r] -= f * rhs[col];
    }
  }
  for (int i = m - 1; i >= 0; --i) {
    double s = rhs[i];
    for (int c = i + 1; c < m; ++c) s -= G[i][c] * y[c];
    y[i] = s / G[i][i];
  }
  double r2 = 0.0;
  for (int d = 0; d < kDim; ++d) {
    double off = 0.0;
    for (int i = 0; i < m; ++i) off += y[i] * q[i][d];
    center[d] = p0[d] + off;
    r2 += off * off;
  }
  return r2;
}

}  // namespace

void tetrahedron_radii(const double* points, const Index* tetrahedra, std::size_t m, double* r_b,
                       double* r_c) {
  double center[3];
  for (std::size_t t = 0; t < m; ++t) {
    Index idx[4];
    std::copy(tetrahedra + 4 * t, tetrahedra + 4 * t + 4, idx);
    std::sort(idx, idx + 4);
    r_c[t] = std::sqrt(circumsphere(points, idx, 4, center));
    // smallest enclosing ball: the smallest candidate ball (on a subset of
    // 2, 3 or 4 vertices) that contains all four vertices
    double best = std::numeric_limits<double>::infinity();
    for (int mask = 3; mask < 16; ++mask) {
      Index sub[4];
      int k = 0;
      for (int v = 0; v < 4; ++v)
        if (mask >> v & 1) sub[k++] = idx[v];
      if (k < 2) continue;
      const double s2 = circumsphere(points, sub, k, center);
      if (!(s2 < best)) continue;
      bool ok = true;
      for (int v = 0; v < 4 && ok; ++v) {
        double d2 = 0.0;
        for (int d = 0; d < 3; ++d) {
          const double e = points[3 * std::size_t(idx[v]) + d] - center[d];
          d2 += e * e;
        }
        if (d2 > s2 * (1.0 + 1e-12)) ok = false;
      }
      if (ok) best = s2;
    }
    r_b[t] = std::sqrt(best);
  }
}

namespace {

// LSD radix sort of (key, row) pairs by key, 11 bits a pass; a pass whose
// digit is the same for every key is skipped. Stable: equal keys keep
// their row order.
void radix_sort(std::vector<std::uint64_t>& key, std::vector<Index>& row) {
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

}  // namespace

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
  radix_sort(key, order);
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
