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
// union-find touches memory at random; the face unions are queued and run in
// blocks whose loads are issued first. The boundary loops are a union-find
// over the boundary edges' ends alone, afterwards.
//
// With several threads, chunks of faces are counted and scattered at once
// (each chunk's corners of a bucket after the previous chunk's: the order of
// one thread), ranges of buckets run the vertex pass at once (their counts,
// lists and boundary edges joined in vertex order afterwards) and unite
// faces in one shared forest (a compare-and-swap links roots). The counts
// alone (surface_topology) skip the per-vertex and per-edge arrays.
#include "lexfilter/topology.hpp"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

#include "lexfilter/errors.hpp"
#include "lexfilter/large_array.hpp"
#include "lexfilter/threads.hpp"
#include "parallel.hpp"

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

// Unite the sets of x and y in a forest where p[x] <= x always (so a root
// is the smallest element of its set): the larger root is linked under the
// smaller one, and paths are halved on the way up. With `shared`, other
// threads unite in the same forest at the same time: the link is a
// compare-and-swap on the root (it fails only when that root was linked
// meanwhile: the roots are looked up again), and a halving store writes an
// ancestor, which stays valid whatever the other threads store. The
// partition, and so each set's smallest element, does not depend on the
// order of the unions nor on the threads.
template <class T>
inline T find_root(std::atomic<T>* p, T x) {
  for (;;) {
    const T q = p[x].load(std::memory_order_relaxed);
    if (q == x) return x;
    const T g = p[q].load(std::memory_order_relaxed);
    if (g == q) return q;
    p[x].store(g, std::memory_order_relaxed);
    x = g;
  }
}

template <class T>
inline void unite(std::atomic<T>* p, T x, T y, bool shared) {
  for (;;) {
    x = find_root(p, x);
    y = find_root(p, y);
    if (x == y) return;
    if (x < y) std::swap(x, y);
    if (!shared) {
      p[x].store(y, std::memory_order_relaxed);
      return;
    }
    T root = x;
    if (p[x].compare_exchange_weak(root, y, std::memory_order_relaxed)) return;
  }
}

// Run cnt queued unions; their parents and grandparents are loaded first
// (independent loads: many cache misses in flight).
template <class T>
void flush_unions(std::atomic<T>* parent, const T* bu, const T* bv, T* pu, T* pv,
                  std::size_t cnt, bool shared) {
  for (std::size_t j = 0; j < cnt; ++j) {
    pu[j] = parent[bu[j]].load(std::memory_order_relaxed);
    pv[j] = parent[bv[j]].load(std::memory_order_relaxed);
  }
  for (std::size_t j = 0; j < cnt; ++j) {
    pu[j] = parent[pu[j]].load(std::memory_order_relaxed);
    pv[j] = parent[pv[j]].load(std::memory_order_relaxed);
  }
  for (std::size_t j = 0; j < cnt; ++j) unite(parent, bu[j], bv[j], shared);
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

// Sum over components of (2 - chi) / 2 on a closed 2-manifold: every edge
// is in two faces of one component, so a component of F faces has 3 F / 2
// edges (F is even). A vertex counts in the component of one of its faces
// (on a manifold all its faces are in one component).
template <class I>
std::int64_t genus_by_component(const I* faces, std::size_t f, const SurfaceAnalysis& a) {
  std::vector<std::int64_t> cnt(f, 0);  // 2 (V - E + F) = 2 V - F per root
  for (std::size_t x = 0; x < f; ++x) --cnt[a.face_root[x]];
  std::vector<char> seen(std::size_t(a.n), 0);
  for (std::size_t x = 0; x < f; ++x)
    for (int k = 0; k < 3; ++k) {
      const auto v = faces[3 * x + k];
      if (!seen[v]) {
        seen[v] = 1;
        cnt[a.face_root[x]] += 2;
      }
    }
  std::int64_t genus = 0;
  for (std::size_t x = 0; x < f; ++x)
    if (a.face_root[x] == std::int64_t(x)) genus += floor_div2(2 - cnt[x] / 2);
  return genus;
}

template <class I>
void fill_topology(const I* faces, std::size_t f, const SurfaceAnalysis& a, Topology& topo) {
  topo.n_faces = std::int64_t(f);
  topo.n_edges = a.n_edges;
  topo.n_vertices = a.n_used;
  topo.boundary_edges = a.boundary;
  topo.non_manifold_edges = std::int64_t(a.nm_keys.size());
  topo.non_manifold_vertices = a.nm_vertices;
  topo.connected_components = a.components;
  topo.euler_characteristic = a.n_used - a.n_edges + std::int64_t(f);
  topo.boundary_loops = a.loops;
  topo.watertight = a.boundary == 0;
  topo.two_manifold = a.nm_keys.empty() && a.nm_vertices == 0;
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
    out.nm_vertices += out.fans[v] > 1 && !out.on_nm[v];
  }
  return out;
}

// --------------------------------------------------------------------------
// the counting sort of corners by vertex

// What a caller needs besides the counts.
struct Wants {
  bool components = false;  // the face union-find: components, loops
  bool face_root = false;   // face_root even for a single component
  bool per_vertex = false;  // fans, on_nm
  bool edge_face = false;
};

// Chunks of faces for the passes over them: several per thread, so that a
// thread the machine stalls holds up no more than a small share.
inline std::size_t chunk_count(int threads) {
  return threads > 1 ? 4 * std::size_t(threads) : 1;
}

// The faces of chunk c of `chunks` (contiguous, nearly equal): [lo, hi).
inline std::size_t chunk_begin(std::size_t f, std::size_t chunks, std::size_t c) {
  return f / chunks * c + std::min(c, f % chunks);
}

// cnt[b] += corners of faces [lo, hi) in bucket b; false at a face that
// repeats a vertex
template <class I>
bool count_buckets(const I* faces, std::size_t lo, std::size_t hi, std::int64_t* cnt) {
  for (std::size_t i = lo; i < hi; ++i) {
    const I a = faces[3 * i], b = faces[3 * i + 1], c = faces[3 * i + 2];
    if (a == b || b == c || a == c) return false;
    ++cnt[std::int64_t(a) >> kBucketBits];
    ++cnt[std::int64_t(b) >> kBucketBits];
    ++cnt[std::int64_t(c) >> kBucketBits];
  }
  return true;
}

// The corners of faces [lo, hi) into their buckets; fill[b]: where the
// next one of bucket b goes.
template <class I, class T>
void scatter_buckets(const I* faces, std::size_t f, std::size_t lo, std::size_t hi,
                     std::int64_t* fill, Corner<T>* tmp) {
  const T ft = T(f);
  for (std::size_t i = lo; i < hi; ++i) {
    const I* r = faces + 3 * i;
    for (int k = 0; k < 3; ++k) {
      const T v = T(r[k]);
      const std::int64_t p = fill[std::int64_t(v) >> kBucketBits]++;
      tmp[p] = Corner<T>{v, T(r[(k + 1) % 3]), T(r[(k + 2) % 3]), T(k * ft + T(i))};
    }
  }
}

// What one range of buckets finds; the ranges' parts follow each other in
// vertex order.
struct RangeOut {
  std::int64_t n_used = 0, n_edges = 0, boundary = 0, nm_vertices = 0;
  bool oriented = true;
  std::vector<std::int64_t> nm_keys, edge_face;
  std::vector<std::int64_t> bnd;  // the boundary edges' ends (u, w), u < w, in turn
};

// The pass over the vertices of buckets [b0, b1) (see the top of the file):
// writes fans and on_nm of these vertices only (when asked for) and unites
// faces in face_parent (when not null; `shared` when other ranges unite in
// it at the same time); lists edge_face with kEdgeFace.
template <bool kEdgeFace, class T>
void vertex_pass(const Corner<T>* tmp, const std::int64_t* cstart, std::size_t b0,
                 std::size_t b1, std::int64_t n, T f, std::atomic<T>* face_parent, bool shared,
                 std::int64_t* fans, std::uint8_t* on_nm, RangeOut& out) {
  const std::int64_t width = std::int64_t(1) << kBucketBits;
  std::int64_t big = 1;
  for (std::size_t b = b0; b < b1; ++b) big = std::max(big, cstart[b + 1] - cstart[b]);
  std::vector<std::int64_t> start(width + 1), fill(width);
  std::vector<Around<T>> rec(static_cast<std::size_t>(big));
  std::size_t cap = 16;
  std::vector<std::int64_t> nx(cap), pv(cap), sig(cap), rank(cap), local(cap), slot(2 * cap);
  const bool unite_faces = face_parent != nullptr;
  std::vector<T> bu(kBlock), bv(kBlock), qu(kBlock), qv(kBlock);
  std::size_t nb = 0;
  std::vector<std::int64_t> ef(cap);  // one vertex's edges, by rank
  for (std::size_t b = b0; b < b1; ++b) {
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
        if (unite_faces)
          flush_unions(face_parent, bu.data(), bv.data(), qu.data(), qv.data(), nb, shared);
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
          if (kEdgeFace) r += (nx[j2] > u) & (nx[j2] < w);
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
        if (fans) fans[u] = nfan;
        out.nm_vertices += nfan > 1;  // every edge at u is in two faces
        std::int64_t ne = 0;
        for (std::size_t j = 0; j < deg; ++j) {
          if (nx[j] <= u) continue;
          const T d0 = around[j].d;                      // u -> w
          const T d1 = previous(around[sig[j]].d, f);  // w -> u
          const T i0 = face_of(d0, f), i1 = face_of(d1, f);
          if (kEdgeFace) ef[rank[j]] = d0 < d1 ? i0 : i1;
          bu[nb] = i0;
          bv[nb] = i1;
          nb += unite_faces;
          ++ne;
        }
        out.n_edges += ne;
        if (kEdgeFace) out.edge_face.insert(out.edge_face.end(), ef.begin(), ef.begin() + ne);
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
      bool nm = false;
      for (std::size_t s = 0; s < ns;) {
        const std::int64_t w = slot[s] >> sh;
        std::size_t e = s + 1;
        while (e < ns && (slot[e] >> sh) == w) ++e;
        const std::size_t c = e - s;
        if (c == 2) {  // join the two corners across the edge
          std::int64_t j0 = (slot[s] & mask) >> 1, j1 = (slot[s + 1] & mask) >> 1;
          while (local[j0] >= 0) j0 = local[j0];
          while (local[j1] >= 0) j1 = local[j1];
          if (j0 != j1) {
            local[j1] = j0;
            --nfan;
          }
        } else if (c > 2) {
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
            if (q > s && unite_faces) {
              bu[nb] = f0;
              bv[nb] = i;
              ++nb;
            }
          }
          ++out.n_edges;
          if (kEdgeFace) out.edge_face.push_back(first_f);
          if (c == 1) {
            ++out.boundary;
            out.bnd.push_back(u);
            out.bnd.push_back(w);
          } else if (c == 2) {
            if ((slot[s] & 1) == (slot[s + 1] & 1))
              out.oriented = false;  // both faces run the edge the same way
          } else {
            out.nm_keys.push_back(u * n + w);
          }
        }
        s = e;
      }
      if (fans) fans[u] = nfan;
      if (nm && on_nm) on_nm[u] = 1;
      out.nm_vertices += nfan > 1 && !nm;
    }
  }
  if (unite_faces)
    flush_unions(face_parent, bu.data(), bv.data(), qu.data(), qv.data(), nb, shared);
}

// Boundary components: a union-find over the boundary edges' ends (`ends`:
// the ends of each edge in turn), numbered among themselves.
std::int64_t boundary_loops(const std::vector<std::int64_t>& ends) {
  std::vector<std::int64_t> v(ends);
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  UnionFind uf(v.size());
  auto at = [&](std::int64_t x) { return std::lower_bound(v.begin(), v.end(), x) - v.begin(); };
  for (std::size_t i = 0; i < ends.size(); i += 2) uf.unite(at(ends[i]), at(ends[i + 1]));
  std::int64_t loops = 0;
  for (std::size_t x = 0; x < v.size(); ++x) loops += uf.find(std::int64_t(x)) == std::int64_t(x);
  return loops;
}

// `count`: (chunks, nb) corners per chunk of faces and bucket, from
// count_buckets. Results do not depend on `threads` (nor on the chunks and
// ranges it sets): the sort's order is the faces' order within each vertex
// whatever the chunks, the ranges' parts are joined in vertex order and the
// union-find's partition does not depend on the order of the unions.
template <class I, class T>
SurfaceAnalysis analyse_counting(const I* faces, std::size_t f, std::int64_t n,
                                 std::vector<std::int64_t>&& count, std::size_t chunks,
                                 const Wants& wants, int threads) {
  SurfaceAnalysis out;
  out.n = n;
  const std::size_t nb = count.size() / chunks;
  // the buckets' starts; count becomes where each chunk's corners of each bucket go
  std::vector<std::int64_t> cstart(nb + 1, 0);
  for (std::size_t b = 0; b < nb; ++b) {
    std::int64_t at = cstart[b];
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::int64_t k = count[c * nb + b];
      count[c * nb + b] = at;
      at += k;
    }
    cstart[b + 1] = at;
  }
  LargeArray<Corner<T>> tmp(3 * f);
  LargeArray<std::atomic<T>> face_parent(wants.components ? f : 0);
  detail::for_each_index(
      threads, chunks,
      [&](std::size_t c) {
        const std::size_t lo = chunk_begin(f, chunks, c), hi = chunk_begin(f, chunks, c + 1);
        scatter_buckets(faces, f, lo, hi, count.data() + c * nb, tmp.data());
        if (wants.components)
          for (std::size_t x = lo; x < hi; ++x)
            face_parent[x].store(T(x), std::memory_order_relaxed);
      },
      1);
  if (wants.per_vertex) {
    out.fans.assign(std::size_t(n), 0);
    out.on_nm.assign(std::size_t(n), 0);
  }
  // ranges of buckets of about equal corners, several per thread (the
  // buckets' work varies)
  const std::size_t nr = threads > 1 ? std::min(nb, 8 * std::size_t(threads)) : 1;
  std::vector<std::size_t> first(nr + 1, nb);
  for (std::size_t r = 0, b = 0; r < nr; ++r) {
    const std::int64_t at = cstart[nb] / std::int64_t(nr) * std::int64_t(r);
    while (b < nb && cstart[b] < at) ++b;
    first[r] = r == 0 ? 0 : std::max(b, first[r - 1]);
  }
  std::vector<RangeOut> parts(nr);
  if (wants.edge_face && nr == 1) parts[0].edge_face.reserve(3 * f);
  detail::for_each_index(
      threads, nr,
      [&](std::size_t r) {
        std::atomic<T>* parent = wants.components ? face_parent.data() : nullptr;
        std::int64_t* fans = wants.per_vertex ? out.fans.data() : nullptr;
        std::uint8_t* on_nm = wants.per_vertex ? out.on_nm.data() : nullptr;
        (wants.edge_face ? vertex_pass<true, T> : vertex_pass<false, T>)(
            tmp.data(), cstart.data(), first[r], first[r + 1], n, T(f), parent, nr > 1, fans,
            on_nm, parts[r]);
      },
      1);
  std::vector<std::int64_t> ends;
  if (nr > 1) {
    std::size_t edges = 0;
    for (const RangeOut& p : parts) edges += p.edge_face.size();
    out.edge_face.reserve(edges);
  }
  for (RangeOut& p : parts) {
    out.n_used += p.n_used;
    out.n_edges += p.n_edges;
    out.boundary += p.boundary;
    out.nm_vertices += p.nm_vertices;
    out.oriented &= p.oriented;
    out.nm_keys.insert(out.nm_keys.end(), p.nm_keys.begin(), p.nm_keys.end());
    if (nr == 1) {
      out.edge_face = std::move(p.edge_face);
      ends = std::move(p.bnd);
    } else {
      out.edge_face.insert(out.edge_face.end(), p.edge_face.begin(), p.edge_face.end());
      ends.insert(ends.end(), p.bnd.begin(), p.bnd.end());
    }
  }
  if (wants.components) {
    // roots: the smallest face of each component (p[x] <= x)
    std::vector<std::int64_t> roots(chunks, 0);
    detail::for_each_index(
        threads, chunks,
        [&](std::size_t c) {
          const std::size_t hi = chunk_begin(f, chunks, c + 1);
          for (std::size_t x = chunk_begin(f, chunks, c); x < hi; ++x)
            roots[c] += face_parent[x].load(std::memory_order_relaxed) == T(x);
        },
        1);
    out.components = std::accumulate(roots.begin(), roots.end(), std::int64_t(0));
    if (wants.face_root || out.components > 1) {
      out.face_root.resize(f);
      for (std::size_t x = 0; x < f; ++x) {
        const std::size_t p = std::size_t(face_parent[x].load(std::memory_order_relaxed));
        out.face_root[x] = p < x ? out.face_root[p] : std::int64_t(x);
      }
    }
    out.loops = boundary_loops(ends);
  }
  return out;
}

// analyse for vertex numbers below n
template <class I>
SurfaceAnalysis analyse_numbered(const I* faces, std::size_t f, std::int64_t n, const Wants& wants,
                                 int threads) {
  const std::size_t nb = std::size_t((n - 1) >> kBucketBits) + 1;
  const std::size_t chunks = chunk_count(threads);
  std::vector<std::int64_t> count(chunks * nb, 0);
  std::vector<std::uint8_t> plain(chunks, 1);
  detail::for_each_index(
      threads, chunks,
      [&](std::size_t c) {
        plain[c] = count_buckets(faces, chunk_begin(f, chunks, c), chunk_begin(f, chunks, c + 1),
                                 count.data() + c * nb);
      },
      1);
  if (std::find(plain.begin(), plain.end(), 0) != plain.end())
    return analyse_by_edge_sort(faces, f, n);
  if (std::max<std::int64_t>(n, 3 * std::int64_t(f)) < std::numeric_limits<std::int32_t>::max())
    return analyse_counting<I, std::int32_t>(faces, f, n, std::move(count), chunks, wants, threads);
  return analyse_counting<I, std::int64_t>(faces, f, n, std::move(count), chunks, wants, threads);
}

// The analysis, and with `topo` also the counts (on the faces it ran on:
// renumbered ones for a sparse patch). threads: as stage_threads.
template <class I>
SurfaceAnalysis analyse(const I* faces, std::size_t f, Wants wants, Topology* topo, int threads) {
  if (f == 0) {  // SurfaceTopology(0, ..., watertight=False, manifold=True, oriented=True)
    if (topo) {
      *topo = Topology{};
      topo->two_manifold = true;
    }
    return {};
  }
  threads = stage_threads(threads, f);
  const std::size_t chunks = chunk_count(threads);
  std::vector<std::int64_t> most(chunks, 0);  // largest vertex + 1 per chunk, -1 if negative
  detail::for_each_index(
      threads, chunks,
      [&](std::size_t c) {
        std::int64_t top = 0;
        bool negative = false;
        const std::size_t hi = 3 * chunk_begin(f, chunks, c + 1);
        for (std::size_t i = 3 * chunk_begin(f, chunks, c); i < hi; ++i) {
          negative |= faces[i] < 0;
          top = std::max<std::int64_t>(top, std::int64_t(faces[i]) + 1);
        }
        most[c] = negative ? -1 : top;
      },
      1);
  if (std::find(most.begin(), most.end(), -1) != most.end())
    throw InvalidInputError("`faces` has a negative vertex index");
  const std::int64_t n = *std::max_element(most.begin(), most.end());
  if (topo) wants.components = true;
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
    SurfaceAnalysis a = analyse_numbered(compact.data(), f, nu, wants, threads);
    if (topo) fill_topology(compact.data(), f, a, *topo);
    for (auto& k : a.nm_keys) k = used[k / nu] * n + used[k % nu];
    a.vertices = std::move(used);
    a.n = n;
    return a;
  }
  SurfaceAnalysis a = analyse_numbered(faces, f, n, wants, threads);
  if (topo) fill_topology(faces, f, a, *topo);
  return a;
}

// everything, for the tests and the Python API
Wants all_of(bool components) {
  Wants w;
  w.components = w.face_root = components;
  w.per_vertex = w.edge_face = true;
  return w;
}

// where the pinches are
Wants per_vertex() {
  Wants w;
  w.per_vertex = true;
  return w;
}

}  // namespace

SurfaceAnalysis analyse_surface(const std::int64_t* faces, std::size_t m, bool components,
                                int threads) {
  return analyse(faces, m, all_of(components), nullptr, threads);
}
SurfaceAnalysis analyse_surface(const std::int32_t* faces, std::size_t m, bool components,
                                int threads) {
  return analyse(faces, m, all_of(components), nullptr, threads);
}

Topology surface_topology(const std::int64_t* faces, std::size_t m, int threads) {
  Topology topo;
  analyse(faces, m, Wants{}, &topo, threads);
  return topo;
}
Topology surface_topology(const std::int32_t* faces, std::size_t m, int threads) {
  Topology topo;
  analyse(faces, m, Wants{}, &topo, threads);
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

Pinches pinches(const std::int64_t* faces, std::size_t m, int threads) {
  return pinches_of(analyse(faces, m, per_vertex(), nullptr, threads));
}
Pinches pinches(const std::int32_t* faces, std::size_t m, int threads) {
  return pinches_of(analyse(faces, m, per_vertex(), nullptr, threads));
}

}  // namespace lexfilter
