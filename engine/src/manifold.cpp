// make_manifold (lexfilter/reconstruction/_manifold.py): relabel tetrahedra
// until the closed surface is a 2-manifold (make_manifold_labels), or toggle
// wedges of tetrahedra until an open patch has no non-manifold edge left
// without changing its boundary (make_manifold_chain).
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
#include <array>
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

namespace {

using Tuple = std::array<Index, 4>;

Tuple sorted_tuple(const Index* tets, Index x) {
  Tuple v{tets[4 * std::size_t(x)], tets[4 * std::size_t(x) + 1], tets[4 * std::size_t(x) + 2],
          tets[4 * std::size_t(x) + 3]};
  std::sort(v.begin(), v.end());
  return v;
}

// The tetrahedra around edge (a, b) in cyclic order from `start`, with the
// triangles between them. Closed ring (interior edge): faces[i] lies between
// ring[i - 1] and ring[i]. Open ring (hull edge): faces.size() == ring.size()
// + 1, faces[0] and faces.back() the hull triangles at its ends, ring[i]
// between faces[i] and faces[i + 1].
struct Ring {
  std::vector<Index> tets;
  std::vector<std::int64_t> faces;
  bool closed = false;
};

Ring edge_ring(const TetMesh& mesh, const std::vector<std::int64_t>& tf, Index start, Index a,
               Index b) {
  const Index* tets = mesh.tetrahedra;
  const Index* nbrs = mesh.neighbors;
  auto sides = [&](Index t, int out[2]) {
    int c = 0;
    for (int k = 0; k < 4; ++k) {
      const Index v = tets[4 * std::size_t(t) + k];
      if (v != a && v != b) out[c++] = k;
    }
  };
  auto nb = [&](Index t, int k) { return nbrs[4 * std::size_t(t) + k]; };
  auto walk = [&](int k, std::vector<Index>& seq) {
    Index prev = start, cur = nb(start, k);
    while (cur >= 0 && cur != start) {
      seq.push_back(cur);
      int ks[2];
      sides(cur, ks);
      const Index nxt = nb(cur, ks[1]) == prev ? nb(cur, ks[0]) : nb(cur, ks[1]);
      prev = cur;
      cur = nxt;
    }
    return cur == start;
  };
  auto between = [&](Index x, Index y) {
    int k = 0;
    while (nb(x, k) != y) ++k;
    return tf[4 * std::size_t(x) + k];
  };
  auto hull_face = [&](Index t) {
    int ks[2];
    sides(t, ks);
    return tf[4 * std::size_t(t) + (nb(t, ks[0]) < 0 ? ks[0] : ks[1])];
  };
  int k01[2];
  sides(start, k01);
  Ring r;
  std::vector<Index> fwd, bwd;
  if (walk(k01[0], fwd)) {
    r.closed = true;
    r.tets.push_back(start);
    r.tets.insert(r.tets.end(), fwd.begin(), fwd.end());
    const std::size_t m = r.tets.size();
    for (std::size_t i = 0; i < m; ++i) r.faces.push_back(between(r.tets[(i + m - 1) % m], r.tets[i]));
    return r;
  }
  walk(k01[1], bwd);
  r.tets.assign(bwd.rbegin(), bwd.rend());
  r.tets.push_back(start);
  r.tets.insert(r.tets.end(), fwd.begin(), fwd.end());
  if (r.tets.size() == 1) {  // one tetrahedron on the hull edge: both its faces are hull faces
    r.faces = {tf[4 * std::size_t(start) + k01[1]], tf[4 * std::size_t(start) + k01[0]]};
    return r;
  }
  r.faces.push_back(hull_face(r.tets.front()));
  for (std::size_t i = 1; i < r.tets.size(); ++i) r.faces.push_back(between(r.tets[i - 1], r.tets[i]));
  r.faces.push_back(hull_face(r.tets.back()));
  return r;
}

// The triangles around each vertex (CSR), to find a wedge's neighbourhood.
struct VertexTriangles {
  std::vector<std::int64_t> indptr, tris;
};

VertexTriangles vertex_triangles(const TetMesh& mesh) {
  VertexTriangles out;
  out.indptr.assign(mesh.n_vertices + 1, 0);
  const std::size_t m = 3 * mesh.n_triangles;
  for (std::size_t i = 0; i < m; ++i) ++out.indptr[std::size_t(mesh.triangles[i]) + 1];
  for (std::size_t v = 0; v < mesh.n_vertices; ++v) out.indptr[v + 1] += out.indptr[v];
  std::vector<std::int64_t> fill(out.indptr.begin(), out.indptr.end() - 1);
  out.tris.resize(m);
  for (std::size_t i = 0; i < m; ++i) out.tris[fill[mesh.triangles[i]]++] = std::int64_t(i / 3);
  return out;
}

// Would toggling `flip` (sorted) keep the patch around the wedge free of new
// pinches and handles? The patch triangles (and those of flip) touching the
// wedge's vertices, before and after: fewer non-manifold edges, no more
// pinched vertices, an Euler characteristic that does not drop (a handle).
bool local_ok(const TetMesh& mesh, const VertexTriangles& vt, const std::vector<std::uint8_t>& mask,
              const std::vector<std::int64_t>& flip, const std::vector<Index>& wedge) {
  std::vector<Index> verts;
  for (const Index x : wedge)
    verts.insert(verts.end(), mesh.tetrahedra + 4 * std::size_t(x),
                 mesh.tetrahedra + 4 * std::size_t(x) + 4);
  std::sort(verts.begin(), verts.end());
  verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
  std::vector<std::int64_t> pool;
  for (const Index v : verts)
    for (std::int64_t q = vt.indptr[v]; q < vt.indptr[v + 1]; ++q) {
      const std::int64_t e = vt.tris[q];
      if (mask[e] || std::binary_search(flip.begin(), flip.end(), e)) pool.push_back(e);
    }
  std::sort(pool.begin(), pool.end());
  pool.erase(std::unique(pool.begin(), pool.end()), pool.end());
  std::vector<Index> before, after;
  for (const std::int64_t e : pool) {
    const bool on = mask[e] != 0;
    const bool toggled = std::binary_search(flip.begin(), flip.end(), e);
    const Index* tri = mesh.triangles + 3 * e;
    if (on) before.insert(before.end(), tri, tri + 3);
    if (on != toggled) after.insert(after.end(), tri, tri + 3);
  }
  const Topology tb = surface_topology(before.data(), before.size() / 3);
  const Topology ta = surface_topology(after.data(), after.size() / 3);
  return ta.non_manifold_edges < tb.non_manifold_edges &&
         ta.non_manifold_vertices <= tb.non_manifold_vertices &&
         ta.euler_characteristic >= tb.euler_characteristic;
}

std::vector<std::int64_t> nonmanifold_edges(const TetMesh& mesh,
                                            const std::vector<std::uint8_t>& mask) {
  std::vector<Index> faces;
  for (std::size_t e = 0; e < mesh.n_triangles; ++e)
    if (mask[e]) faces.insert(faces.end(), mesh.triangles + 3 * e, mesh.triangles + 3 * e + 3);
  return pinches(faces.data(), faces.size() / 3).edges;
}

}  // namespace

ChainReport make_manifold_chain(const TetMesh& mesh, const VertexTetrahedra& around,
                                std::vector<std::uint8_t>& mask, int max_rounds) {
  const Index* tets = mesh.tetrahedra;
  const std::vector<std::int64_t> tf = tet_face_triangles(mesh);
  const VertexTriangles vt = vertex_triangles(mesh);
  auto star = [&](Index v) { return around.tets.data() + around.indptr[v]; };
  auto star_end = [&](Index v) { return around.tets.data() + around.indptr[v + 1]; };

  std::vector<std::uint8_t> cur = mask;
  std::vector<std::int64_t> edges = nonmanifold_edges(mesh, cur);
  ChainReport report;
  report.nonmanifold_edges_before = std::int64_t(edges.size() / 2);
  std::int64_t best_count = report.nonmanifold_edges_before;
  std::vector<std::uint8_t> best = cur;
  std::vector<Index> ab;
  while (!edges.empty() && report.rounds < max_rounds) {
    ++report.rounds;
    for (std::size_t i = 0; i < edges.size(); i += 2) {
      const Index a = Index(edges[i]), b = Index(edges[i + 1]);
      ab.clear();
      std::set_intersection(star(a), star_end(a), star(b), star_end(b), std::back_inserter(ab));
      if (ab.empty()) continue;
      Index start = ab[0];
      for (const Index x : ab)
        if (sorted_tuple(tets, x) < sorted_tuple(tets, start)) start = x;
      const Ring ring = edge_ring(mesh, tf, start, a, b);
      std::vector<std::int64_t> on;
      for (std::size_t j = 0; j < ring.faces.size(); ++j)
        if (cur[ring.faces[j]]) on.push_back(std::int64_t(j));
      if (on.size() < 3) continue;  // already fixed by an earlier change this round
      const std::int64_t m = std::int64_t(ring.tets.size());
      // wedge between consecutive patch triangles on[j] and on[j + 1]: the
      // tetrahedra ring[on[j]] .. ring[on[j + 1] - 1] (cyclically if closed);
      // on an open ring the part through the hull is not a finite wedge
      struct Wedge {
        std::vector<Index> tets;
        Tuple key;
      };
      std::vector<Wedge> wedges;
      const std::size_t n_pairs = ring.closed ? on.size() : on.size() - 1;
      for (std::size_t j = 0; j < n_pairs; ++j) {
        const std::int64_t s = on[j], e = j + 1 < on.size() ? on[j + 1] : on[0] + m;
        Wedge w;
        for (std::int64_t q = s; q < e; ++q) w.tets.push_back(ring.tets[std::size_t(q % m)]);
        if (w.tets.empty()) continue;
        w.key = sorted_tuple(tets, w.tets[0]);
        for (const Index x : w.tets) w.key = std::min(w.key, sorted_tuple(tets, x));
        wedges.push_back(std::move(w));
      }
      // smallest wedge first (ties by vertex tuples, so the choice does not
      // depend on how the backend numbered its tetrahedra); the first whose
      // toggle leaves the neighbourhood without a new pinch or handle
      std::stable_sort(wedges.begin(), wedges.end(), [](const Wedge& x, const Wedge& y) {
        return x.tets.size() != y.tets.size() ? x.tets.size() < y.tets.size() : x.key < y.key;
      });
      for (const Wedge& w : wedges) {
        std::vector<std::int64_t> ids;
        for (const Index x : w.tets) ids.insert(ids.end(), tf.begin() + 4 * x, tf.begin() + 4 * x + 4);
        std::sort(ids.begin(), ids.end());
        std::vector<std::int64_t> flip;  // the triangles on an odd number of the wedge's tetrahedra
        for (std::size_t q = 0; q < ids.size();) {
          std::size_t r = q;
          while (r < ids.size() && ids[r] == ids[q]) ++r;
          if ((r - q) % 2 == 1) flip.push_back(ids[q]);
          q = r;
        }
        if (local_ok(mesh, vt, cur, flip, w.tets)) {
          for (const std::int64_t e : flip) cur[e] ^= 1;
          report.tetrahedra_toggled += std::int64_t(w.tets.size());
          break;
        }
      }
    }
    edges = nonmanifold_edges(mesh, cur);
    if (std::int64_t(edges.size() / 2) < best_count) {
      best_count = std::int64_t(edges.size() / 2);
      best = cur;
    }
  }
  report.nonmanifold_edges_after = best_count;
  mask = std::move(best);
  return report;
}

}  // namespace lexfilter
