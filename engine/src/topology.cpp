// Topology of an output triangle mesh, as lexfilter/reconstruction/_topology.py
// (its reference pass over the sorted directed-edge keys).
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include "lexfilter/closed.hpp"
#include "lexfilter/union_find.hpp"

namespace lexfilter {

namespace {

// union by rank (PackedDisjointSets), path halving: faces come in no spatial
// order, so short paths matter (a union by index made long chains)
struct UnionFind {
  PackedDisjointSets sets;
  explicit UnionFind(std::size_t n) : sets(n) {}
  std::int32_t find(std::int32_t x) { return sets.find(x); }
  void unite(std::int32_t a, std::int32_t b) {
    a = find(a);
    b = find(b);
    if (a != b) sets.link(a, b, -1);
  }
  void prefetch(std::int32_t x) const { sets.prefetch(x); }
};

// Python's floor division (genus of odd Euler characteristics, as today)
std::int64_t floor_div2(std::int64_t x) { return x >= 0 ? x / 2 : -((-x + 1) / 2); }

}  // namespace

Topology surface_topology(const std::int32_t* faces, std::size_t f) {
  Topology topo;
  topo.n_faces = std::int64_t(f);
  if (f == 0) {  // SurfaceTopology(0, ..., watertight=False, manifold=True, oriented=True)
    topo.two_manifold = true;
    return topo;
  }
  std::int64_t n = 0;
  for (std::size_t i = 0; i < 3 * f; ++i) n = std::max<std::int64_t>(n, faces[i] + 1);
  // directed edge d = 3 * face + k runs faces[d] -> the next corner of its face
  // (which of an edge's faces comes first does not change any measure)
  const std::size_t m = 3 * f;
  auto tail = [&](std::size_t d) { return std::int64_t(faces[d]); };
  auto head = [&](std::size_t d) {
    return std::int64_t(faces[d % 3 == 2 ? d - 2 : d + 1]);
  };
  // the directed edges grouped by undirected edge: a counting sort on the
  // smaller end, each entry (larger end << 32 | d), then each vertex's few
  // entries sorted in place (contiguous, no look-ups)
  std::vector<std::uint32_t> start(std::size_t(n) + 1, 0);
  for (std::size_t d = 0; d < m; ++d) ++start[std::min(tail(d), head(d)) + 1];
  for (std::int64_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<std::uint64_t> entry(m);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t d = 0; d < m; ++d) {
      const auto a = tail(d), b = head(d);
      entry[fill[std::min(a, b)]++] = (std::uint64_t(std::max(a, b)) << 32) | d;
    }
  }
  for (std::int64_t v = 0; v < n; ++v)
    for (std::uint32_t i = start[v] + 1; i < start[v + 1]; ++i) {
      const std::uint64_t x = entry[i];
      std::uint32_t j = i;
      for (; j > start[v] && entry[j - 1] > x; --j) entry[j] = entry[j - 1];
      entry[j] = x;
    }
  auto edge_of = [&](std::size_t i) { return std::size_t(entry[i] & 0xFFFFFFFFu); };
  auto same_edge = [&](std::size_t i, std::size_t j) {
    return (entry[i] >> 32) == (entry[j] >> 32);
  };

  UnionFind face_uf(f), corner_uf(3 * f), vert_uf{static_cast<std::size_t>(n)};
  std::vector<char> on_nm(n, 0), on_boundary(n, 0);
  std::vector<std::int32_t> edge_face;
  edge_face.reserve(m / 2);
  std::int64_t n_edges = 0, boundary = 0, nm_edges = 0;
  bool oriented = true;
  // faces are in no spatial order: the rows and union-find cells of the
  // entries some edges ahead are prefetched, so that their misses overlap
  constexpr std::size_t kAhead = 32;
  for (std::size_t s = 0, v = 0; s < m;) {
    while (start[v + 1] <= s) ++v;  // entries of smaller end v: up to start[v + 1]
    for (std::size_t i = s + kAhead; i < std::min(m, s + kAhead + 2); ++i) {  // groups of ~2
      const std::size_t d = edge_of(i), row = d - d % 3;
      __builtin_prefetch(faces + row);
      face_uf.prefetch(std::int32_t(d / 3));
      corner_uf.prefetch(std::int32_t(row));
    }
    std::size_t e = s + 1;
    while (e < start[v + 1] && same_edge(s, e)) ++e;
    const std::size_t c = e - s;
    const std::size_t d0 = edge_of(s);
    const std::size_t f0 = d0 / 3;
    edge_face.push_back(std::int32_t(f0));
    ++n_edges;
    const std::int64_t a = tail(d0), b = head(d0);
    for (std::size_t k = s + 1; k < e; ++k) face_uf.unite(f0, edge_of(k) / 3);
    if (c == 1) {
      ++boundary;
      on_boundary[a] = on_boundary[b] = 1;
      vert_uf.unite(a, b);
    } else if (c == 2) {
      const std::size_t d1 = edge_of(s + 1);
      const std::size_t f1 = d1 / 3;
      if (tail(d1) == a) oriented = false;  // both faces run the edge the same way
      for (std::int64_t v : {a, b}) {       // join the corners at both ends
        std::int64_t c0 = 3 * f0, c1 = 3 * f1;
        for (int j = 0; j < 3; ++j) {
          if (faces[3 * f0 + j] == v) c0 = 3 * f0 + j;
          if (faces[3 * f1 + j] == v) c1 = 3 * f1 + j;
        }
        corner_uf.unite(c0, c1);
      }
    } else {
      ++nm_edges;
      on_nm[a] = on_nm[b] = 1;
    }
    s = e;
  }
  std::vector<std::uint32_t>().swap(start);
  std::vector<std::int64_t> fans(n, 0);
  for (std::size_t x = 0; x < 3 * f; ++x) {
    if (x + kAhead < 3 * f) __builtin_prefetch(fans.data() + faces[x + kAhead]);
    if (corner_uf.find(x) == std::int64_t(x)) ++fans[faces[x]];
  }
  std::vector<std::int64_t> face_root(f);
  std::int64_t components = 0;
  for (std::size_t x = 0; x < f; ++x) {
    face_root[x] = face_uf.find(x);
    components += face_root[x] == std::int64_t(x);
  }
  std::int64_t loops = 0, used = 0, nm_vertices = 0;
  for (std::int64_t v = 0; v < n; ++v) {
    loops += on_boundary[v] && vert_uf.find(v) == v;
    used += fans[v] > 0;
    nm_vertices += fans[v] > 1 && !on_nm[v];
  }
  topo.n_edges = n_edges;
  topo.n_vertices = used;
  topo.boundary_edges = boundary;
  topo.non_manifold_edges = nm_edges;
  topo.non_manifold_vertices = nm_vertices;
  topo.connected_components = components;
  topo.euler_characteristic = used - n_edges + std::int64_t(f);
  topo.boundary_loops = loops;
  topo.watertight = boundary == 0;
  topo.two_manifold = nm_edges == 0 && nm_vertices == 0;
  topo.oriented = oriented;
  if (topo.watertight && topo.two_manifold && oriented) {
    if (components == 1) {
      topo.genus = floor_div2(2 - topo.euler_characteristic);
    } else {  // manifold: all faces at a vertex are in one component
      std::vector<std::int64_t> cnt(f, 0);  // V - E + F per root
      for (std::size_t x = 0; x < f; ++x) ++cnt[face_root[x]];
      for (auto x : edge_face) --cnt[face_root[x]];
      std::vector<char> seen(n, 0);
      for (std::size_t x = 0; x < f; ++x)
        for (int k = 0; k < 3; ++k) {
          const auto v = faces[3 * x + k];
          if (!seen[v]) {
            seen[v] = 1;
            ++cnt[face_root[x]];
          }
        }
      std::int64_t genus = 0;
      for (std::size_t x = 0; x < f; ++x)
        if (face_root[x] == std::int64_t(x)) genus += floor_div2(2 - cnt[x]);
      topo.genus = genus;
    }
  }
  return topo;
}

}  // namespace lexfilter
