#include "lexfilter/order.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>

#include "lexfilter/errors.hpp"
#include "lexfilter/large_array.hpp"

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

// _order._triangle_radii_kernel, expression for expression, on the
// vertices a, b, c already in their sorted order
inline void sorted_radii(const double* p, Index a, Index b, Index c, double& r_b, double& r_c) {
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

inline void radii(const double* p, Index a, Index b, Index c, double& r_b, double& r_c) {
  sort3(a, b, c);
  sorted_radii(p, a, b, c, r_b, r_c);
}

// sorts the vertices a, b, c by their numbers ids[.] (the vertices
// themselves when ids is null): the order the arithmetic and the tie rule use
inline void sort3_by(const Index* ids, Index& a, Index& b, Index& c) {
  if (!ids) return sort3(a, b, c);
  if (ids[a] > ids[b]) std::swap(a, b);
  if (ids[b] > ids[c]) std::swap(b, c);
  if (ids[a] > ids[b]) std::swap(a, b);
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

// R_B alone of the triangle a, b, c (already in their sorted order): the
// value sorted_radii gives, bit for bit, without R_C's square root and
// division for a right or obtuse triangle (its ball is on the longest edge)
inline double sorted_rb(const double* p, Index a, Index b, Index c) {
  const double eab = sqdist(p, a, b);
  const double eac = sqdist(p, a, c);
  const double ebc = sqdist(p, b, c);
  const double longest = std::max(std::max(eab, eac), ebc);
  if (2.0 * longest >= eab + eac + ebc) return std::sqrt(longest) * 0.5;
  double uv = 0.0;
  for (int k = 0; k < 3; ++k)
    uv += (p[3 * std::size_t(b) + k] - p[3 * std::size_t(a) + k]) *
          (p[3 * std::size_t(c) + k] - p[3 * std::size_t(a) + k]);
  const double cross2 = eab * eac - uv * uv;
  const double rc = cross2 > 0.0 ? std::sqrt(eab * eac * ebc / cross2) * 0.5
                                 : std::numeric_limits<double>::infinity();
  return std::isfinite(rc) ? rc : std::sqrt(longest) * 0.5;
}

// One triangle of a run of equal radix keys, with what the §1 comparison reads.
struct TieEntry {
  double r_b, r_c;
  Index a, b, c;  // sorted vertex triple (in the tie numbering)
  FaceCode code;
  Index va, vb, vc;  // the same vertices as the points index them
};

inline bool tie_before(const TieEntry& x, const TieEntry& y) {
  if (x.r_b != y.r_b) return x.r_b < y.r_b;
  if (x.r_c != y.r_c) return x.r_c > y.r_c;
  if (x.a != y.a) return x.a < y.a;
  if (x.b != y.b) return x.b < y.b;
  if (x.c != y.c) return x.c < y.c;
  return x.code < y.code;  // codes ascend as dual_graph's rows
}

// Words are (key << 32 | code). Sorting them as integers puts the keys in
// order and equal keys in code order, the order of a stable sort by key.
// The top 11 key bits split the words into buckets (one scatter pass over
// the whole array); each bucket is then sorted on the 21 bits left while it
// is in cache, and its runs of equal keys by the exact comparison. Buckets
// are independent: threads take whole buckets, so any thread count gives the
// same words.
constexpr int kTopShift = 32 + 21;
constexpr std::size_t kTopBuckets = std::size_t(1) << 11;

// Stable scatter of `words` into `out` by the top digit; bucket b then
// spans [first[b], first[b + 1]). Per-chunk counts: chunks scatter in
// parallel into disjoint slots, the result is that of one chunk.
void scatter_by_top_digit(int threads, const LargeArray<std::uint64_t>& words,
                          LargeArray<std::uint64_t>& out, std::vector<std::size_t>& first) {
  const std::size_t m = words.size();
  const std::size_t chunks = threads > 1 && m > (std::size_t(1) << 16) ? 4 * std::size_t(threads) : 1;
  std::vector<std::size_t> count(chunks * kTopBuckets, 0);
  auto range = [&](std::size_t c) { return std::make_pair(c * m / chunks, (c + 1) * m / chunks); };
  detail::for_each_index(threads, chunks, [&](std::size_t c) {
    std::size_t* h = count.data() + c * kTopBuckets;
    const auto [lo, hi] = range(c);
    for (std::size_t i = lo; i < hi; ++i) ++h[words[i] >> kTopShift];
  }, 1);
  first.assign(kTopBuckets + 1, 0);
  std::size_t sum = 0;
  for (std::size_t b = 0; b < kTopBuckets; ++b) {
    first[b] = sum;
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::size_t k = count[c * kTopBuckets + b];
      count[c * kTopBuckets + b] = sum;
      sum += k;
    }
  }
  first[kTopBuckets] = sum;
  detail::for_each_index(threads, chunks, [&](std::size_t c) {
    std::size_t* at = count.data() + c * kTopBuckets;
    const auto [lo, hi] = range(c);
    for (std::size_t i = lo; i < hi; ++i) out[at[words[i] >> kTopShift]++] = words[i];
  }, 1);
}

// Sorts w[0, k) (one bucket: equal top digits) as integers; scratch holds k.
void sort_bucket(std::uint64_t* w, std::uint64_t* scratch, std::size_t k) {
  if (k < 256) {
    std::sort(w, w + k);
    return;
  }
  // LSD on key bits 0-10 then 11-20 (the code bits below are already in
  // order: the bucket came stably from code order)
  std::size_t lo_count[2048] = {}, hi_count[1024] = {};
  for (std::size_t i = 0; i < k; ++i) {
    ++lo_count[(w[i] >> 32) & 2047];
    ++hi_count[(w[i] >> 43) & 1023];
  }
  std::size_t sum = 0;
  for (std::size_t& c : lo_count) {
    const std::size_t x = c;
    c = sum;
    sum += x;
  }
  sum = 0;
  for (std::size_t& c : hi_count) {
    const std::size_t x = c;
    c = sum;
    sum += x;
  }
  for (std::size_t i = 0; i < k; ++i) scratch[lo_count[(w[i] >> 32) & 2047]++] = w[i];
  for (std::size_t i = 0; i < k; ++i) w[hi_count[(scratch[i] >> 43) & 1023]++] = scratch[i];
}

// Sorts every run of equal keys of w[0, k) by the exact §1 comparison.
// The codes of a run are scattered (sorted by radius), so the tetrahedra
// then their points are fetched in two streams with prefetches ahead.
void break_ties(std::uint64_t* w, std::size_t k, const double* points, const Index* tets,
                const Index* ids, std::vector<TieEntry>& entries) {
  constexpr std::size_t kAheadTies = 16;
  entries.clear();
  for (std::size_t lo = 0; lo < k;) {
    const std::uint64_t key = w[lo] >> 32;
    std::size_t hi = lo + 1;
    while (hi < k && (w[hi] >> 32) == key) ++hi;
    if (hi - lo > 1)
      for (std::size_t i = lo; i < hi; ++i) {
        TieEntry x;
        x.code = FaceCode(w[i]);
        entries.push_back(x);
      }
    lo = hi;
  }
  const std::size_t n = entries.size();
  if (n == 0) return;
  for (std::size_t j = 0; j < n; ++j) {
    if (j + kAheadTies < n)
      __builtin_prefetch(tets + 4 * std::size_t(entries[j + kAheadTies].code >> 2));
    TieEntry& x = entries[j];
    Index v[3];
    face_vertices(tets, x.code, v);
    x.va = v[0];
    x.vb = v[1];
    x.vc = v[2];
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (j + kAheadTies < n) {
      const TieEntry& y = entries[j + kAheadTies];
      for (const Index v : {y.va, y.vb, y.vc}) {
        __builtin_prefetch(points + 3 * std::size_t(v));
        if (ids) __builtin_prefetch(ids + v);
      }
    }
    TieEntry& x = entries[j];
    sort3_by(ids, x.va, x.vb, x.vc);
    x.a = ids ? ids[x.va] : x.va;
    x.b = ids ? ids[x.vb] : x.vb;
    x.c = ids ? ids[x.vc] : x.vc;
    sorted_radii(points, x.va, x.vb, x.vc, x.r_b, x.r_c);
  }
  // the runs again, in the same order as collected
  TieEntry* e = entries.data();
  for (std::size_t lo = 0; lo < k;) {
    const std::uint64_t key = w[lo] >> 32;
    std::size_t hi = lo + 1;
    while (hi < k && (w[hi] >> 32) == key) ++hi;
    if (hi - lo > 1) {
      std::sort(e, e + (hi - lo), tie_before);
      for (std::size_t i = lo; i < hi; ++i, ++e)
        w[i] = (w[i] & ~std::uint64_t(0xFFFFFFFFu)) | e->code;
    }
    lo = hi;
  }
}

}  // namespace

std::vector<FaceCode> face_order(const double* points, const Index* tets, const Index* nbrs,
                                 std::size_t t, int threads, const Index* ids) {
  if (t >= kMaxFaceCodeTets)
    throw InvalidInputError("the triangulation has " + std::to_string(t) +
                            " tetrahedra; the closed pipeline supports at most 2**30 - 1");
  auto listed = [nbrs](std::size_t i, int k) {
    const Index j = nbrs[4 * i + k];
    return j < 0 || std::size_t(j) > i;
  };
  // first triangle of each tetrahedron (dual_graph's rows)
  std::vector<std::uint32_t> start(t + 1);
  {
    std::uint64_t sum = 0;
    for (std::size_t i = 0; i < t; ++i) {
      start[i] = std::uint32_t(sum);
      for (int k = 0; k < 4; ++k) sum += listed(i, k);
    }
    if (sum > 0xFFFFFFFFu) throw InvalidInputError("too many triangles for 32-bit face codes");
    start[t] = std::uint32_t(sum);
  }
  const std::size_t m = start[t];
  if (m == 0) return {};
  auto rb_bits = [&](std::size_t i, int k) {
    Index v[3];
    face_vertices(tets, FaceCode(4 * i + k), v);
    sort3_by(ids, v[0], v[1], v[2]);
    const double rb = sorted_rb(points, v[0], v[1], v[2]);
    std::uint64_t bits;  // R_B >= 0: its IEEE bits order as the values do
    std::memcpy(&bits, &rb, sizeof rb);
    return bits;
  };
  // The key's range from every 64th tetrahedron (tetrahedron 0 lists all its
  // faces): an R_B outside it is clamped to the ends, which keeps the key
  // monotone; the few clamped triangles only make runs of equal keys longer,
  // and runs are sorted exactly. So the words are written in one pass.
  constexpr std::size_t kSampleStep = 64;
  std::uint64_t lo = ~std::uint64_t(0), hi = 0;
  for (std::size_t i = 0; i < t; i += kSampleStep)
    for (int k = 0; k < 4; ++k)
      if (listed(i, k)) {
        const std::uint64_t bits = rb_bits(i, k);
        lo = std::min(lo, bits);
        hi = std::max(hi, bits);
      }
  int shift = 0;
  while (((hi - lo) >> shift) > 0xFFFFFFFFu) ++shift;
  const std::uint64_t top_key = (hi - lo) >> shift;
  // (key, code) in one word: the key in the high half, monotone in R_B;
  // huge pages: the scatter writes to 2048 places at once
  LargeArray<std::uint64_t> words(m);
  constexpr std::size_t kAheadTets = 8;  // prefetch the points of tetrahedra ahead
  detail::for_each_index(threads, t, [&](std::size_t i) {
    if (i + kAheadTets < t)
      for (int k = 0; k < 4; ++k)
        __builtin_prefetch(points + 3 * std::size_t(tets[4 * (i + kAheadTets) + k]));
    std::size_t e = start[i];
    for (int k = 0; k < 4; ++k) {
      if (!listed(i, k)) continue;
      const std::uint64_t bits = rb_bits(i, k);
      const std::uint64_t key = bits <= lo ? 0 : std::min((bits - lo) >> shift, top_key);
      words[e++] = key << 32 | std::uint64_t(4 * i + k);
    }
  });
  std::vector<std::uint32_t>().swap(start);
  LargeArray<std::uint64_t> sorted(m);
  std::vector<std::size_t> first;
  scatter_by_top_digit(threads, words, sorted, first);
  // buckets: sorted in cache (words as scratch), then their runs of equal
  // keys (R_B equal, or too close for the key) by the exact §1 comparison
  detail::for_each_index(threads, kTopBuckets, [&](std::size_t b) {
    const std::size_t k = first[b + 1] - first[b];
    if (k == 0) return;
    sort_bucket(sorted.data() + first[b], words.data() + first[b], k);
    std::vector<TieEntry> entries;
    break_ties(sorted.data() + first[b], k, points, tets, ids, entries);
  }, 1);
  words = LargeArray<std::uint64_t>();
  std::vector<FaceCode> codes(m);
  detail::for_each_index(threads, m, [&](std::size_t i) { codes[i] = FaceCode(sorted[i]); });
  return codes;
}

}  // namespace lexfilter
