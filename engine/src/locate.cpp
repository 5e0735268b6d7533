#include "lexfilter/locate.hpp"

namespace lexfilter {

namespace {

constexpr int kFaces[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};

// orientation determinant of (a, b, c) seen from q, as _locate._orient
inline double orient(const double* p, Index a, Index b, Index c, const double* q) {
  const double* pa = p + 3 * std::size_t(a);
  const double* pb = p + 3 * std::size_t(b);
  const double* pc = p + 3 * std::size_t(c);
  const double ax = pa[0] - q[0], ay = pa[1] - q[1], az = pa[2] - q[2];
  const double bx = pb[0] - q[0], by = pb[1] - q[1], bz = pb[2] - q[2];
  const double cx = pc[0] - q[0], cy = pc[1] - q[1], cz = pc[2] - q[2];
  return ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
}

}  // namespace

void walk_locate(const double* p, const Index* tets, const Index* nbrs, const double* queries,
                 const Index* starts, std::size_t nq, std::int64_t max_steps, std::int64_t* out) {
  for (std::size_t i = 0; i < nq; ++i) {
    const double* q = queries + 3 * i;
    std::int64_t t = starts[i];
    std::int64_t found = -2;  // the walk gave up
    for (std::int64_t step = 0; step < max_steps; ++step) {
      bool moved = false;
      for (int kk = 0; kk < 4; ++kk) {
        const int k = int((kk + t + step) % 4);
        const Index* v = tets + 4 * std::size_t(t);
        const Index a = v[kFaces[k][0]], b = v[kFaces[k][1]], c = v[kFaces[k][2]];
        const double sv = orient(p, a, b, c, p + 3 * std::size_t(v[k]));
        const double sq = orient(p, a, b, c, q);
        if (sv == 0.0) continue;  // flat tetrahedron: this face tells nothing
        if ((sv > 0.0 && sq < 0.0) || (sv < 0.0 && sq > 0.0)) {
          t = nbrs[4 * std::size_t(t) + k];
          moved = true;
          break;
        }
      }
      if (!moved) {
        found = t;
        break;
      }
      if (t < 0) {
        found = -1;
        break;
      }
    }
    out[i] = found;
  }
}

}  // namespace lexfilter
