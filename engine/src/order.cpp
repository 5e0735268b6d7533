#include "lexfilter/order.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <string>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define LEXFILTER_AVX_KERNEL 1
#include <immintrin.h>
#endif

#include "lexfilter/errors.hpp"
#include "lexfilter/large_array.hpp"

#include "bits.hpp"
#include "parallel.hpp"
#include "radix_sort.hpp"


namespace lexfilter {

namespace {

inline void sort3(Index& a, Index& b, Index& c) {
  if (a > b) std::swap(a, b);
  if (b > c) std::swap(b, c);
  if (a > b) std::swap(a, b);
}

// |x - y|^2, summed in coordinate order as _order._sqdist (started from the
// first term rather than 0.0: the same bits, as 0.0 + s == s for s >= +0).
// Symmetric bit for bit: x - y is exactly -(y - x).
inline double sqdist(const double* x, const double* y) {
  const double d0 = x[0] - y[0], d1 = x[1] - y[1], d2 = x[2] - y[2];
  double s = d0 * d0;
  s += d1 * d1;
  s += d2 * d2;
  return s;
}

// (b - a).(c - a), summed in coordinate order from the first term (its sign
// may differ from a sum started at 0.0 only when it is zero; only its square
// is used)
inline double dot_from(const double* a, const double* b, const double* c) {
  double uv = (b[0] - a[0]) * (c[0] - a[0]);
  uv += (b[1] - a[1]) * (c[1] - a[1]);
  uv += (b[2] - a[2]) * (c[2] - a[2]);
  return uv;
}

// _order._triangle_radii_kernel, expression for expression: R_B and R_C of
// the triangle a, b, c (in their sorted order) from its squared edges and
// uv = (b - a).(c - a)
inline void radii_of(double eab, double eac, double ebc, double uv, double& r_b, double& r_c) {
  // |u x v|^2 = |u|^2 |v|^2 - (u.v)^2, with u = b - a, v = c - a
  const double cross2 = eab * eac - uv * uv;
  const double longest = std::max(std::max(eab, eac), ebc);
  const double rc = cross2 > 0.0 ? std::sqrt(eab * eac * ebc / cross2) * 0.5
                                 : std::numeric_limits<double>::infinity();
  // right or obtuse (or flat): ball on the longest edge
  r_b = (2.0 * longest >= eab + eac + ebc || !std::isfinite(rc)) ? std::sqrt(longest) * 0.5 : rc;
  r_c = rc;
}

// Asks for the points (and numbers) of tetrahedron i's vertices ahead of
// their use: the passes read the tetrahedra in order, their points nearby.
constexpr std::size_t kAheadTets = 16;  // tetrahedra ahead
inline void prefetch_tet(const double* points, const Index* tets, const Index* ids,
                         std::size_t i) {
  for (int k = 0; k < 4; ++k) {
    const Index v = tets[4 * i + k];
    __builtin_prefetch(points + 3 * std::size_t(v));
    if (ids) __builtin_prefetch(ids + v);
  }
}

// the same on the vertices a, b, c of the points p, already in their sorted order
inline void sorted_radii(const double* p, Index a, Index b, Index c, double& r_b, double& r_c) {
  const double* pa = p + 3 * std::size_t(a);
  const double* pb = p + 3 * std::size_t(b);
  const double* pc = p + 3 * std::size_t(c);
  radii_of(sqdist(pa, pb), sqdist(pa, pc), sqdist(pb, pc), dot_from(pa, pb, pc), r_b, r_c);
}

inline void radii(const double* p, Index a, Index b, Index c, double& r_b, double& r_c) {
  sort3(a, b, c);
  sorted_radii(p, a, b, c, r_b, r_c);
}

// sorts the vertices a, b, c by their numbers ids[.] (the vertices
// themselves when ids is null): the order the arithmetic and the tie rule use
inline void sort3_by(const Index* ids, Index& a, Index& b, Index& c) {
  if (!ids) return sort3(a, b, c);
  // without branches: the comparisons are unpredictable (selects, not jumps)
  Index ia = ids[a], ib = ids[b], ic = ids[c];
  auto order = [](Index& x, Index& y, Index& ix, Index& iy) {
    const bool swap = ix > iy;
    const Index x2 = swap ? y : x, y2 = swap ? x : y, ix2 = swap ? iy : ix, iy2 = swap ? ix : iy;
    x = x2;
    y = y2;
    ix = ix2;
    iy = iy2;
  };
  order(a, b, ia, ib);
  order(b, c, ib, ic);
  order(a, b, ia, ib);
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

namespace {

// One triangle while the order is built, 16 bytes: R_B's IEEE bits (R_B >= 0:
// they order as the values do) and, in `rest`, the top 32 bits of R_C's
// complemented (they order as R_C descending) above the face code.
struct OrderEntry {
  std::uint64_t rb;
  std::uint64_t rest;
};

inline OrderEntry make_entry(double rb, double rc, FaceCode code) {
  OrderEntry e;
  std::memcpy(&e.rb, &rb, sizeof rb);
  std::uint64_t rc_bits;  // R_C >= 0 (+inf when flat): its bits order as the values do
  std::memcpy(&rc_bits, &rc, sizeof rc);
  e.rest = (~rc_bits & 0xFFFFFFFF00000000u) | code;
  return e;
}

inline OrderEntry order_entry(const double* p, const Index* tets, const Index* ids, FaceCode code) {
  Index v[3];
  face_vertices(tets, code, v);
  sort3_by(ids, v[0], v[1], v[2]);
  double rb, rc;
  sorted_radii(p, v[0], v[1], v[2], rb, rc);
  return make_entry(rb, rc, code);
}

// s: the positions 0..3 of tetrahedron `tet`'s vertices by increasing number
// (ids[.], the vertices themselves when ids is null): a sorting network,
// with selects (the comparisons are unpredictable)
inline void positions_by_number(const Index* tet, const Index* ids, int s[4]) {
  Index id[4];
  for (int j = 0; j < 4; ++j) {
    id[j] = ids ? ids[tet[j]] : tet[j];
    s[j] = j;
  }
  auto order = [&](int x, int y) {
    const bool swap = id[s[x]] > id[s[y]];
    const int sx = swap ? s[y] : s[x], sy = swap ? s[x] : s[y];
    s[x] = sx;
    s[y] = sy;
  };
  order(0, 1);
  order(2, 3);
  order(0, 2);
  order(1, 3);
  order(1, 2);
}

// R_B and R_C of the faces of tetrahedron `tet` listed in `listed` (bit k:
// the face opposite vertex k) into rb[k], rc[k]. The same values bit for
// bit as sorted_radii on each face, the shared work done once: the four
// vertices sorted by their numbers (a face's sorted triple is that order
// without its opposite vertex), the six squared edges.
inline void tet_face_radii(const double* points, const Index* tet, const Index* ids,
                           unsigned listed, double* rb, double* rc) {
  double P[4][3];
  for (int j = 0; j < 4; ++j) std::copy_n(points + 3 * std::size_t(tet[j]), 3, P[j]);
  int s[4];
  positions_by_number(tet, ids, s);
  double E[4][4];
  for (int x = 0; x < 4; ++x)
    for (int y = x + 1; y < 4; ++y) E[x][y] = E[y][x] = sqdist(P[x], P[y]);
  for (int k = 0; k < 4; ++k) {
    if (!(listed >> k & 1)) continue;
    // s without k
    const int at = s[0] == k ? 0 : s[1] == k ? 1 : s[2] == k ? 2 : 3;
    const int a = s[at == 0 ? 1 : 0], b = s[at <= 1 ? 2 : 1], c = s[at <= 2 ? 3 : 2];
    radii_of(E[a][b], E[a][c], E[b][c], dot_from(P[a], P[b], P[c]), rb[k], rc[k]);
  }
}

// order_entry of the faces of tetrahedron i listed in `listed` into out;
// returns how many.
inline int tet_entries(const double* points, const Index* tet, const Index* ids, unsigned listed,
                       FaceCode code0, OrderEntry* out) {
  double rb[4], rc[4];
  tet_face_radii(points, tet, ids, listed, rb, rc);
  int n = 0;
  for (int k = 0; k < 4; ++k)
    if (listed >> k & 1) out[n++] = make_entry(rb[k], rc[k], code0 + FaceCode(k));
  return n;
}

#ifdef LEXFILTER_AVX_KERNEL
// sqdist and dot_from (above) in the four lanes, operation for operation
// (lambdas would not take the function's target: helpers of their own)
__attribute__((target("avx"))) inline __m256d sqdist_avx(const __m256d* x, const __m256d* y) {
  const __m256d d0 = _mm256_sub_pd(x[0], y[0]), d1 = _mm256_sub_pd(x[1], y[1]),
                d2 = _mm256_sub_pd(x[2], y[2]);
  __m256d s = _mm256_mul_pd(d0, d0);
  s = _mm256_add_pd(s, _mm256_mul_pd(d1, d1));
  return _mm256_add_pd(s, _mm256_mul_pd(d2, d2));
}

__attribute__((target("avx"))) inline __m256d dot_from_avx(const __m256d* a, const __m256d* b,
                                                           const __m256d* c) {
  __m256d uv = _mm256_mul_pd(_mm256_sub_pd(b[0], a[0]), _mm256_sub_pd(c[0], a[0]));
  uv = _mm256_add_pd(uv, _mm256_mul_pd(_mm256_sub_pd(b[1], a[1]), _mm256_sub_pd(c[1], a[1])));
  return _mm256_add_pd(uv, _mm256_mul_pd(_mm256_sub_pd(b[2], a[2]), _mm256_sub_pd(c[2], a[2])));
}

// mask ? b : a in each lane, by bits. GCC 12 folds _mm256_blendv_pd into a
// generic vector select, which in a function that only its target attribute
// makes AVX it expands lane by lane, with a branch on each lane's sign (46
// of them in this kernel, unpredictable). Bitwise, the same bits.
__attribute__((target("avx"))) inline __m256d select_avx(__m256d mask, __m256d b, __m256d a) {
  return _mm256_or_pd(_mm256_and_pd(mask, b), _mm256_andnot_pd(mask, a));
}

// positions_by_number of four tetrahedra q[0..3] at once, one in each lane
// of the network's comparisons (written out: whether GCC vectorised the
// scalar network across four calls, or branched, depended on the caller)
__attribute__((target("avx"), always_inline)) inline void compare_exchange_x4(
    __m128i& id_x, __m128i& id_y, __m128i& at_x, __m128i& at_y) {
  const __m128i swap = _mm_cmpgt_epi32(id_x, id_y);
  const __m128i lo = _mm_min_epi32(id_x, id_y), hi = _mm_max_epi32(id_x, id_y);
  const __m128i ax = _mm_or_si128(_mm_and_si128(swap, at_y), _mm_andnot_si128(swap, at_x));
  const __m128i ay = _mm_or_si128(_mm_and_si128(swap, at_x), _mm_andnot_si128(swap, at_y));
  id_x = lo;
  id_y = hi;
  at_x = ax;
  at_y = ay;
}

__attribute__((target("avx"), always_inline)) inline void positions_by_number_x4(
    const Index* const q[4], const Index* ids, int pos[4][4]) {
  __m128i id[4], at[4];
  for (int j = 0; j < 4; ++j) {
    id[j] = ids ? _mm_setr_epi32(ids[q[0][j]], ids[q[1][j]], ids[q[2][j]], ids[q[3][j]])
                : _mm_setr_epi32(q[0][j], q[1][j], q[2][j], q[3][j]);
    at[j] = _mm_set1_epi32(j);
  }
  compare_exchange_x4(id[0], id[1], at[0], at[1]);
  compare_exchange_x4(id[2], id[3], at[2], at[3]);
  compare_exchange_x4(id[0], id[2], at[0], at[2]);
  compare_exchange_x4(id[1], id[3], at[1], at[3]);
  compare_exchange_x4(id[1], id[2], at[1], at[2]);
  alignas(16) std::int32_t a[4][4];
  for (int j = 0; j < 4; ++j) _mm_store_si128(reinterpret_cast<__m128i*>(a[j]), at[j]);
  for (int l = 0; l < 4; ++l)
    for (int j = 0; j < 4; ++j) pos[l][j] = a[j][l];
}

// tet_face_radii on four tetrahedra q[0..3], one in each lane, every face:
// rb[j], rc[j] of lane l for the face without the j-th vertex by number of
// q[l], which is at place pos[l][j] of q[l]. The operations of
// tet_face_radii and radii_of in the same order (IEEE add, mul, div and
// sqrt round the same in a lane; no FMA), so the same bits, without the
// scalar code's unpredictable branches (obtuse or not).
__attribute__((target("avx"), always_inline)) inline void face_radii_avx(const double* points,
                                                          const Index* const q[4],
                                                          const Index* ids, int pos[4][4],
                                                          __m256d rb[4], __m256d rc[4]) {
  const __m256d half = _mm256_set1_pd(0.5), two = _mm256_set1_pd(2.0),
                zero = _mm256_setzero_pd(),
                inf = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  const __m256i xyz = _mm256_set_epi64x(0, -1, -1, -1);  // the first three of four doubles
  positions_by_number_x4(q, ids, pos);
  // P[j][m]: coordinate m of the j-th vertex by number, lane l for q[l]:
  // each point's (x, y, z) in one masked load (nothing read past z), the
  // four lanes' transposed in registers (a copy through an array, scalar
  // stores read back as vectors, took 0.68 s against 0.58 s on one thread
  // for heaviest_faces on the 1M sphere's 6.2M tetrahedra)
  __m256d P[4][3];
  for (int j = 0; j < 4; ++j) {
    __m256d r[4];
    for (int l = 0; l < 4; ++l)
      r[l] = _mm256_maskload_pd(points + 3 * std::size_t(q[l][pos[l][j]]), xyz);
    const __m256d t0 = _mm256_unpacklo_pd(r[0], r[1]);  // x0 x1 z0 z1
    const __m256d t1 = _mm256_unpackhi_pd(r[0], r[1]);  // y0 y1 -  -
    const __m256d t2 = _mm256_unpacklo_pd(r[2], r[3]);  // x2 x3 z2 z3
    const __m256d t3 = _mm256_unpackhi_pd(r[2], r[3]);  // y2 y3 -  -
    P[j][0] = _mm256_permute2f128_pd(t0, t2, 0x20);
    P[j][1] = _mm256_permute2f128_pd(t1, t3, 0x20);
    P[j][2] = _mm256_permute2f128_pd(t0, t2, 0x31);
  }
  __m256d E[4][4];
  for (int x = 0; x < 4; ++x)
    for (int y = x + 1; y < 4; ++y) E[x][y] = sqdist_avx(P[x], P[y]);
  // face j: without the j-th vertex, the others (a, b, c) in their order
  static constexpr int kFace[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
  for (int j = 0; j < 4; ++j) {
    const int a = kFace[j][0], b = kFace[j][1], c = kFace[j][2];
    const __m256d eab = E[a][b], eac = E[a][c], ebc = E[b][c];
    const __m256d uv = dot_from_avx(P[a], P[b], P[c]);
    const __m256d m = _mm256_mul_pd(eab, eac);
    const __m256d cross2 = _mm256_sub_pd(m, _mm256_mul_pd(uv, uv));
    const __m256d longest = _mm256_max_pd(_mm256_max_pd(eab, eac), ebc);
    const __m256d circum =
        _mm256_mul_pd(_mm256_sqrt_pd(_mm256_div_pd(_mm256_mul_pd(m, ebc), cross2)), half);
    rc[j] = select_avx(_mm256_cmp_pd(cross2, zero, _CMP_GT_OQ), circum, inf);
    const __m256d on_edge = _mm256_or_pd(
        _mm256_cmp_pd(_mm256_mul_pd(two, longest), _mm256_add_pd(_mm256_add_pd(eab, eac), ebc),
                      _CMP_GE_OQ),
        _mm256_cmp_pd(rc[j], inf, _CMP_NLT_UQ));  // !isfinite(rc), rc >= 0
    rb[j] = select_avx(on_edge, _mm256_mul_pd(_mm256_sqrt_pd(longest), half), rc[j]);
  }
}

// tet_entries of the tetrahedra listed in kept[first, last) ((i << 4) |
// mask, as order_faces' count keeps them), four at a time by face_radii_avx,
// into out (each tetrahedron's faces in increasing k, as tet_entries), as
// far as whole groups of four go; returns how many entries, and in *done
// where it stopped. The points of kept[j + kAheadTets] are asked for ahead
// while j < size.
__attribute__((target("avx"))) std::size_t listed_entries_avx(
    const double* points, const Index* tets, const Index* ids, const std::uint64_t* kept,
    std::size_t first, std::size_t last, std::size_t size, OrderEntry* out, std::size_t* done) {
  std::size_t n = 0, j = first;
  for (; j + 4 <= last; j += 4) {
    for (std::size_t l = 0; l < 4; ++l)
      if (j + l + kAheadTets < size)
        prefetch_tet(points, tets, ids, std::size_t(kept[j + l + kAheadTets] >> 4));
    const Index* q[4];
    for (std::size_t l = 0; l < 4; ++l) q[l] = tets + 4 * (kept[j + l] >> 4);
    int pos[4][4];
    __m256d rb[4], rc[4];
    face_radii_avx(points, q, ids, pos, rb, rc);
    alignas(32) double RB[4][4], RC[4][4];
    for (int f = 0; f < 4; ++f) {
      _mm256_store_pd(RB[f], rb[f]);
      _mm256_store_pd(RC[f], rc[f]);
    }
    for (std::size_t l = 0; l < 4; ++l) {
      const std::uint64_t x = kept[j + l];
      int face_at[4];  // the face opposite place k: the one without vertex pos^-1[k]
      for (int f = 0; f < 4; ++f) face_at[pos[l][f]] = f;
      const FaceCode code0 = FaceCode(4 * (x >> 4));
      for (int k = 0; k < 4; ++k)
        if (x >> k & 1)
          out[n++] = make_entry(RB[face_at[k]][l], RC[face_at[k]][l], code0 + FaceCode(k));
    }
  }
  *done = j;
  return n;
}
#endif

inline bool has_avx() {
#ifdef LEXFILTER_AVX_KERNEL
  static const bool avx = __builtin_cpu_supports("avx");
  return avx;
#else
  return false;
#endif
}

// listed_entries_avx where the processor has AVX, the rest tet_entries one by one
std::size_t listed_entries(const double* points, const Index* tets, const Index* ids,
                           const std::uint64_t* kept, std::size_t first, std::size_t last,
                           std::size_t size, OrderEntry* out) {
  std::size_t n = 0;
#ifdef LEXFILTER_AVX_KERNEL
  if (has_avx()) n = listed_entries_avx(points, tets, ids, kept, first, last, size, out, &first);
#endif
  for (std::size_t j = first; j < last; ++j) {
    if (j + kAheadTets < size)
      prefetch_tet(points, tets, ids, std::size_t(kept[j + kAheadTets] >> 4));
    const std::size_t i = std::size_t(kept[j] >> 4);
    n += tet_entries(points, tets + 4 * i, ids, unsigned(kept[j] & 15), FaceCode(4 * i), out + n);
  }
  return n;
}

// R_B ascending, then R_C descending as far as its top 32 bits tell, then the
// code: the §1 order except inside a run of equal R_B and equal top bits of
// R_C, which refine_ties puts in the exact order.
inline bool entry_before(const OrderEntry& x, const OrderEntry& y) {
  return x.rb != y.rb ? x.rb < y.rb : x.rest < y.rest;
}

inline bool coarse_tie(const OrderEntry& x, const OrderEntry& y) {
  return x.rb == y.rb && (x.rest >> 32) == (y.rest >> 32);
}

// What the exact §1 comparison reads of a triangle, recomputed from its points.
struct TieEntry {
  double r_c;
  Index a, b, c;  // sorted vertex triple (in the tie numbering)
  FaceCode code;
  std::uint64_t word;  // its place in the bucket's order (sort_bucket)
};

inline bool tie_before(const TieEntry& x, const TieEntry& y) {
  if (x.r_c != y.r_c) return x.r_c > y.r_c;
  if (x.a != y.a) return x.a < y.a;
  if (x.b != y.b) return x.b < y.b;
  if (x.c != y.c) return x.c < y.c;
  return x.code < y.code;  // codes ascend as dual_graph's rows
}

// Puts the order w[0, k) of the entries e (sorted by entry_before) in the
// exact §1 order: each run of equal R_B whose R_C share their top 32 bits
// (exact ties of both radii, as on a grid, or R_C closer than about 1e-6
// relative) is sorted again on R_C recomputed in full and the sorted
// triple. Rare on scanned clouds.
void refine_ties(const OrderEntry* e, std::uint64_t* w, std::size_t k, const double* points,
                 const Index* tets, const Index* ids, std::vector<TieEntry>& tie) {
  auto at = [&](std::size_t j) -> const OrderEntry& { return e[std::uint32_t(w[j])]; };
  for (std::size_t lo = 0; lo < k;) {
    std::size_t hi = lo + 1;
    while (hi < k && coarse_tie(at(lo), at(hi))) ++hi;
    if (hi - lo > 1) {
      tie.resize(hi - lo);
      for (std::size_t i = lo; i < hi; ++i) {
        TieEntry& x = tie[i - lo];
        x.code = FaceCode(at(i).rest);
        x.word = w[i];
        Index v[3];
        face_vertices(tets, x.code, v);
        sort3_by(ids, v[0], v[1], v[2]);
        double rb;
        sorted_radii(points, v[0], v[1], v[2], rb, x.r_c);
        x.a = ids ? ids[v[0]] : v[0];
        x.b = ids ? ids[v[1]] : v[1];
        x.c = ids ? ids[v[2]] : v[2];
      }
      std::sort(tie.begin(), tie.end(), tie_before);
      for (std::size_t i = lo; i < hi; ++i) w[i] = tie[i - lo].word;
    }
    lo = hi;
  }
}

// The entries are spread over buckets as they are computed, by a 32-bit key
// monotone in R_B (not one-to-one) and a table from its top 16 bits to the
// bucket, made from a sample so that buckets hold about kBucketSize entries
// each. A bucket is a list of blocks of kBlock entries, one list per chunk
// of tetrahedra (chunks run in parallel and take blocks from one pool).
// Each bucket is then gathered into a buffer that stays in cache,
// radix-sorted on the key, and its runs of equal keys sorted by
// entry_before. The result is a total order on the entries: it does not
// depend on which chunk or thread wrote what where.
constexpr std::size_t kBucketSize = 4096;
constexpr std::size_t kMaxBuckets = 8192;
constexpr std::uint32_t kBlock = 128;  // entries a block (2 KiB)
constexpr std::uint32_t kNoBlock = ~std::uint32_t(0);

struct Bucketing {
  // the key: R_B's bits minus the smallest of the sample, shifted so that the
  // sample's spread fits 32 bits, values beyond the sample clamped to the ends
  std::uint64_t lo = 0, top = 0;
  int shift = 0;
  std::vector<std::uint16_t> of_top;  // the bucket of each value of the key's top 16 bits
  std::size_t n_buckets = 1;

  // from the R_B bits of a sample, for m entries in all
  Bucketing(const std::vector<std::uint64_t>& sample, std::size_t m) : of_top(65536, 0) {
    if (sample.empty()) return;
    const auto [smallest, largest] = std::minmax_element(sample.begin(), sample.end());
    lo = *smallest;
    while (((*largest - lo) >> shift) > 0xFFFFFFFFu) ++shift;
    top = (*largest - lo) >> shift;
    n_buckets = std::min(kMaxBuckets, std::max<std::size_t>(1, m / kBucketSize));
    // bucket = the share of the sample below, so every bucket gets about
    // m / n_buckets entries (monotone in the key)
    std::vector<std::size_t> below(65537, 0);
    for (const std::uint64_t bits : sample) ++below[(key(bits) >> 16) + 1];
    for (std::size_t v = 0; v < 65536; ++v) {
      below[v + 1] += below[v];
      of_top[v] = std::uint16_t(std::min(n_buckets - 1, below[v] * n_buckets / sample.size()));
    }
  }
  std::uint32_t key(std::uint64_t bits) const {
    return std::uint32_t(bits <= lo ? 0 : std::min((bits - lo) >> shift, top));
  }
  std::size_t bucket(std::uint64_t bits) const { return of_top[key(bits) >> 16]; }
};

struct BlockPool {
  LargeArray<OrderEntry> entries;  // block j: [j kBlock, (j + 1) kBlock)
  LargeArray<std::uint32_t> next;  // the block of the same list filled before j
  std::atomic<std::uint32_t> used{0};
  explicit BlockPool(std::size_t blocks) : entries(blocks * kBlock), next(blocks) {}
};

// One chunk's lists: per bucket the block being filled (the head) and the
// count. Entries are staged by cache lines of 4 (64 bytes a bucket, in
// cache) and a full line goes to its block by non-temporal stores: the
// thousands of places written at once would otherwise each cost a read of
// the line first.
struct ChunkLists {
  struct alignas(64) Line {
    OrderEntry e[4];
  };
  std::vector<std::uint32_t> head, count;
  std::vector<Line> staged;
  explicit ChunkLists(std::size_t n_buckets)
      : head(n_buckets, kNoBlock), count(n_buckets, 0), staged(n_buckets) {}

  void push(BlockPool& pool, std::size_t b, const OrderEntry& e) {
    const std::uint32_t n = count[b]++;
    if (n % kBlock == 0) {
      const std::uint32_t j = pool.used.fetch_add(1, std::memory_order_relaxed);
      pool.next[j] = head[b];
      head[b] = j;
    }
    Line& line = staged[b];
    line.e[n & 3] = e;
    if ((n & 3) != 3) return;
    OrderEntry* to = pool.entries.data() + std::size_t(head[b]) * kBlock + (n % kBlock - 3);
#if defined(__SSE2__)
    const __m128i* from = reinterpret_cast<const __m128i*>(line.e);
    for (int q = 0; q < 4; ++q)
      _mm_stream_si128(reinterpret_cast<__m128i*>(to) + q, _mm_load_si128(from + q));
#else
    std::copy(line.e, line.e + 4, to);
#endif
  }
  // the partly filled lines to their blocks; then the lists are complete
  // for any thread
  void finish(BlockPool& pool) {
    for (std::size_t b = 0; b < count.size(); ++b) {
      const std::uint32_t r = count[b] & 3;
      if (r)
        std::copy(staged[b].e, staged[b].e + r,
                  pool.entries.data() + std::size_t(head[b]) * kBlock + (count[b] - r) % kBlock);
    }
#if defined(__SSE2__)
    _mm_sfence();
#endif
    std::vector<Line>().swap(staged);
  }
};

// Bucket b (k entries over the chunks' lists) into e[0, k) and its order
// into w[0, k): words (key << 32 | position in e), sorted so that e[w[j] &
// 0xFFFFFFFF] is the j-th smallest in the exact §1 order; scratch: k words.
void sort_bucket(const BlockPool& pool, const std::vector<ChunkLists>& lists, std::size_t b,
                 std::size_t k, const Bucketing& bk, OrderEntry* e, std::uint64_t*& w,
                 std::uint64_t*& scratch) {
  std::uint32_t kmin = ~std::uint32_t(0), kmax = 0;
  std::size_t at = 0;
  for (const ChunkLists& c : lists) {
    std::uint32_t left = c.count[b];
    for (std::uint32_t j = c.head[b]; left > 0; j = pool.next[j]) {
      const std::uint32_t in_block = left % kBlock ? left % kBlock : kBlock;
      const OrderEntry* src = pool.entries.data() + std::size_t(j) * kBlock;
      for (std::uint32_t i = 0; i < in_block; ++i, ++at) {
        e[at] = src[i];
        const std::uint32_t v = bk.key(src[i].rb);
        kmin = std::min(kmin, v);
        kmax = std::max(kmax, v);
        w[at] = std::uint64_t(v) << 32 | at;
      }
      left -= in_block;
    }
  }
  auto before = [e](std::uint64_t x, std::uint64_t y) {
    return entry_before(e[std::uint32_t(x)], e[std::uint32_t(y)]);
  };
  if (k < 256 || kmin == kmax) {
    std::sort(w, w + k, before);
    return;
  }
  // LSD on key - kmin, in passes of at most 11 bits
  int width = 0;
  while (width < 32 && ((kmax - kmin) >> width) != 0) ++width;
  const int passes = (width + 10) / 11, bits = (width + passes - 1) / passes;
  const std::uint64_t mask = (std::uint64_t(1) << bits) - 1, base = std::uint64_t(kmin) << 32;
  std::size_t count[2048];
  for (int p = 0; p < passes; ++p) {
    const int s = 32 + p * bits;
    std::fill(count, count + mask + 1, 0);
    for (std::size_t i = 0; i < k; ++i) ++count[((w[i] - base) >> s) & mask];
    std::size_t sum = 0;
    for (std::size_t d = 0; d <= mask; ++d) sum += std::exchange(count[d], sum);
    for (std::size_t i = 0; i < k; ++i) scratch[count[((w[i] - base) >> s) & mask]++] = w[i];
    std::swap(w, scratch);
  }
  // runs of equal keys: R_B equal, or too close for the key
  for (std::size_t lo = 0; lo < k;) {
    const std::uint64_t v = w[lo] >> 32;
    std::size_t hi = lo + 1;
    while (hi < k && (w[hi] >> 32) == v) ++hi;
    if (hi - lo == 2) {
      if (before(w[lo + 1], w[lo])) std::swap(w[lo], w[lo + 1]);
    } else if (hi - lo > 2) {
      std::sort(w + lo, w + hi, before);
    }
    lo = hi;
  }
}

}  // namespace

namespace {

// face_order, or with `given` (face_order_of_listed) the faces it lists
// instead of those that nbrs and part select
std::vector<FaceCode> order_faces(const double* points, const Index* tets, const Index* nbrs,
                                  std::size_t t, int threads, const Index* ids,
                                  const std::int32_t* part, const ListedFaces* given) {
  if (t >= kMaxFaceCodeTets)
    throw InvalidInputError("the triangulation has " + std::to_string(t) +
                            " tetrahedra; the closed pipeline supports at most 2**30 - 1");
  auto listed = [nbrs, part, t](std::size_t i, int k) {
    const Index j = nbrs[4 * i + k];
    if (j >= 0 && std::size_t(j) < i) return false;
    return !part || part[i] != part[j < 0 ? t : std::size_t(j)];
  };
  // the radii pass's chunks of tetrahedra, 2 a thread. More balance better
  // on a busy machine, but every chunk leaves a partly filled block per
  // bucket, memory touched for the first time: at 1M on 2 cores 8 a thread
  // gained standalone (warm memory) and not in the pipeline. Given lists
  // are the chunks.
  const std::size_t chunks =
      given ? given->size()
            : threads > 1 && t > (std::size_t(1) << 16) ? 2 * std::size_t(threads) : 1;
  auto chunk_begin = [&](std::size_t c) { return c * t / chunks; };
  // with parts, most tetrahedra have no face to order: the count also keeps
  // those that have, (i << 4) | their mask, for the passes below (given:
  // the caller's lists are those)
  const bool listing = part || given;
  ListedFaces own(part && !given ? chunks : 0);
  const ListedFaces& with_faces = given ? *given : own;
  std::vector<std::size_t> listed_in(chunks, 0);  // counted on the threads too
  detail::for_each_index(threads, chunks, [&](std::size_t c) {
    std::size_t k = 0;
    if (given) {
      for (const std::uint64_t x : (*given)[c]) k += detail::popcount64(x & 15);
    } else {
      for (std::size_t i = chunk_begin(c); i < chunk_begin(c + 1); ++i) {
        unsigned mask = 0;
        for (int j = 0; j < 4; ++j) mask |= unsigned(listed(i, j)) << j;
        k += detail::popcount64(mask);
        if (part && mask) own[c].push_back(std::uint64_t(i) << 4 | mask);
      }
    }
    listed_in[c] = k;
  }, 1);
  // < 4 t < 2**32: the codes fit 32 bits
  const std::size_t m = std::accumulate(listed_in.begin(), listed_in.end(), std::size_t{0});
  if (m == 0) return {};
  // The buckets from the R_B of every 64th tetrahedron's faces (tetrahedron
  // 0 lists all its faces; with parts, of those kept): an R_B beyond their
  // range gets the key of its end, which keeps the key monotone; the few
  // such triangles only make runs of equal keys longer, and runs are sorted
  // exactly. So the entries are bucketed in the one pass that computes them.
  constexpr std::size_t kSampleStep = 64;
  std::vector<std::uint64_t> sample;
  auto sample_faces = [&](std::size_t i, unsigned mask) {
    for (int k = 0; k < 4; ++k)
      if (mask >> k & 1) sample.push_back(order_entry(points, tets, ids, FaceCode(4 * i + k)).rb);
  };
  if (listing) {
    for (const auto& list : with_faces)
      for (std::size_t e = 0; e < list.size(); e += kSampleStep) sample_faces(list[e] >> 4, list[e] & 15);
  } else {
    for (std::size_t i = 0; i < t; i += kSampleStep) {
      unsigned mask = 0;
      for (int k = 0; k < 4; ++k) mask |= unsigned(listed(i, k)) << k;
      sample_faces(i, mask);
    }
  }
  const Bucketing bk(sample, m);
  std::vector<std::uint64_t>().swap(sample);
  const std::size_t nb = bk.n_buckets;

  // the radii pass, tetrahedra in chunks
  BlockPool pool((m + kBlock - 1) / kBlock + chunks * nb);
  std::vector<ChunkLists> lists(chunks, ChunkLists(nb));
  // (computed a batch of tetrahedra at a time, then pushed: the arithmetic
  // and the pushes' memory accesses overlap better apart)
  constexpr std::size_t kBatch = 32;      // tetrahedra
  detail::for_each_index(threads, chunks, [&](std::size_t c) {
    ChunkLists& mine = lists[c];
    OrderEntry batch[4 * kBatch];
    std::size_t n = 0;
    auto flush = [&] {
      for (std::size_t j = 0; j < n; ++j) mine.push(pool, bk.bucket(batch[j].rb), batch[j]);
      n = 0;
    };
    if (listing) {  // the tetrahedra kept by the count (or given)
      const std::vector<std::uint64_t>& kept = with_faces[c];
      for (std::size_t j0 = 0; j0 < kept.size(); j0 += kBatch) {
        n = listed_entries(points, tets, ids, kept.data(), j0, std::min(kept.size(), j0 + kBatch),
                           kept.size(), batch);
        flush();
      }
    } else {
      const std::size_t end = chunk_begin(c + 1);
      std::uint64_t kept[kBatch];
      for (std::size_t i0 = chunk_begin(c); i0 < end; i0 += kBatch) {
        std::size_t with = 0;
        for (std::size_t i = i0; i < std::min(end, i0 + kBatch); ++i) {
          if (i + kAheadTets < t) prefetch_tet(points, tets, ids, i + kAheadTets);
          unsigned mask = 0;
          for (int k = 0; k < 4; ++k) mask |= unsigned(listed(i, k)) << k;
          if (mask) kept[with++] = std::uint64_t(i) << 4 | mask;
        }
        n = listed_entries(points, tets, ids, kept, 0, with, 0, batch);
        flush();
      }
    }
    mine.finish(pool);
  }, 1);
  ListedFaces().swap(own);

  // buckets in groups of about equal size (scratch for each), each bucket
  // sorted, its codes written in their place
  std::vector<std::size_t> first(nb + 1, 0);
  for (std::size_t b = 0; b < nb; ++b) {
    std::size_t k = 0;
    for (const ChunkLists& c : lists) k += c.count[b];
    first[b + 1] = first[b] + k;
  }
  std::vector<FaceCode> codes(m);
  const std::size_t groups = threads > 1 ? 8 * std::size_t(threads) : 1;
  std::vector<std::size_t> group_start(groups + 1, nb);
  for (std::size_t g = 0, b = 0; g < groups; ++g) {
    while (b < nb && first[b] < g * m / groups) ++b;
    group_start[g] = b;
  }
  detail::for_each_index(threads, groups, [&](std::size_t g) {
    std::size_t most = 0;
    for (std::size_t b = group_start[g]; b < group_start[g + 1]; ++b)
      most = std::max(most, first[b + 1] - first[b]);
    LargeArray<OrderEntry> e(most);
    LargeArray<std::uint64_t> w0(most), w1(most);
    std::vector<TieEntry> tie;
    for (std::size_t b = group_start[g]; b < group_start[g + 1]; ++b) {
      const std::size_t k = first[b + 1] - first[b];
      if (k == 0) continue;
      std::uint64_t *w = w0.data(), *scratch = w1.data();
      sort_bucket(pool, lists, b, k, bk, e.data(), w, scratch);
      refine_ties(e.data(), w, k, points, tets, ids, tie);
      FaceCode* out = codes.data() + first[b];
      for (std::size_t i = 0; i < k; ++i) out[i] = FaceCode(e[std::uint32_t(w[i])].rest);
    }
  }, 1);
  return codes;
}

}  // namespace

std::vector<FaceCode> face_order(const double* points, const Index* tets, const Index* nbrs,
                                 std::size_t t, int threads, const Index* ids,
                                 const std::int32_t* part) {
  return order_faces(points, tets, nbrs, t, threads, ids, part, nullptr);
}

std::vector<FaceCode> face_order_of_listed(const double* points, const Index* tets,
                                           std::size_t t, int threads, const Index* ids,
                                           const ListedFaces& listed) {
  if (listed.empty()) return {};
  return order_faces(points, tets, nullptr, t, threads, ids, nullptr, &listed);
}

namespace {

// the largest of four faces (R_B largest, then R_C smallest), or -1 when
// another face equals it in both (the sorted triples would decide)
inline std::int8_t largest_of(const double* rb, const double* rc) {
  int best = 0;
  bool tied = false;
  for (int k = 1; k < 4; ++k) {
    if (rb[k] > rb[best] || (rb[k] == rb[best] && rc[k] < rc[best])) {
      best = k;
      tied = false;
    } else if (rb[k] == rb[best] && rc[k] == rc[best]) {
      tied = true;
    }
  }
  return tied ? std::int8_t(-1) : std::int8_t(best);
}

void heaviest_faces_scalar(const double* points, const Index* tets, const Index* ids,
                           std::size_t first, std::size_t last, std::size_t t,
                           std::int8_t* up) {
  for (std::size_t i = first; i < last; ++i) {
    if (i + kAheadTets < t) prefetch_tet(points, tets, ids, i + kAheadTets);
    double rb[4], rc[4];
    tet_face_radii(points, tets + 4 * i, ids, 0xF, rb, rc);
    up[i] = largest_of(rb, rc);
  }
}

#ifdef LEXFILTER_AVX_KERNEL
// heaviest_faces_scalar on four tetrahedra at a time, one in each lane
// (face_radii_avx, the same bits), and the largest face also without the
// scalar code's unpredictable branches (select_avx keeps the compiler from
// adding its own): on the 6.2M tetrahedra of the 1M sphere of
// bench_closed.py 0.23 s on one thread, 0.15 s on two (the scalar code:
// 0.50 s on two). The scalar code does the tail of each block, and
// everything where AVX is missing.
__attribute__((target("avx"))) void heaviest_faces_avx(const double* points, const Index* tets,
                                                       const Index* ids, std::size_t first,
                                                       std::size_t last, std::size_t t,
                                                       std::int8_t* up) {
  const __m256d inf = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  std::size_t i = first;
  for (; i + 4 <= last; i += 4) {
    if (i + 4 + kAheadTets < t)
      for (int l = 0; l < 4; ++l) prefetch_tet(points, tets, ids, i + l + kAheadTets);
    const Index* q[4];
    for (int l = 0; l < 4; ++l) q[l] = tets + 4 * (i + std::size_t(l));
    int pos[4][4];
    __m256d rb[4], rc[4];
    face_radii_avx(points, q, ids, pos, rb, rc);
    // the largest: R_B largest, then R_C smallest among those; bit j of
    // lane l in hits[l] when face j is it
    const __m256d top = _mm256_max_pd(_mm256_max_pd(rb[0], rb[1]), _mm256_max_pd(rb[2], rb[3]));
    __m256d on_top[4], low = inf;
    for (int j = 0; j < 4; ++j) {
      on_top[j] = _mm256_cmp_pd(rb[j], top, _CMP_EQ_OQ);
      low = _mm256_min_pd(low, select_avx(on_top[j], rc[j], inf));
    }
    int hits[4] = {0, 0, 0, 0};
    for (int j = 0; j < 4; ++j) {
      const int bits =
          _mm256_movemask_pd(_mm256_and_pd(on_top[j], _mm256_cmp_pd(rc[j], low, _CMP_EQ_OQ)));
      for (int l = 0; l < 4; ++l) hits[l] |= (bits >> l & 1) << j;
    }
    for (int l = 0; l < 4; ++l) {
      const int h = hits[l];  // one face: it; several (tied) or none: -1
      up[i + std::size_t(l)] =
          (h != 0 && (h & (h - 1)) == 0) ? std::int8_t(pos[l][__builtin_ctz(unsigned(h))])
                                          : std::int8_t(-1);
    }
  }
  heaviest_faces_scalar(points, tets, ids, i, last, t, up);
}
#endif

}  // namespace

std::vector<std::int8_t> heaviest_faces(const double* points, const Index* tets,
                                        std::size_t t, int threads, const Index* ids) {
  std::vector<std::int8_t> up(t);
  constexpr std::size_t kBlock = 1 << 12;  // tetrahedra a task
  [[maybe_unused]] const bool avx = has_avx();
  detail::for_each_index(threads, (t + kBlock - 1) / kBlock, [&](std::size_t b) {
    const std::size_t first = b * kBlock, last = std::min(t, first + kBlock);
#ifdef LEXFILTER_AVX_KERNEL
    if (avx) return heaviest_faces_avx(points, tets, ids, first, last, t, up.data());
#endif
    heaviest_faces_scalar(points, tets, ids, first, last, t, up.data());
  }, 4);
  return up;
}

}  // namespace lexfilter
