#include "lexfilter/spatial.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "lexfilter/large_array.hpp"
#include "radix_sort.hpp"

namespace lexfilter {

namespace {

constexpr int kMaxBits = 21;  // per axis: 63-bit codes

// the 21 low bits of x moved to every third bit (bit i -> bit 3i)
inline std::uint64_t spread(std::uint64_t x) {
  x = (x | (x << 32)) & 0x1F00000000FFFFull;
  x = (x | (x << 16)) & 0x1F0000FF0000FFull;
  x = (x | (x << 8)) & 0x100F00F00F00F00Full;
  x = (x | (x << 4)) & 0x10C30C30C30C30C3ull;
  x = (x | (x << 2)) & 0x1249249249249249ull;
  return x;
}

}  // namespace

std::vector<Index> spatial_order(const double* p, std::size_t n, int bits) {
  bits = std::min(std::max(bits, 1), kMaxBits);
  std::vector<Index> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = Index(i);
  if (n == 0) return order;
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = hi[k] = p[k];
  for (std::size_t i = 1; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[3 * i + k]);
      hi[k] = std::max(hi[k], p[3 * i + k]);
    }
  double extent = hi[0] - lo[0];
  for (int k = 1; k < 3; ++k) extent = std::max(extent, hi[k] - lo[k]);
  const double top = double((1u << bits) - 1);
  const double scale = extent > 0 ? top / extent : 0.0;
  std::vector<std::uint64_t> code(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const double q = std::min(std::max((p[3 * i + k] - lo[k]) * scale, 0.0), top);
      code[i] |= spread(std::uint64_t(q)) << k;
    }
  detail::radix_sort(code, order);
  return order;
}

namespace {

// out's centroid, local coordinates (row point_ids[i] at i, row i without
// them) and scale
void centre(const double* p, std::size_t n, PreparedPoints& out) {
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) out.centroid[k] += p[3 * i + k];
  for (int k = 0; k < 3; ++k) out.centroid[k] /= double(n);
  const bool renumbered = !out.point_ids.empty();
  resize_on_huge_pages(out.local, 3 * n);  // read in random order by the order's ties
  double extent = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t row = renumbered ? std::size_t(out.point_ids[i]) : i;
    for (int k = 0; k < 3; ++k) {
      const double x = p[3 * row + k] - out.centroid[k];
      out.local[3 * i + k] = x;
      extent = std::max(extent, std::fabs(x));
    }
  }
  const double safe_lo = std::ldexp(1.0, -64), safe_hi = std::ldexp(1.0, 64);
  if (extent != 0.0 && !(safe_lo <= extent && extent <= safe_hi)) {
    int e = 0;
    std::frexp(extent, &e);
    out.scale = std::ldexp(1.0, -e + 1);
    for (double& x : out.local) x *= out.scale;
  }
}

}  // namespace

PreparedPoints prepare_points(const double* p, std::size_t n) {
  PreparedPoints out;
  out.point_ids = spatial_order(p, n);
  out.internal_ids.resize(n);
  for (std::size_t i = 0; i < n; ++i) out.internal_ids[std::size_t(out.point_ids[i])] = Index(i);
  centre(p, n, out);
  return out;
}

PreparedPoints centred_points(const double* p, std::size_t n) {
  PreparedPoints out;
  centre(p, n, out);
  return out;
}

}  // namespace lexfilter
