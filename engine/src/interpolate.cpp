// insert_skipped_points (lexfilter/reconstruction/_interpolate.py).
//
// On noisy clouds the optimum bridges over the points whose noise stands out
// most: a surface triangle abc spans a point p whose whole star carries one
// label. If a tetrahedron pabc of that star lies on the surface by its face
// abc, giving it the label across abc replaces abc by pab, pbc, pca -- a
// stellar 1-3 move. Every edge keeps its number of surface triangles and the
// links of a, b, c only gain p, so watertightness, pinches, Euler
// characteristic, genus and orientation are unchanged. A move relabels a
// tetrahedron whose other vertices are all on the surface, so the other
// skipped points stay skipped during a pass and their stars keep one label:
// the result does not depend on how the stars are listed.
#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "lexfilter/cleanups.hpp"
#include "parallel.hpp"

namespace lexfilter {

namespace {

// Row in dual.triangles of face k of tetrahedron x: a face is listed by the
// smaller of its two tetrahedra, or by its only one on the hull (dual.hpp).
inline std::int64_t face_triangle(const Index* nbrs, const std::int64_t* start, Index x, int k) {
  const Index y = nbrs[4 * std::size_t(x) + k];
  Index owner = x;
  int kk = k;
  if (y >= 0 && y < x) {
    owner = y;
    for (int m = 0; m < 4; ++m)
      if (nbrs[4 * std::size_t(y) + m] == x) kk = m;
  }
  std::int64_t e = start[owner];
  for (int m = 0; m < kk; ++m) {
    const Index j = nbrs[4 * std::size_t(owner) + m];
    if (j < 0 || j > owner) ++e;
  }
  return e;
}

// The vertices on no cut triangle that have a tetrahedron, by input row.
std::vector<Index> skipped_vertices(const TetMesh& mesh, const VertexTetrahedra& around,
                                    const Index* input_row, const std::vector<std::int32_t>& lab) {
  std::vector<char> on(mesh.n_vertices, 0);
  for (std::size_t e = 0; e < mesh.n_triangles; ++e)
    if (lab[mesh.dual_edges[2 * e]] != lab[mesh.dual_edges[2 * e + 1]])
      for (int k = 0; k < 3; ++k) on[mesh.triangles[3 * e + k]] = 1;
  std::vector<Index> out;
  for (std::size_t v = 0; v < mesh.n_vertices; ++v)
    if (!on[v] && around.indptr[v + 1] > around.indptr[v]) out.push_back(Index(v));
  if (input_row)
    std::sort(out.begin(), out.end(),
              [&](Index a, Index b) { return input_row[a] < input_row[b]; });
  return out;
}

std::vector<std::int64_t> triangle_offsets(const Index* nbrs, std::size_t t) {
  std::vector<std::int64_t> start(t + 1, 0);  // first dual triangle each tetrahedron lists
  for (std::size_t x = 0; x < t; ++x) {
    std::int64_t c = 0;
    for (int k = 0; k < 4; ++k) {
      const Index j = nbrs[4 * x + k];
      c += j < 0 || std::size_t(j) > x;
    }
    start[x + 1] = start[x] + c;
  }
  return start;
}

}  // namespace

std::vector<std::int64_t> tet_face_triangles(const TetMesh& mesh) {
  const std::vector<std::int64_t> start = triangle_offsets(mesh.neighbors, mesh.n_tets);
  std::vector<std::int64_t> tf(4 * mesh.n_tets);
  for (std::size_t x = 0; x < mesh.n_tets; ++x)
    for (int k = 0; k < 4; ++k) tf[4 * x + k] = face_triangle(mesh.neighbors, start.data(), Index(x), k);
  return tf;
}

VertexTetrahedra vertex_tetrahedra(const Index* tetrahedra, std::size_t t, std::size_t n,
                                   int threads) {
  VertexTetrahedra out;
  out.indptr.assign(n + 1, 0);
  out.tets.resize(4 * t);
  // ranges of tetrahedra count, then place, their own entries: a vertex's
  // list is its ranges' lists one after the other, ascending as one pass
  // writes it
  const std::size_t ranges = threads > 1 && t > (std::size_t(1) << 16) ? std::size_t(threads) : 1;
  std::vector<std::vector<std::int64_t>> fill(ranges, std::vector<std::int64_t>(n, 0));
  detail::for_each_range(int(ranges), t, [&](std::size_t r, std::size_t first, std::size_t last) {
    for (std::size_t i = 4 * first; i < 4 * last; ++i) ++fill[r][std::size_t(tetrahedra[i])];
  });
  for (std::size_t v = 0; v < n; ++v) {  // counts -> where each range's entries start
    std::int64_t at = out.indptr[v];
    for (auto& f : fill) at += std::exchange(f[v], at);
    out.indptr[v + 1] = at;
  }
  detail::for_each_range(int(ranges), t, [&](std::size_t r, std::size_t first, std::size_t last) {
    std::int64_t* f = fill[r].data();
    for (std::size_t i = 4 * first; i < 4 * last; ++i)
      out.tets[std::size_t(f[tetrahedra[i]]++)] = Index(i / 4);
  });
  return out;
}

InsertionReport insert_skipped_points(const TetMesh& mesh, const VertexTetrahedra& around,
                                      const Index* rank, const Index* input_row,
                                      const Index* fixed_list, std::size_t n_fixed,
                                      std::vector<std::int32_t>& labels, int max_passes) {
  const std::size_t t = mesh.n_tets;
  const Index inf = Index(t);
  const Index* tets = mesh.tetrahedra;
  const Index* nbrs = mesh.neighbors;
  const std::vector<std::int64_t> start = triangle_offsets(nbrs, t);
  std::vector<char> fixed(t + 1, 0);
  for (std::size_t i = 0; i < n_fixed; ++i) fixed[fixed_list[i]] = 1;

  InsertionReport report;
  std::vector<Index> visit = skipped_vertices(mesh, around, input_row, labels);
  report.points_skipped_before = std::int64_t(visit.size());
  while (report.passes < max_passes && !visit.empty()) {
    ++report.passes;
    std::int64_t moves = 0;
    for (const Index p : visit) {
      const std::int64_t lo = around.indptr[p], hi = around.indptr[p + 1];
      const std::int32_t lab = labels[around.tets[lo]];
      Index best = -1, across = -1;
      std::array<std::int64_t, 3> best_ranks{-1, -1, -1};
      for (std::int64_t q = lo; q < hi; ++q) {
        const Index x = around.tets[q];
        if (fixed[x]) continue;
        int kp = 0;
        for (int k = 0; k < 4; ++k)
          if (tets[4 * std::size_t(x) + k] == p) kp = k;
        Index other = nbrs[4 * std::size_t(x) + kp];
        if (other < 0) other = inf;
        if (labels[other] == lab) continue;  // the face opposite p is not on the surface
        std::array<std::int64_t, 3> r{-1, -1, -1};  // the other three ranks, largest first
        for (int k = 0; k < 4; ++k) {
          if (k == kp) continue;
          const std::int64_t v = rank[face_triangle(nbrs, start.data(), x, k)];
          if (v > r[0]) {
            r = {v, r[0], r[1]};
          } else if (v > r[1]) {
            r = {r[0], v, r[1]};
          } else {
            r[2] = v;
          }
        }
        if (best < 0 || r < best_ranks) {
          best = x;
          across = other;
          best_ranks = r;
        }
      }
      if (best >= 0) {
        labels[best] = labels[across];
        ++moves;
      }
    }
    report.points_inserted += moves;
    if (moves == 0) break;
    visit = skipped_vertices(mesh, around, input_row, labels);
  }
  report.points_left = report.points_skipped_before - report.points_inserted;
  return report;
}

}  // namespace lexfilter
