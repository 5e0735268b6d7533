// make_manifold (lexfilter/reconstruction/_manifold.py): relabel tetrahedra
// until the closed surface is a 2-manifold.
//
// The lexicographic optimum is closed (it bounds the inside tetrahedra) but on
// noisy clouds it can pinch: an edge in four cut triangles, or a vertex whose
// triangles form two fans. Around each such edge or vertex the finite
// tetrahedra carry both labels; relabelling the minority (fewer tetrahedra to
// change, never the infinite vertex) removes the pinch. Every pinch of a
// round is judged on the labels the round started from, so the result does
// not depend on the order of the pinches nor on the numbering of the
// tetrahedra.
#include <algorithm>
#include <cstdint>
#include <iterator>
#include <vector>

#include "lexfilter/cleanups.hpp"
#include "lexfilter/errors.hpp"
#include "lexfilter/topology.hpp"

namespace lexfilter {

namespace {

// The cut triangles' vertex triples (any order: pinches do not care).
std::vector<Index> cut_triangles(const TetMesh& mesh, const std::vector<std::int32_t>& lab) {
  std::vector<Index> out;
  for (std::size_t e = 0; e < mesh.n_triangles; ++e)
    if (lab[mesh.dual_edges[2 * e]] != lab[mesh.dual_edges[2 * e + 1]])
      out.insert(out.end(), mesh.triangles + 3 * e, mesh.triangles + 3 * e + 3);
  return out;
}

Pinches cut_pinches(const TetMesh& mesh, const std::vector<std::int32_t>& lab) {
  const std::vector<Index> faces = cut_triangles(mesh, lab);
  return pinches(faces.data(), faces.size() / 3);
}

std::int64_t n_pinches(const Pinches& p) {
  return std::int64_t(p.edges.size() / 2 + p.vertices.size());
}

// Tetrahedra to relabel around one pinch: the smaller label group (ties: the
// outside one), without those relabelled before -- a tetrahedron changes at
// most once, which bounds the rounds and rules out oscillation.
void add_minority(const Index* ring, std::size_t size, const std::vector<std::int32_t>& lab,
                  const std::vector<char>& changed, std::vector<Index>& flip) {
  std::size_t inside = 0;
  for (std::size_t i = 0; i < size; ++i) inside += lab[ring[i]] == 1;
  const std::int32_t small = inside < size - inside ? 1 : 0;
  for (std::size_t i = 0; i < size; ++i)
    if (lab[ring[i]] == small && !changed[ring[i]]) flip.push_back(ring[i]);
}

}  // namespace

ManifoldReport make_manifold_labels(const TetMesh& mesh, const VertexTetrahedra& around,
                                    std::vector<std::int32_t>& labels, int max_rounds) {
  for (const std::int32_t x : labels)
    if (x != 0 && x != 1)
      throw InvalidInputError(
          "make_manifold supports two labels (inside/outside) only, not a k-label partition");
  const std::size_t t = mesh.n_tets;
  auto star = [&](Index v) { return around.tets.data() + around.indptr[v]; };
  auto star_size = [&](Index v) { return std::size_t(around.indptr[v + 1] - around.indptr[v]); };

  std::vector<std::int32_t> lab = labels;
  std::vector<char> changed(t, 0);
  Pinches p = cut_pinches(mesh, lab);
  ManifoldReport report;
  report.nonmanifold_edges_before = std::int64_t(p.edges.size() / 2);
  report.nonmanifold_vertices_before = std::int64_t(p.vertices.size());
  // the labelling with the fewest pinches seen (a round can make things worse)
  std::int64_t best_count = n_pinches(p);
  std::vector<std::int32_t> best = lab;
  Pinches best_pinches = p;
  std::vector<Index> ring, flip;
  while (n_pinches(p) > 0 && report.rounds < max_rounds) {
    ++report.rounds;
    flip.clear();
    for (std::size_t i = 0; i < p.edges.size(); i += 2) {
      const Index a = Index(p.edges[i]), b = Index(p.edges[i + 1]);
      ring.clear();
      std::set_intersection(star(a), star(a) + star_size(a), star(b), star(b) + star_size(b),
                            std::back_inserter(ring));
      add_minority(ring.data(), ring.size(), lab, changed, flip);
    }
    for (const std::int64_t v : p.vertices)
      add_minority(star(Index(v)), star_size(Index(v)), lab, changed, flip);
    std::sort(flip.begin(), flip.end());
    flip.erase(std::unique(flip.begin(), flip.end()), flip.end());
    if (flip.empty()) break;
    for (const Index x : flip) {
      lab[x] = 1 - lab[x];
      changed[x] = 1;
    }
    p = cut_pinches(mesh, lab);
    if (n_pinches(p) < best_count) {
      best_count = n_pinches(p);
      best = lab;
      best_pinches = p;
    }
  }
  for (std::size_t x = 0; x < t; ++x) report.tetrahedra_relabelled += best[x] != labels[x];
  report.nonmanifold_edges_after = std::int64_t(best_pinches.edges.size() / 2);
  report.nonmanifold_vertices_after = std::int64_t(best_pinches.vertices.size());
  labels = std::move(best);
  return report;
}

}  // namespace lexfilter
