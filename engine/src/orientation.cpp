#include "lexfilter/orientation.hpp"

#include "parallel.hpp"

namespace lexfilter {

namespace {

// outward face opposite vertex k of a positively oriented (v0, v1, v2, v3):
// the boundary [v1v2v3] - [v0v2v3] + [v0v1v3] - [v0v1v2], signs folded into order
constexpr int kOutward[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

bool same_cyclic(Index a0, Index a1, Index a2, Index b0, Index b1, Index b2) {
  (void)a2;
  (void)b2;
  return (a0 == b0 && a1 == b1) || (a0 == b1 && a1 == b2) || (a0 == b2 && a1 == b0);
}

void outward_face(const Index* tets, const std::int8_t* signs, Index tet, Index opp, Index* out) {
  const Index* v = tets + 4 * std::size_t(tet);
  int k = 0;
  for (int c = 0; c < 4; ++c)
    if (v[c] == opp) {
      k = c;
      break;
    }
  Index a = v[kOutward[k][0]], b = v[kOutward[k][1]], c = v[kOutward[k][2]];
  if (signs[tet] < 0) std::swap(b, c);
  // rotate (orientation kept) so the smallest is first
  if (b < a && b < c) {
    const Index t = a;
    a = b, b = c, c = t;
  } else if (c < a && c < b) {
    const Index t = c;
    c = b, b = a, a = t;
  }
  out[0] = a, out[1] = b, out[2] = c;
}

}  // namespace

std::vector<std::int8_t> propagate_orientation(const Index* tets, const Index* nbrs, std::size_t t,
                                               std::size_t start, std::int8_t start_sign) {
  std::vector<std::int8_t> sign(t, 0);
  if (t == 0) return sign;
  std::vector<Index> queue(t);
  sign[start] = start_sign;
  queue[0] = Index(start);
  std::size_t head = 0, tail = 1;
  while (head < tail) {
    const Index i = queue[head++];
    for (int k = 0; k < 4; ++k) {
      const Index j = nbrs[4 * std::size_t(i) + k];
      if (j < 0 || sign[j] != 0) continue;
      int m = 0;
      for (int mm = 0; mm < 4; ++mm)
        if (nbrs[4 * std::size_t(j) + mm] == i) m = mm;
      const Index* vi = tets + 4 * std::size_t(i);
      const Index* vj = tets + 4 * std::size_t(j);
      const bool same = same_cyclic(vi[kOutward[k][0]], vi[kOutward[k][1]], vi[kOutward[k][2]],
                                    vj[kOutward[m][0]], vj[kOutward[m][1]], vj[kOutward[m][2]]);
      sign[j] = same ? std::int8_t(-sign[i]) : sign[i];
      queue[tail++] = j;
    }
  }
  return sign;
}

void outward_faces(const Index* tets, const std::int8_t* signs, const Index* tet_index,
                   const Index* opposite_vertex, std::size_t m, Index* out) {
  for (std::size_t i = 0; i < m; ++i)
    outward_face(tets, signs, tet_index[i], opposite_vertex[i], out + 3 * i);
}

void sorted_faces_outward(const Index* tets, const std::int8_t* signs, const Index* dual_edges,
                          const Index* opposite, const Index* triangles, std::size_t f,
                          std::uint8_t* out, int threads) {
  detail::for_each_index(threads, f, [&](std::size_t e) {
    Index face[3];
    outward_face(tets, signs, dual_edges[2 * e], opposite[2 * e], face);
    out[e] = face[1] == triangles[3 * e + 1];  // same rotation class as (a, b, c)
  });
}

}  // namespace lexfilter
