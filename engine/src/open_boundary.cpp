// Boundaries of the open patch: polylines, vertex sets, routing, orientation,
// and the exact filling of the Čech variant (open_boundary.hpp).
#include "open_boundary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <queue>
#include <string>
#include <utility>
#include <vector>

#include "lexfilter/errors.hpp"
#include "parallel.hpp"

namespace lexfilter {

namespace detail {

std::string format_g4(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

namespace {

void check_range(const std::vector<std::int64_t>& v, const std::string& name, std::size_t n) {
  if (v.empty()) return;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  if (*lo < 0)
    throw InvalidInputError("`" + name + "` has a negative index (" + std::to_string(*lo) + ")");
  if (std::uint64_t(*hi) >= n)
    throw InvalidInputError("`" + name + "` has index " + std::to_string(*hi) +
                            ", out of range for size " + std::to_string(n));
}

// |p_a - p_b|, summed in coordinate order (NumPy's norm over 3 coordinates)
inline double distance(const double* p, std::int64_t a, std::int64_t b) {
  double s = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double d = p[3 * a + k] - p[3 * b + k];
    s += d * d;
  }
  return std::sqrt(s);
}

}  // namespace

std::vector<std::int64_t> boundary_segments(const OpenInput& input) {
  const std::size_t n = input.n_points;
  const int given = int(!input.boundary.empty()) + int(!input.boundary_vertices.empty()) +
                    int(!input.boundary_edges.empty());
  if (given != 1)
    throw InvalidInputError(
        "give exactly one of `boundary` (ordered closed polyline(s)), `boundary_vertices` "
        "(unordered set) or `boundary_edges` ((r, 2) edges)");
  std::vector<std::int64_t> segs;
  if (!input.boundary_edges.empty()) {
    const auto& e = input.boundary_edges;
    if (e.size() % 2)
      throw InvalidInputError("`boundary_edges` must have shape (m, 2), got " +
                              std::to_string(e.size()) + " indices");
    check_range(e, "boundary_edges", n);
    for (std::size_t i = 0; i < e.size(); i += 2)
      if (e[i] == e[i + 1])
        throw BoundaryError("`boundary_edges` has an edge from a vertex to itself");
    return e;
  }
  std::vector<std::vector<std::int64_t>> lines;
  if (!input.boundary_vertices.empty()) {
    check_range(input.boundary_vertices, "boundary_vertices", n);
    lines = order_boundary_vertices(input.points, n, input.boundary_vertices.data(),
                                    input.boundary_vertices.size());
  } else {
    for (std::size_t k = 0; k < input.boundary.size(); ++k) {
      const auto& arr = input.boundary[k];
      const std::string ks = std::to_string(k);
      check_range(arr, "boundary[" + ks + "]", n);
      if (arr.size() < 4 || arr.front() != arr.back()) {
        if (!arr.empty() && arr.front() != arr.back())
          throw BoundaryError("boundary polyline " + ks + " is not closed: it starts at " +
                              std::to_string(arr.front()) + " and ends at " +
                              std::to_string(arr.back()) + "; repeat the first vertex at the end");
        throw BoundaryError("boundary polyline " + ks + " needs at least 3 distinct vertices, got " +
                            std::to_string(arr.empty() ? 0 : arr.size() - 1));
      }
      std::vector<std::int64_t> body(arr.begin(), arr.end() - 1);
      std::sort(body.begin(), body.end());
      const auto dup = std::adjacent_find(body.begin(), body.end());
      if (dup != body.end())
        throw BoundaryError("boundary polyline " + ks + " visits vertex " + std::to_string(*dup) +
                            " twice; a boundary must be a simple closed polyline (split it "
                            "into several)");
      lines.push_back(arr);
    }
  }
  for (const auto& ln : lines)
    for (std::size_t i = 0; i + 1 < ln.size(); ++i) {
      segs.push_back(ln[i]);
      segs.push_back(ln[i + 1]);
    }
  return segs;
}

std::vector<std::int64_t> route_segments(const double* points, std::size_t n,
                                         const std::vector<std::int64_t>& segments,
                                         const std::function<bool(std::int64_t, std::int64_t)>& is_edge,
                                         const NeighbourFn& neighbours,
                                         std::vector<RoutedSegment>& routed) {
  std::vector<std::int64_t> out;
  out.reserve(segments.size());
  std::vector<double> dist;
  std::vector<std::int64_t> pred;
  std::vector<std::uint8_t> done;
  std::vector<std::int64_t> touched;
  using Item = std::pair<double, std::int64_t>;
  for (std::size_t s = 0; s < segments.size(); s += 2) {
    const std::int64_t a = segments[s], b = segments[s + 1];
    if (is_edge(a, b)) {
      out.push_back(a);
      out.push_back(b);
      continue;
    }
    if (dist.empty()) {
      dist.assign(n, std::numeric_limits<double>::infinity());
      pred.assign(n, -1);
      done.assign(n, 0);
    }
    // a detour longer than 4x the segment is not what the user drew
    const double reach = 4.0 * distance(points, a, b);
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    dist[a] = 0.0;
    touched.push_back(a);
    heap.emplace(0.0, a);
    bool found = false;
    while (!heap.empty()) {
      const auto [d, v] = heap.top();
      heap.pop();
      if (done[v] || d > dist[v]) continue;
      done[v] = 1;
      if (v == b) {
        found = true;
        break;
      }
      neighbours(v, [&](std::int64_t w) {
        if (done[w]) return;
        const double nd = d + distance(points, v, w);
        if (nd <= reach && nd < dist[w]) {
          if (std::isinf(dist[w])) touched.push_back(w);
          dist[w] = nd;
          pred[w] = v;
          heap.emplace(nd, w);
        }
      });
    }
    std::vector<std::int64_t> path;
    if (found) {
      for (std::int64_t v = b; v != a; v = pred[v]) path.push_back(v);
      path.push_back(a);
      std::reverse(path.begin(), path.end());
    }
    for (std::int64_t v : touched) {
      dist[v] = std::numeric_limits<double>::infinity();
      pred[v] = -1;
      done[v] = 0;
    }
    touched.clear();
    if (!found)
      throw NotABoundaryError("boundary segment (" + std::to_string(a) + ", " + std::to_string(b) +
                              ") is not an edge of the complex and no path through its edges "
                              "is shorter than 4x the segment; add intermediate boundary "
                              "vertices (or increase the radius)");
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      out.push_back(path[i]);
      out.push_back(path[i + 1]);
    }
    routed.push_back(RoutedSegment{a, b, std::move(path)});
  }
  return out;
}

std::vector<std::int64_t> cycle_mod2(const std::vector<std::int64_t>& directed) {
  std::vector<std::pair<std::int64_t, std::int64_t>> e;
  e.reserve(directed.size() / 2);
  for (std::size_t i = 0; i < directed.size(); i += 2)
    e.emplace_back(std::min(directed[i], directed[i + 1]), std::max(directed[i], directed[i + 1]));
  std::sort(e.begin(), e.end());
  std::vector<std::int64_t> odd;
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i;
    while (j < e.size() && e[j] == e[i]) ++j;
    if ((j - i) % 2) {
      odd.push_back(e[i].first);
      odd.push_back(e[i].second);
    }
    i = j;
  }
  return odd;
}

OddDegree odd_degree(const std::vector<std::int64_t>& edges) {
  std::vector<std::int64_t> v(edges);
  std::sort(v.begin(), v.end());
  OddDegree r;
  for (std::size_t i = 0; i < v.size();) {
    std::size_t j = i;
    while (j < v.size() && v[j] == v[i]) ++j;
    if ((j - i) % 2) {
      if (r.count == 0) {
        r.vertex = v[i];
        r.degree = std::int64_t(j - i);
      }
      ++r.count;
    }
    i = j;
  }
  return r;
}

std::vector<std::int32_t> exact_filling(const std::vector<std::int32_t>& tri,
                                        const std::vector<std::int32_t>& order,
                                        const std::vector<std::int64_t>& cycle) {
  const std::size_t m = order.size();
  // edge ids: the three edges of each triangle, rows numbered by first
  // appearance in the column order (low fill-in; the result does not depend on it)
  std::vector<std::pair<std::pair<std::int64_t, std::int64_t>, std::int64_t>> slots;
  slots.reserve(3 * m);
  for (std::size_t c = 0; c < m; ++c) {
    const std::int32_t* t = tri.data() + 3 * std::size_t(order[c]);
    const std::int64_t s = 3 * std::int64_t(c);
    slots.push_back({{t[0], t[1]}, s});
    slots.push_back({{t[0], t[2]}, s + 1});
    slots.push_back({{t[1], t[2]}, s + 2});
  }
  std::sort(slots.begin(), slots.end());
  std::vector<std::int32_t> slot_row(3 * m);
  std::vector<std::pair<std::int64_t, std::int64_t>> edges;  // sorted, distinct
  std::vector<std::int64_t> first;                            // first slot of each edge
  for (std::size_t i = 0; i < slots.size(); ++i) {
    if (i == 0 || slots[i].first != slots[i - 1].first) {
      edges.push_back(slots[i].first);
      first.push_back(slots[i].second);
    }
    slot_row[std::size_t(slots[i].second)] = std::int32_t(edges.size() - 1);
  }
  const std::size_t n_edges = edges.size();
  std::vector<std::int32_t> by_first(n_edges);
  for (std::size_t e = 0; e < n_edges; ++e) by_first[e] = std::int32_t(e);
  std::sort(by_first.begin(), by_first.end(),
            [&](std::int32_t x, std::int32_t y) { return first[x] < first[y]; });
  std::vector<std::int32_t> rank(n_edges);
  for (std::size_t r = 0; r < n_edges; ++r) rank[by_first[r]] = std::int32_t(r);

  // the cycle as rows
  std::vector<std::int32_t> a_rows;
  for (std::size_t i = 0; i < cycle.size(); i += 2) {
    const std::pair<std::int64_t, std::int64_t> key{cycle[i], cycle[i + 1]};
    const auto it = std::lower_bound(edges.begin(), edges.end(), key);
    if (it == edges.end() || *it != key)
      throw NotABoundaryError("`cycle` is not a boundary in this complex: its simplex [" +
                              std::to_string(key.first) + ", " + std::to_string(key.second) +
                              "] is not a face of any simplex of `simplices`");
    a_rows.push_back(rank[std::size_t(it - edges.begin())]);
  }
  std::sort(a_rows.begin(), a_rows.end());

  using Column = std::vector<std::int32_t>;  // sorted ascending
  auto add_into = [](Column& x, const Column& y) {
    Column z;
    z.reserve(x.size() + y.size());
    std::set_symmetric_difference(x.begin(), x.end(), y.begin(), y.end(), std::back_inserter(z));
    x.swap(z);
  };
  // Alg 1: left-to-right reduction of the boundary matrix, with V (R = ∂V)
  std::vector<Column> R(m), V(m);
  std::vector<std::int32_t> pivot(n_edges, -1);
  for (std::size_t c = 0; c < m; ++c) {
    Column& r = R[c];
    r = {rank[slot_row[3 * c]], rank[slot_row[3 * c + 1]], rank[slot_row[3 * c + 2]]};
    std::sort(r.begin(), r.end());
    V[c] = {std::int32_t(c)};
    while (!r.empty() && pivot[r.back()] >= 0) {
      const std::int32_t k = pivot[r.back()];
      add_into(r, R[k]);
      add_into(V[c], V[k]);
    }
    if (!r.empty()) {
      pivot[r.back()] = std::int32_t(c);
    } else {
      Column().swap(V[c]);  // a cycle: not needed, see Alg 3 below
    }
  }
  // Alg 4: a chain Γ0 with ∂Γ0 = A
  std::vector<std::uint8_t> gamma(m, 0);
  Column a = a_rows;
  while (!a.empty()) {
    const std::int32_t k = pivot[a.back()];
    if (k < 0)
      throw NotABoundaryError("`cycle` is not a boundary in this complex: no chain of "
                              "`simplices` has it as its boundary");
    add_into(a, R[k]);
    for (std::int32_t j : V[k]) gamma[j] ^= 1;
  }
  // Alg 3 would now cancel, from the largest column down, every column j
  // with R_j = 0 by adding the cycle V_j (low(V_j) = j). Here it has nothing
  // to do: a column is reduced only by columns with R != 0, whose V columns
  // (by induction) hold only such columns, so Γ0 is already zero on every j
  // with R_j = 0, which is Alg 3's result (the lex-minimal chain is the one
  // supported on the columns whose boundary is independent of the earlier ones).
  std::vector<std::int32_t> chosen;
  for (std::size_t c = 0; c < m; ++c)
    if (gamma[c]) chosen.push_back(order[c]);
  return chosen;
}

}  // namespace detail

std::vector<std::vector<std::int64_t>> order_boundary_vertices(const double* points,
                                                               std::size_t n_points,
                                                               const std::int64_t* vertices,
                                                               std::size_t k) {
  std::vector<std::int64_t> v(vertices, vertices + k);
  if (!v.empty()) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    if (*lo < 0)
      throw InvalidInputError("`boundary_vertices` has a negative index (" + std::to_string(*lo) +
                              ")");
    if (std::uint64_t(*hi) >= n_points)
      throw InvalidInputError("`boundary_vertices` has index " + std::to_string(*hi) +
                              ", out of range for size " + std::to_string(n_points));
  }
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  const std::size_t s = v.size();
  if (s < 3)
    throw BoundaryError("the boundary needs at least 3 vertices, got " + std::to_string(s));
  // the two nearest others of each vertex (squared distances summed in
  // coordinate order; ties to the smaller position), by a sweep along x
  auto sq = [&](std::size_t i, std::size_t j) {
    double d2 = 0.0;
    for (int c = 0; c < 3; ++c) {
      const double d = points[3 * v[i] + c] - points[3 * v[j] + c];
      d2 += d * d;
    }
    return d2;
  };
  std::vector<std::size_t> by_x(s);
  for (std::size_t i = 0; i < s; ++i) by_x[i] = i;
  std::sort(by_x.begin(), by_x.end(), [&](std::size_t i, std::size_t j) {
    const double xi = points[3 * v[i]], xj = points[3 * v[j]];
    return xi < xj || (xi == xj && i < j);
  });
  std::vector<std::size_t> at(s);
  for (std::size_t r = 0; r < s; ++r) at[by_x[r]] = r;
  std::vector<std::pair<std::size_t, std::size_t>> nn(s);
  for (std::size_t i = 0; i < s; ++i) {
    std::pair<double, std::size_t> best[2] = {{INFINITY, s}, {INFINITY, s}};
    auto offer = [&](std::size_t j) {
      const std::pair<double, std::size_t> c{sq(i, j), j};
      if (c < best[1]) {
        best[1] = c;
        if (best[1] < best[0]) std::swap(best[0], best[1]);
      }
    };
    const double xi = points[3 * v[i]];
    for (std::size_t r = at[i] + 1; r < s; ++r) {
      const double dx = points[3 * v[by_x[r]]] - xi;
      if (dx * dx > best[1].first) break;
      offer(by_x[r]);
    }
    for (std::size_t r = at[i]; r-- > 0;) {
      const double dx = points[3 * v[by_x[r]]] - xi;
      if (dx * dx > best[1].first) break;
      offer(by_x[r]);
    }
    nn[i] = {best[0].second, best[1].second};
  }
  // mutual choices only
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < s; ++i)
    for (std::size_t j : {nn[i].first, nn[i].second})
      if (j < s) pairs.emplace_back(std::min(i, j), std::max(i, j));
  std::sort(pairs.begin(), pairs.end());
  std::vector<std::vector<std::size_t>> adj(s);
  std::vector<std::int64_t> deg(s, 0);
  for (std::size_t p = 0; p < pairs.size();) {
    std::size_t q = p;
    while (q < pairs.size() && pairs[q] == pairs[p]) ++q;
    if (q - p == 2) {
      adj[pairs[p].first].push_back(pairs[p].second);
      adj[pairs[p].second].push_back(pairs[p].first);
      ++deg[pairs[p].first];
      ++deg[pairs[p].second];
    }
    p = q;
  }
  for (std::size_t i = 0; i < s; ++i)
    if (deg[i] != 2)
      throw BoundaryError(
          "the " + std::to_string(s) +
          " boundary vertices cannot be ordered into a cycle unambiguously: vertex " +
          std::to_string(v[i]) + " has " + std::to_string(deg[i]) +
          " mutual nearest neighbours in the set instead of 2; give the boundary in order "
          "instead: a PickPoints .pp file (command line: --boundary FILE.pp), a polyline layer "
          "or file with edges, or from Python an ordered list of vertex indices");
  std::vector<std::uint8_t> seen(s, 0);
  std::vector<std::vector<std::int64_t>> loops;
  for (std::size_t start = 0; start < s; ++start) {
    if (seen[start]) continue;
    std::vector<std::int64_t> loop{v[start]};
    seen[start] = 1;
    std::size_t prev = s, cur = start;
    while (true) {
      const std::size_t nxt = adj[cur][0] != prev ? adj[cur][0] : adj[cur][1];
      if (nxt == start) break;
      loop.push_back(v[nxt]);
      seen[nxt] = 1;
      prev = cur;
      cur = nxt;
    }
    loop.push_back(v[start]);
    loops.push_back(std::move(loop));
  }
  return loops;
}

void orient_open_patch(std::int32_t* face_data, std::size_t f, const std::int64_t* directed,
                       std::size_t r, std::size_t n, const std::uint32_t* spatial, int threads,
                       const std::int32_t* vertex_rank, const std::int32_t* spatial_rows) {
  if (f == 0) return;
  if (spatial_rows && !spatial) throw InvalidInputError("`spatial_rows` needs `spatial`");
  // The work arrays list the faces at positions p in `spatial`'s order (the
  // faces' own without it): face perm[p] at position p. The result does not
  // depend on it: the traversal below visits the faces in their own order.
  std::vector<std::uint32_t> perm(f), pos(f);
  std::vector<std::int32_t> faces(3 * f);
  detail::for_each_index(threads, f, [&](std::size_t p) {  // (perm is one to one)
    perm[p] = spatial ? spatial[p] : std::uint32_t(p);
    pos[perm[p]] = std::uint32_t(p);
    const std::int32_t* row =
        spatial_rows ? spatial_rows + 3 * p : face_data + 3 * std::size_t(perm[p]);
    std::copy_n(row, 3, faces.data() + 3 * p);
  });
  const std::size_t m = 3 * f;  // directed edges d = 3 p + k: faces[d] -> faces[3 p + (k + 1) % 3]
  auto head = [](std::size_t d) { return d % 3 == 2 ? d - 2 : d + 1; };
  // _face_pairs: the directed edges grouped by undirected edge. The vertices
  // are renumbered, nearby ones near (vertex_rank, or by first appearance
  // along the faces: compact buckets), then the edges are bucketed by their
  // lower vertex (counting sort) and each bucket sorted by (upper, d). The
  // numbering only places the buckets: which edges pair, and so the result,
  // does not depend on it.
  std::vector<std::int32_t> lf(m);
  std::size_t u = 0;
  if (vertex_rank) {
    detail::for_each_index(threads, m, [&](std::size_t d) {
      lf[d] = vertex_rank[std::size_t(faces[d])];
    }, 1 << 14);
    u = n;
  } else {
    std::vector<std::int32_t> local(n, -1);
    for (std::size_t d = 0; d < m; ++d) {
      std::int32_t& x = local[std::size_t(faces[d])];
      if (x < 0) x = std::int32_t(u++);
      lf[d] = x;
    }
  }
  std::vector<std::uint32_t> start(u + 1, 0);
  for (std::size_t d = 0; d < m; ++d) start[std::size_t(std::min(lf[d], lf[head(d)])) + 1] += 1;
  for (std::size_t v = 0; v < u; ++v) start[v + 1] += start[v];
  // (upper << 33) | (d << 1) | (d runs from the lower end): sorting the
  // words sorts by (upper, d), and the direction is read without the faces
  std::vector<std::uint64_t> item(m);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t d = 0; d < m; ++d) {
      const std::int32_t a = lf[d], b = lf[head(d)];
      item[fill[std::size_t(std::min(a, b))]++] =
          (std::uint64_t(std::max(a, b)) << 33) | (std::uint64_t(d) << 1) | std::uint64_t(a < b);
    }
  }
  // per face its (at most 3) neighbours across edges shared with exactly one
  // other face; weight 2 = the two faces run the edge the same way. First
  // per directed edge d (the buckets apart: on any number of threads), then
  // per face by increasing face index (_adjacency; a stable sort: a face
  // meets another across at most one edge, or across all three with one
  // weight when the two are copies, so ties do not change the traversal).
  // nbr reuses lf's memory.
  std::vector<std::int32_t> nbr = std::move(lf);
  std::fill(nbr.begin(), nbr.end(), -1);
  std::vector<std::int8_t> w(m, 0);
  detail::for_each_index(threads, u, [&](std::size_t v) {
    std::uint64_t* lo = item.data() + start[v];
    std::uint64_t* hi = item.data() + start[v + 1];
    for (std::uint64_t* p = lo + 1; p < hi; ++p)  // insertion sort: buckets are small
      for (std::uint64_t* q = p; q > lo && q[-1] > q[0]; --q) std::swap(q[-1], q[0]);
    for (std::uint64_t* p = lo; p < hi;) {
      std::uint64_t* e = p + 1;
      while (e < hi && (*e >> 33) == (*p >> 33)) ++e;
      if (e - p == 2) {
        const std::size_t d0 = std::size_t(p[0] >> 1 & 0xFFFFFFFFu);
        const std::size_t d1 = std::size_t(p[1] >> 1 & 0xFFFFFFFFu);
        const std::int8_t weight = (p[0] & 1) == (p[1] & 1) ? 2 : 1;  // run the same way
        nbr[d0] = std::int32_t(d1 / 3);
        nbr[d1] = std::int32_t(d0 / 3);
        w[d0] = w[d1] = weight;
      }
      p = e;
    }
  }, 1024);
  std::vector<std::uint64_t>().swap(item);
  std::vector<std::uint32_t>().swap(start);
  // (the unused slots, -1, last)
  detail::for_each_index(threads, f, [&](std::size_t x) {
    std::int32_t* y = nbr.data() + 3 * x;
    std::int8_t* wx = w.data() + 3 * x;
    const auto key = [&](int i) { return y[i] < 0 ? ~std::uint32_t{0} : perm[y[i]]; };
    const auto order = [&](int i, int j) {
      if (key(i) > key(j)) {
        std::swap(y[i], y[j]);
        std::swap(wx[i], wx[j]);
      }
    };
    order(0, 1);
    order(1, 2);
    order(0, 1);
  });
  // _coherent_components: one depth-first traversal with a stack, seeded
  // at the faces in their own order
  std::vector<std::int32_t> comp(f, -1);
  std::vector<std::int8_t> flip(f, 0);
  std::vector<std::int32_t> stack(f);
  std::int32_t n_comp = 0;
  for (std::size_t first = 0; first < f; ++first) {
    const std::size_t seed = pos[first];
    if (comp[seed] >= 0) continue;
    comp[seed] = n_comp;
    std::int64_t top = 0;
    stack[0] = std::int32_t(seed);
    while (top >= 0) {
      const std::size_t x = std::size_t(stack[top--]);
      for (int i = 0; i < 3; ++i) {
        const std::int32_t y = nbr[3 * x + i];
        if (y < 0) break;
        if (comp[y] < 0) {
          comp[y] = n_comp;
          flip[y] = std::int8_t(flip[x] ^ (w[3 * x + i] == 2 ? 1 : 0));
          stack[++top] = y;
        }
      }
    }
    ++n_comp;
  }
  detail::for_each_index(threads, f, [&](std::size_t i) {
    if (flip[i]) std::swap(faces[3 * i], faces[3 * i + 2]);
  }, 1 << 14);
  // _boundary_votes: faces running a requested edge forwards, backwards
  std::vector<std::int64_t> want, rev;
  std::vector<std::uint8_t> on(n, 0);
  for (std::size_t i = 0; i < r; ++i) {
    const std::int64_t a = directed[2 * i], b = directed[2 * i + 1];
    on[a] = on[b] = 1;
    want.push_back(a * std::int64_t(n) + b);
    rev.push_back(b * std::int64_t(n) + a);
  }
  std::sort(want.begin(), want.end());
  std::sort(rev.begin(), rev.end());
  // the votes found on ranges of faces at once (the few faces on the
  // boundary: (component, forwards) pairs), then counted
  const std::size_t ranges = threads > 1 ? 8 * std::size_t(threads) : 1;
  std::vector<std::vector<std::pair<std::int32_t, bool>>> votes(ranges);
  detail::for_each_range(threads, ranges, f, [&](std::size_t q, std::size_t first, std::size_t last) {
    for (std::size_t i = first; i < last; ++i)
      for (int k = 0; k < 3; ++k) {
        const std::int64_t a = faces[3 * i + k], b = faces[3 * i + (k + 1) % 3];
        if (!(on[a] && on[b])) continue;
        const std::int64_t code = a * std::int64_t(n) + b;
        if (std::binary_search(want.begin(), want.end(), code)) votes[q].emplace_back(comp[i], true);
        if (std::binary_search(rev.begin(), rev.end(), code)) votes[q].emplace_back(comp[i], false);
      }
  });
  std::vector<std::int64_t> agree(n_comp, 0), disagree(n_comp, 0);
  for (const auto& found : votes)
    for (const auto& [c, forwards] : found) (forwards ? agree : disagree)[std::size_t(c)] += 1;
  detail::for_each_index(threads, f, [&](std::size_t i) {
    std::int32_t* row = faces.data() + 3 * i;
    if (disagree[comp[i]] > agree[comp[i]]) std::swap(row[0], row[2]);
    // smallest_first: rotate, orientation kept
    const int k = row[1] < row[0] ? (row[2] < row[1] ? 2 : 1) : (row[2] < row[0] ? 2 : 0);
    std::int32_t* out = face_data + 3 * std::size_t(perm[i]);
    for (int j = 0; j < 3; ++j) out[j] = row[(k + j) % 3];
  }, 1 << 14);
}

}  // namespace lexfilter
