// Topology of an output triangle mesh, as lexfilter/reconstruction/_topology.py.
//
// The edge table comes from a counting sort of the corners around each
// vertex. Every corner (face i, position k) of vertex u is listed under u
// with the face's next and previous vertices and the directed edge leaving u
// in that face (nx, pv, d with d = k * f + i). An edge (u, w) is one group
// of the 2 deg(u) "slots" (corner, side) at u whose partner is w: each face
// on the edge gives exactly one slot at each end, so a group's size is the
// number of faces on the edge. Around u the corners joined across two-face
// edges form the fans; edges are counted, and their faces united, at their
// smaller end, in increasing (u, w) -- the order of the sorted edge keys. The
// directed edge with the smallest d of an edge gives edge_face.
//
// The sort has two levels so that no pass writes at random into a big
// array: corners are first scattered into buckets of 2^10 consecutive
// vertices (about n / 1024 sequential write streams), then each bucket is
// sorted by vertex in a small buffer that stays in cache. Only the face
// union-find (and, for boundary edges, the vertex one) touches memory at
// random; the face unions are queued and run in blocks whose loads are
// issued first.
#include "lexfilter/topology.hpp"

#include <algorithm>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

#include "lexfilter/errors.hpp"
#include "lexfilter/large_array.hpp"

namespace lexfilter {

namespace {

constexpr int kBucketBits = 10;    // vertices per bucket: 2^kBucketBits
constexpr std::size_t kBlock = 1024;  // queued face unions

// Python's floor division (the genus of an odd Euler characteristic, as today)
std::int64_t floor_div2(std::int64_t x) { return x >= 0 ? x / 2 : -((-x + 1) / 2); }

template <class T>
struct Corner {
  T u, nx, pv, d;
};

template <class T>
struct Around {  // a corner as seen from its vertex
  T nx, pv, d;
};

// Face of directed edge d = k * f + face.
template <class T>
inline T face_of(T d, T f) {
  d = d >= f ? d - f : d;
  return d >= f ? d - f : d;
}

// The directed edge before d in its face (k - 1 mod 3).
template <class T>
inline T previous(T d, T f) {
  return d < f ? d + 2 * f : d - f;
}

// Unite the sets of x and y: Rem's algorithm with splicing. p[x] <= x
// always, so a root is the smallest element of its set.
template <class T>
inline void rem(T* p, T x, T y) {
  while (p[x] != p[y]) {
    if (p[x] > p[y]) {
      if (x == p[x]) {
        p[x] = p[y];
        return;
      }
      const T z = p[x];
      p[x] = p[y];
      x = z;
    } else {
      if (y == p[y]) {
        p[y] = p[x];
        return;
      }
      const T z = p[y];
      p[y] = p[x];
      y = z;
    }
  }
}

// Run cnt queued unions; their parents and grandparents are loaded first
// (independent loads: many cache misses in flight).
template <class T>
void flush_unions(T* parent, const T* bu, const T* bv, T* pu, T* pv, std::size_t cnt) {
  for (std::size_t j = 0; j < cnt; ++j) {
    pu[j] = parent[bu[j]];
    pv[j] = parent[bv[j]];
  }
  for (std::size_t j = 0; j < cnt; ++j) {
    pu[j] = parent[pu[j]];
    pv[j] = parent[pv[j]];
  }
  for (std::size_t j = 0; j < cnt; ++j) rem(parent, bu[j], bv[j]);
}

// Path-halving union-find of the edge-sort pass.
struct UnionFind {
  std::vector<std::int64_t> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::int64_t find(std::int64_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  }
  void unite(std::int64_t a, std::int64_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[b] = a;
  }
};

// Sum over components of (2 - chi) / 2; a vertex counts in the component of
// one of its faces (on a manifold all its faces are in one component).
template <class I>
std::int64_t genus_by_component(const I* faces, std::size_t f, const SurfaceAnalysis& a) {
  std::vector<std::int64_t> cnt(f, 0);  // V - E + F per root
  for (std::size_t x = 0; x < f; ++x) ++cnt[a.face_root[x]];
  for (auto x : a.edge_face) --cnt[a.face_root[x]];
  std::vector<char> seen(std::size_t(a.n), 0);
  for (std::size_t x = 0; x < f; ++x)
    for (int k = 0; k < 3; ++k) {
      const auto v = faces[3 * x + k];
      if (!seen[v]) {
        seen[v] = 1;
        ++cnt[a.face_root[x]];
      }
    }
  std::int64_t genus = 0;
  for (std::size_t x = 0; x < f; ++x)
    if (a.face_root[x] == std::int64_t(x)) genus += floor_div2(2 - cnt[x]);
  return genus;
}

template <class I>
void fill_topology(const I* faces, std::size_t f, const SurfaceAnalysis& a, Topology& topo) {
  std::int64_t nm_vertices = 0;
  for (std::size_t v = 0; v < a.fans.size(); ++v) nm_vertices += a.fans[v] > 1 && !a.on_nm[v];
  topo.n_faces = std::int64_t(f);
  topo.n_edges = a.n_edges;
  topo.n_vertices = a.n_used;
  topo.boundary_edges = a.boundary;
  topo.non_manifold_edges = std::int64_t(a.nm_keys.size());
  topo.non_manifold_vertices = nm_vertices;
  topo.connected_components = a.components;
  topo.euler_characteristic = a.n_used - a.n_edges + std::int64_t(f);
  topo.boundary_loops = a.loops;
  topo.watertight = a.boundary == 0;
  topo.two_manifold = a.nm_keys.empty() && nm_vertices == 0;
  topo.oriented = a.oriented;
  topo.genus = -1;
  if (topo.watertight && topo.two_manifold && topo.oriented)
    topo.genus = a.components == 1 ? floor_div2(2 - topo.euler_characteristic)
                                   : genus_by_component(faces, f, a);
}

// --------------------------------------------------------------------------
// the pass over the directed edges sorted by key min * n + max (stable), for
// faces that repeat a vertex: their corners follow its rules

template <class I>
SurfaceAnalysis analyse_by_edge_sort(const I* faces, std::size_t f, std::int64_t n) {
  SurfaceAnalysis out;
  out.n = n;
  const std::size_t m = 3 * f;
  auto tail = [&](std::size_t d) { return std::int64_t(faces[3 * (d % f) + d / f]); };
  auto head = [&](std::size_t d) { return std::int64_t(faces[3 * (d % f) + (d / f + 1) % 3]); };
  // the order of a stable argsort of the keys: a counting sort by the
  // smaller end, then each vertex's few edges by (key, d)
  std::vector<std::int64_t> start(std::size_t(n) + 1, 0);
  for (std::size_t d = 0; d < m; ++d) ++start[std::min(tail(d), head(d)) + 1];
  for (std::int64_t v = 0; v < n; ++v) start[v + 1] += start[v];
  std::vector<std::int64_t> order(m), key(m);
  {
    std::vector<std::int64_t> fill(start.begin(), start.end() - 1);
    for (std::size_t d = 0; d < m; ++d) order[fill[std::min(tail(d), head(d))]++] = std::int64_t(d);
  }
  for (std::size_t d = 0; d < m; ++d) {
    const auto a = tail(d), b = head(d);
    key[d] = std::min(a, b) * n + std::max(a, b);
  }
  for (std::int64_t v = 0; v < n; ++v)
    for (std::int64_t i = start[v] + 1; i < start[v + 1]; ++i) {
      const std::int64_t d = order[i];
      std::int64_t j = i;
      for (; j > start[v] && key[order[j - 1]] > key[d]; --j) order[j] = order[j - 1];
      order[j] = d;
    }
  std::vector<std::int64_t>().swap(start);

  UnionFind face_uf(f), corner_uf(3 * f), vert_uf{static_cast<std::size_t>(n)};
  out.on_nm.assign(std::size_t(n), 0);
  std::vector<char> on_boundary(n, 0);
  out.edge_face.reserve(m);
  for (std::size_t s = 0; s < m;) {
    std::size_t e = s + 1;
    while (e < m && key[order[e]] == key[order[s]]) ++e;
    const std::size_t c = e - s;
    const std::size_t d0 = order[s];
    const std::size_t f0 = d0 % f;
    out.edge_face.push_back(std::int64_t(f0));
    ++out.n_edges;
    const std::int64_t a = tail(d0), b = head(d0);
    for (std::size_t k = s + 1; k < e; ++k) face_uf.unite(f0, order[k] % f);
    if (c == 1) {
      ++out.boundary;
      on_boundary[a] = on_boundary[b] = 1;
      vert_uf.unite(a, b);
    } else if (c == 2) {
      const std::size_t d1 = order[s + 1];
      const std::size_t f1 = d1 % f;
      if (tail(d1) == a) out.oriented = false;  // both faces run the edge the same way
      for (std::int64_t v : {a, b}) {           // join the corners at both ends
        std::int64_t c0 = 3 * f0, c1 = 3 * f1;
        for (int j = 0; j < 3; ++j) {
          if (faces[3 * f0 + j] == v) c0 = 3 * f0 + j;
          if (faces[3 * f1 + j] == v) c1 = 3 * f1 + j;
        }
        corner_uf.unite(c0, c1);
      }
    } else {
      out.nm_keys.push_back(key[d0]);
      out.on_nm[a] = out.on_nm[b] = 1;
    }
    s = e;
  }
  out.fans.assign(std::size_t(n), 0);
  for (std::size_t x = 0; x < 3 * f; ++x)
    if (corner_uf.find(x) == std::int64_t(x)) ++out.fans[faces[x]];
  out.face_root.resize(f);
  out.components = 0;
  for (std::size_t x = 0; x < f; ++x) {
    out.face_root[x] = face_uf.find(x);
    out.components += out.face_root[x] == std::int64_t(x);
  }
  out.loops = 0;
  for (std::int64_t v = 0; v < n; ++v) {
    out.loops += on_boundary[v] && vert_uf.find(v) == v;
    out.n_used += out.fans[v] > 0;
  }
  return out;
}

// --------------------------------------------------------------------------
// the counting sort of corners by vertex

// cstart[b + 1] += corners in bucket b; false at a face that repeats a vertex
template <class I>
bool count_buckets(const I* faces, std::size_t f, std::int64_t* cstart) {
  for (std::size_t i = 0; i < f; ++i) {
    const I a = faces[3 * i], b = faces[3 * i + 1], c = faces[3 * i + 2];
    if (a == b || b == c || a == c) return false;
    ++cstart[(std::int64_t(a) >> kBucketBits) + 1];
    ++cstart[(std::int64_t(b) >> kBucketBits) + 1];
    ++cstart[(std::int64_t(c) >> kBucketBits) + 1];
  }
  return true;
}

// Prefix sums of cstart; corners grouped by bucket of their vertex. Returns
// the largest bucket.
template <class I, class T>
std::int64_t scatter_buckets(const I* faces, std::size_t f, std::int64_t* cstart,
                             std::size_t nb, Corner<T>* tmp) {
  std::vector<std::int64_t> fill(nb);
  std::int64_t big = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    big = std::max(big, cstart[b + 1]);
    cstart[b + 1] += cstart[b];
    fill[b] = cstart[b];
  }
  const T ft = T(f);
  for (std::size_t i = 0; i < f; ++i) {
    const I* r = faces + 3 * i;
    for (int k = 0; k < 3; ++k) {
      const T v = T(r[k]);
      const std::int64_t p = fill[std::int64_t(v) >> kBucketBits]++;
      tmp[p] = Corner<T>{v, T(r[(k + 1) % 3]), T(r[(k + 2) % 3]), T(k * ft + T(i))};
    }
  }
  return big;
}

// The pass over the vertices (see the top of the file); unites the faces
// only if `unite`. face_parent (f) and vert_parent (n) come in as singletons.
template <class T>
void vertex_pass(const Corner<T>* tmp, const std::int64_t* cstart, std::size_t nbuckets,
                 std::int64_t big, std::int64_t n, T f, T* face_parent, T* vert_parent,
                 std::vector<std::uint8_t>& on_boundary, bool unite, SurfaceAnalysis& out) {
  const std::int64_t width = std::int64_t(1) << kBucketBits;
  std::vector<std::int64_t> start(width + 1), fill(width);
  std::vector<Around<T>> rec(std::size_t(std::max<std::int64_t>(big, 1)));
  std::size_t cap = 16;
  std::vector<std::int64_t> nx(cap), pv(cap), sig(cap), rank(cap), local(cap), slot(2 * cap);
  std::vector<T> bu(kBlock), bv(kBlock), qu(kBlock), qv(kBlock);
  std::size_t nb = 0;
  std::int64_t* fans = out.fans.data();
  std::uint8_t* on_nm = out.on_nm.data();
  std::vector<std::int64_t>& edge_face = out.edge_face;  // reserved, filled in order
  std::vector<std::int64_t> ef(cap);  // one vertex's edges, by rank
  for (std::size_t b = 0; b < nbuckets; ++b) {
    // this bucket's corners by vertex, in a buffer that stays in cache
    const std::int64_t base = std::int64_t(b) << kBucketBits;
    const std::int64_t nv = std::min(width, n - base);
    std::fill(start.begin(), start.begin() + nv + 1, 0);
    const std::int64_t q0 = cstart[b], q1 = cstart[b + 1];
    for (std::int64_t q = q0; q < q1; ++q) ++start[std::int64_t(tmp[q].u) - base + 1];
    for (std::int64_t x = 0; x < nv; ++x) {
      start[x + 1] += start[x];
      fill[x] = start[x];
    }
    for (std::int64_t q = q0; q < q1; ++q) {
      const std::int64_t p = fill[std::int64_t(tmp[q].u) - base]++;
      rec[p] = Around<T>{tmp[q].nx, tmp[q].pv, tmp[q].d};
    }
    for (std::int64_t lu = 0; lu < nv; ++lu) {
      const std::int64_t u = base + lu;
      const std::int64_t p0 = start[lu];
      const std::size_t deg = std::size_t(start[lu + 1] - p0);
      if (deg == 0) continue;
      if (deg > cap) {
        cap = 2 * deg;
        for (auto* v : {&nx, &pv, &sig, &rank, &local, &ef}) v->resize(cap);
        slot.resize(2 * cap);
      }
      ++out.n_used;
      if (nb + 2 * deg > bu.size()) {  // room for this vertex's unions (< 2 deg)
        if (unite) flush_unions(face_parent, bu.data(), bv.data(), qu.data(), qv.data(), nb);
        nb = 0;
        if (2 * deg > bu.size())
          for (auto* v : {&bu, &bv, &qu, &qv}) v->resize(2 * deg);
      }
      const Around<T>* around = rec.data() + p0;
      for (std::size_t j = 0; j < deg; ++j) {
        nx[j] = around[j].nx;
        pv[j] = around[j].pv;
      }
      // fast path, a manifold vertex of an oriented surface without boundary:
      // every partner is once the next vertex of a corner and once the
      // previous one. Checked without branches (deg is small): each next
      // vertex is once among the previous ones, and the corner across, sig,
      // is a permutation.
      bool ok = true;
      for (std::size_t j = 0; j < deg; ++j) {
        const std::int64_t w = nx[j];
        std::int64_t a = 0, sg = 0, r = 0;
        for (std::size_t j2 = 0; j2 < deg; ++j2) {
          const bool hit = pv[j2] == w;
          a += hit;
          sg = hit ? std::int64_t(j2) : sg;
          r += (nx[j2] > u) & (nx[j2] < w);
        }
        sig[j] = sg;   // the corner across edge (u, w)
        rank[j] = r;   // edge (u, w) among those with w > u, by w
        ok &= a == 1;
        local[j] = 0;
      }
      for (std::size_t j = 0; j < deg; ++j) ++local[sig[j]];
      for (std::size_t j = 0; j < deg; ++j) ok &= local[j] == 1;
      if (ok) {
        std::int64_t nfan = 0;
        for (std::size_t j = 0; j < deg; ++j) {  // the fans are the cycles of sig
          if (local[j] != 1) continue;
          ++nfan;
          std::int64_t x = std::int64_t(j);
          while (local[x] == 1) {
            local[x] = 0;
            x = sig[x];
          }
        }
        fans[lu + base] = nfan;
        std::int64_t ne = 0;
        for (std::size_t j = 0; j < deg; ++j) {
          if (nx[j] <= u) continue;
          const T d0 = around[j].d;                      // u -> w
          const T d1 = previous(around[sig[j]].d, f);  // w -> u
          const T i0 = face_of(d0, f), i1 = face_of(d1, f);
          ef[rank[j]] = d0 < d1 ? i0 : i1;
          bu[nb] = i0;
          bv[nb] = i1;
          ++nb;
          ++ne;
        }
        edge_face.insert(edge_face.end(), ef.begin(), ef.begin() + ne);
        continue;
      }
      // general case: the slots sorted by (partner, 2 * corner + side),
      // side 0 for u -> partner
      int sh = 1;
      while ((std::size_t(1) << sh) < 2 * deg) ++sh;
      const std::int64_t mask = (std::int64_t(1) << sh) - 1;
      std::size_t ns = 0;
      for (std::size_t j = 0; j < deg; ++j) {
        local[j] = -1;
        for (int t = 0; t < 2; ++t) {
          const std::int64_t x = ((t == 0 ? nx[j] : pv[j]) << sh) + 2 * std::int64_t(j) + t;
          std::size_t q = ns;
          while (q > 0 && slot[q - 1] > x) {
            slot[q] = slot[q - 1];
            --q;
          }
          slot[q] = x;
          ++ns;
        }
      }
      std::int64_t nfan = std::int64_t(deg);
      bool bnd = false, nm = false;
      for (std::size_t s = 0; s < ns;) {
        const std::int64_t w = slot[s] >> sh;
        std::size_t e = s + 1;
        while (e < ns && (slot[e] >> sh) == w) ++e;
        const std::size_t c = e - s;
        if (c == 1) {
          bnd = true;
        } else if (c == 2) {  // join the two corners across the edge
          std::int64_t j0 = (slot[s] & mask) >> 1, j1 = (slot[s + 1] & mask) >> 1;
          while (local[j0] >= 0) j0 = local[j0];
          while (local[j1] >= 0) j1 = local[j1];
          if (j0 != j1) {
            local[j1] = j0;
            --nfan;
          }
        } else {
          nm = true;
        }
        if (w > u) {  // edge (u, w), counted at its smaller end
          // edge_face: the face of its first directed edge d = k * f + face
          T first_d = T(-1), first_f = 0;
          const T f0 = face_of(around[(slot[s] & mask) >> 1].d, f);
          for (std::size_t q = s; q < e; ++q) {
            const std::int64_t r = slot[q] & mask;
            T d = around[r >> 1].d;
            if (r & 1) d = previous(d, f);  // the face runs w -> u: its edge starts a corner back
            const T i = face_of(d, f);
            if (first_d < 0 || d < first_d) {
              first_d = d;
              first_f = i;
            }
            if (q > s) {
              bu[nb] = f0;
              bv[nb] = i;
              ++nb;
            }
          }
          edge_face.push_back(first_f);
          if (c == 1) {
            ++out.boundary;
            rem(vert_parent, T(u), T(w));
            on_boundary[w] = 1;
          } else if (c == 2) {
            if ((slot[s] & 1) == (slot[s + 1] & 1))
              out.oriented = false;  // both faces run the edge the same way
          } else {
            out.nm_keys.push_back(u * n + w);
          }
        }
        s = e;
      }
      fans[u] = nfan;
      if (bnd) on_boundary[u] = 1;
      if (nm) on_nm[u] = 1;
    }
  }
  if (unite) flush_unions(face_parent, bu.data(), bv.data(), qu.data(), qv.data(), nb);
  out.n_edges = std::int64_t(edge_face.size());
}

template <class I, class T>
SurfaceAnalysis analyse_counting(const I* faces, std::size_t f, std::int64_t n,
                                 std::vector<std::int64_t>&& cstart, bool components) {
  SurfaceAnalysis out;
  out.n = n;
  const std::size_t nbuckets = cstart.size() - 1;
  LargeArray<Corner<T>> tmp(3 * f);
  const std::int64_t big = scatter_buckets(faces, f, cstart.data(), nbuckets, tmp.data());
  LargeArray<T> face_parent(components ? f : 1);
  if (components) std::iota(face_parent.data(), face_parent.data() + f, T(0));
  LargeArray<T> vert_parent{static_cast<std::size_t>(n)};
  std::iota(vert_parent.data(), vert_parent.data() + n, T(0));
  std::vector<std::uint8_t> on_boundary(std::size_t(n), 0);
  out.fans.assign(std::size_t(n), 0);
  out.on_nm.assign(std::size_t(n), 0);
  out.edge_face.reserve(3 * f);
  vertex_pass(tmp.data(), cstart.data(), nbuckets, big, n, T(f), face_parent.data(),
              vert_parent.data(), on_boundary, components, out);
  if (components) {
    // the smallest face of each component: p[x] <= x, so p's root is known
    out.face_root.resize(f);
    out.components = 0;
    for (std::size_t x = 0; x < f; ++x) {
      const std::size_t p = std::size_t(face_parent[x]);
      if (p < x) {
        out.face_root[x] = out.face_root[p];
      } else {
        out.face_root[x] = std::int64_t(x);
        ++out.components;
      }
    }
    out.loops = 0;
    for (std::int64_t v = 0; v < n; ++v) out.loops += on_boundary[v] && vert_parent[v] == T(v);
  }
  return out;
}

// analyse for vertex numbers below n
template <class I>
SurfaceAnalysis analyse_numbered(const I* faces, std::size_t f, std::int64_t n, bool components) {
  std::vector<std::int64_t> cstart(std::size_t(((n - 1) >> kBucketBits) + 2), 0);
  if (!count_buckets(faces, f, cstart.data())) return analyse_by_edge_sort(faces, f, n);
  if (std::max<std::int64_t>(n, 3 * std::int64_t(f)) < std::numeric_limits<std::int32_t>::max())
    return analyse_counting<I, std::int32_t>(faces, f, n, std::move(cstart), components);
  return analyse_counting<I, std::int64_t>(faces, f, n, std::move(cstart), components);
}

// The analysis, and with `topo` also the counts (on the faces it ran on:
// renumbered ones for a sparse patch).
template <class I>
SurfaceAnalysis analyse(const I* faces, std::size_t f, bool components, Topology* topo) {
  if (f == 0) {  // SurfaceTopology(0, ..., watertight=False, manifold=True, oriented=True)
    if (topo) {
      *topo = Topology{};
      topo->two_manifold = true;
    }
    return {};
  }
  std::int64_t n = 0;
  for (std::size_t i = 0; i < 3 * f; ++i) {
    if (faces[i] < 0) throw InvalidInputError("`faces` has a negative vertex index");
    n = std::max<std::int64_t>(n, std::int64_t(faces[i]) + 1);
  }
  if (n > 24 * std::int64_t(f) + 1024) {
    // a small patch of a big mesh: its vertices numbered 0.. first (a
    // monotone relabelling keeps every order), so the work is O(f log f)
    std::vector<std::int64_t> used(faces, faces + 3 * f);
    std::sort(used.begin(), used.end());
    used.erase(std::unique(used.begin(), used.end()), used.end());
    std::vector<std::int64_t> compact(3 * f);
    for (std::size_t i = 0; i < 3 * f; ++i)
      compact[i] = std::lower_bound(used.begin(), used.end(), std::int64_t(faces[i])) - used.begin();
    const std::int64_t nu = std::int64_t(used.size());
    SurfaceAnalysis a = analyse_numbered(compact.data(), f, nu, components || topo);
    if (topo) fill_topology(compact.data(), f, a, *topo);
    for (auto& k : a.nm_keys) k = used[k / nu] * n + used[k % nu];
    a.vertices = std::move(used);
    a.n = n;
    return a;
  }
  SurfaceAnalysis a = analyse_numbered(faces, f, n, components || topo);
  if (topo) fill_topology(faces, f, a, *topo);
  return a;
}

}  // namespace

SurfaceAnalysis analyse_surface(const std::int64_t* faces, std::size_t m, bool components) {
  return analyse(faces, m, components, nullptr);
}
SurfaceAnalysis analyse_surface(const std::int32_t* faces, std::size_t m, bool components) {
  return analyse(faces, m, components, nullptr);
}

Topology surface_topology(const std::int64_t* faces, std::size_t m) {
  Topology topo;
  analyse(faces, m, true, &topo);
  return topo;
}
Topology surface_topology(const std::int32_t* faces, std::size_t m) {
  Topology topo;
  analyse(faces, m, true, &topo);
  return topo;
}

Pinches pinches_of(const SurfaceAnalysis& a) {
  Pinches p;
  p.edges.reserve(2 * a.nm_keys.size());
  for (auto k : a.nm_keys) {
    p.edges.push_back(k / a.n);
    p.edges.push_back(k % a.n);
  }
  for (std::size_t v = 0; v < a.fans.size(); ++v)
    if (a.fans[v] > 1 && !a.on_nm[v])
      p.vertices.push_back(a.vertices.empty() ? std::int64_t(v) : a.vertices[v]);
  return p;
}

Pinches pinches(const std::int64_t* faces, std::size_t m) {
  return pinches_of(analyse(faces, m, false, nullptr));
}
Pinches pinches(const std::int32_t* faces, std::size_t m) {
  return pinches_of(analyse(faces, m, false, nullptr));
}

}  // namespace lexfilter
