// The seed sources of the closed pipeline (seeds.hpp), with the rules and
// messages of lexfilter/reconstruction/_closed.py (_resolve_seeds).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "closed_state.hpp"
#include "lexfilter/autolabel.hpp"
#include "format.hpp"

namespace lexfilter {

namespace {

const char* const kSources[] = {"auto", "explicit", "normals", "persistence", "labelling"};

std::string format_g(const char* spec, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, spec, x);
  return buf;
}

std::vector<Index> sorted_unique(std::vector<Index> v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

void check_markers(const std::vector<double>& xyz, const std::string& name) {
  if (xyz.size() % 3 != 0)
    throw InvalidInputError("`" + name + "` must have shape (n, 3), got " +
                            std::to_string(xyz.size()) + " coordinates");
  if (!xyz.empty()) check_points(xyz.data(), xyz.size() / 3, name.c_str(), 0);
}

// the tetrahedra of the markers; beyond the hull is the outside (infinite)
// vertex, or an error when the markers must be inside
std::vector<Index> located(ClosedComplex& c, Index infinite, const std::vector<double>& xyz,
                           const std::string& name, bool outside_ok) {
  std::vector<Index> tets = c.locate(xyz.data(), xyz.size() / 3);
  for (std::size_t i = 0; i < tets.size(); ++i) {
    if (tets[i] >= 0) continue;
    if (!outside_ok)
      throw SeedError("`" + name + "` seed " + std::to_string(i) + " at " +
                      detail::python_point(xyz.data() + 3 * i) +
                      " lies outside the convex hull of the cloud, so it cannot be inside the "
                      "object; move it inside or drop it");
    tets[i] = infinite;
  }
  return tets;
}

// no dual vertex seeded with two labels (first clash in (tetrahedron, label) order)
void check_disjoint(const SeedReport& r, Index infinite) {
  std::vector<std::pair<Index, std::int32_t>> pairs(r.tetrahedra.size());
  for (std::size_t i = 0; i < pairs.size(); ++i) pairs[i] = {r.tetrahedra[i], r.labels[i]};
  std::sort(pairs.begin(), pairs.end());
  for (std::size_t i = 1; i < pairs.size(); ++i)
    if (pairs[i].first == pairs[i - 1].first && pairs[i].second != pairs[i - 1].second)
      throw SeedError("seeds with different labels (" + std::to_string(pairs[i - 1].second) +
                      " and " + std::to_string(pairs[i].second) + ") fall in the same place, " +
                      (pairs[i].first == infinite
                           ? std::string("the outside (beyond the hull)")
                           : "tetrahedron " + std::to_string(pairs[i].first)) +
                      "; move one of them");
}

void append(SeedReport& r, const std::vector<Index>& tets, std::int32_t label) {
  r.tetrahedra.insert(r.tetrahedra.end(), tets.begin(), tets.end());
  r.labels.insert(r.labels.end(), tets.size(), label);
}

std::vector<Index> set_op(const std::vector<Index>& a, const std::vector<Index>& b, int op) {
  std::vector<Index> out;
  if (op == 0) std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  if (op == 1) std::set_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  if (op == 2) std::set_union(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(out));
  return out;
}

}  // namespace

// ------------------------------------------------------------ normals

namespace {

// Inside / outside tetrahedra of points offset by half the distance to the
// nearest other point along -n / +n (at most max_seeds evenly spaced points
// with a non-zero normal); a tetrahedron receiving both is dropped.
struct NormalSeeds {
  std::vector<Index> inside, outside;
  std::int64_t clash = 0;
};

NormalSeeds normal_seeds(ClosedComplex& c, ClosedComplex::State& s, const double* nrm,
                         std::size_t max_seeds) {
  const std::size_t n = c.n_points();
  check_points(nrm, n, "normals", 0);
  std::vector<double> length(n);
  std::vector<std::size_t> ok;
  for (std::size_t i = 0; i < n; ++i) {
    const double* v = nrm + 3 * i;
    length[i] = std::sqrt((v[0] * v[0] + v[1] * v[1]) + v[2] * v[2]);
    if (length[i] > 0) ok.push_back(i);
  }
  if (ok.empty()) throw SeedError("`normals` are all zero; cannot derive inside/outside seeds");
  // np.linspace(0, size - 1, num).astype(int64)
  const std::size_t num = std::min(max_seeds, ok.size());
  std::vector<std::size_t> rows(num);
  const double stop = double(ok.size() - 1);
  // (num == 1: the start; else the end exactly and i * step before it)
  const double step = num > 1 ? stop / double(num - 1) : 0.0;
  for (std::size_t i = 0; i < num; ++i)
    rows[i] = ok[num > 1 && i + 1 == num ? ok.size() - 1 : std::size_t(double(i) * step)];
  // distance of each to the nearest other point: a Delaunay neighbour, or
  // 0 for a point with an exact copy
  const PreparedPoints& prep = s.prep;
  std::vector<double> nearest(n, -1.0);  // by internal vertex, -1: not asked
  for (std::size_t r : rows) nearest[std::size_t(prep.internal_ids[r])] = INFINITY;
  const double* p = prep.local.data();
  auto dist = [p](Index a, Index b) {
    const double dx = p[3 * a] - p[3 * b], dy = p[3 * a + 1] - p[3 * b + 1],
                 dz = p[3 * a + 2] - p[3 * b + 2];
    return std::sqrt((dx * dx + dy * dy) + dz * dz);
  };
  std::vector<Index> asked;
  for (std::size_t i = 0; i < n; ++i)
    if (nearest[i] >= 0) asked.push_back(Index(i));
  for (std::size_t i = 0; i < n; ++i) {
    const Index v = s.tt.vertex_of_point[i];
    if (v == Index(i)) continue;
    if (dist(Index(i), v) == 0.0) {  // an exact copy
      if (nearest[i] >= 0) nearest[i] = 0.0;
      if (nearest[std::size_t(v)] >= 0) nearest[std::size_t(v)] = 0.0;
      continue;
    }
    // a point the triangulation left out (qhull's "coplanar"): by brute force
    for (Index a : asked)
      if (a != Index(i)) nearest[std::size_t(a)] = std::min(nearest[std::size_t(a)], dist(a, Index(i)));
    if (nearest[i] > 0)
      for (std::size_t j = 0; j < n; ++j)
        if (j != i) nearest[i] = std::min(nearest[i], dist(Index(i), Index(j)));
  }
  const Index* tets = s.tt.tetrahedra.data();
  for (std::size_t j = 0; j < s.tt.n_tetrahedra(); ++j)
    for (int a = 0; a < 4; ++a) {
      const Index va = tets[4 * j + a];
      if (nearest[std::size_t(va)] <= 0) continue;
      for (int b = 0; b < 4; ++b)
        if (b != a) nearest[std::size_t(va)] = std::min(nearest[std::size_t(va)],
                                                        dist(va, tets[4 * j + b]));
    }
  // both offsets of a sample walk from a tetrahedron of its vertex, the
  // nearest vertex of both (they are half the nearest distance away)
  const PointLocator& loc = s.point_locator();
  std::vector<Index> t_in(num), t_out(num);
  std::vector<double> q(6), local;
  for (std::size_t i = 0; i < num; ++i) {
    const std::size_t r = rows[i];
    const Index vertex = s.tt.vertex_of_point[std::size_t(prep.internal_ids[r])];
    const double eps = 0.5 * nearest[std::size_t(prep.internal_ids[r])] / prep.scale;
    for (int k = 0; k < 3; ++k) {
      const double unit = nrm[3 * r + k] / length[r];
      q[k] = s.input_points[3 * r + k] - eps * unit;
      q[3 + k] = s.input_points[3 * r + k] + eps * unit;
    }
    s.to_local(q.data(), 2, local);
    t_in[i] = loc.locate_from(local.data(), vertex);
    t_out[i] = loc.locate_from(local.data() + 3, vertex);
  }
  for (Index& x : t_out)
    if (x < 0) x = s.infinite();
  t_in.erase(std::remove(t_in.begin(), t_in.end(), Index(-1)), t_in.end());
  t_in = sorted_unique(std::move(t_in));
  t_out = sorted_unique(std::move(t_out));
  const std::vector<Index> clash = set_op(t_in, t_out, 0);
  NormalSeeds out;
  out.clash = std::int64_t(clash.size());
  out.inside = set_op(t_in, clash, 1);
  out.outside = set_op(set_op(t_out, clash, 1), {s.infinite()}, 2);
  return out;
}

}  // namespace

// ------------------------------------------------------------ the labelling

namespace {

// Trusting the labelling (issue 19). Share of the area of the surface
// between its labels lying in triangles whose longest edge exceeds
// kBigEdge x that surface's median: above kCappedShare the labelling may
// have closed an opening with a cap (a warning, or the voids when one stands
// out); above kOpenAreaShare it did (an open scan: SeedError). Measured:
// range scan face000 0.61, a sampled hemisphere 0.33; closed CAD meshes of
// CGAL's data with large flat faces 0.29 (couplingdown) and 0.26
// (rotor_small), every other closed shape of benchmarks/shapes.py at most 0.03.
constexpr double kBigEdge = 8.0;
constexpr double kCappedShare = 0.25;
constexpr double kOpenAreaShare = 0.5;

double bounding_box_diagonal(const double* p, std::size_t n) {
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[3 * i + std::size_t(k)]);
      hi[k] = std::max(hi[k], p[3 * i + std::size_t(k)]);
    }
  double d2 = 0.0;
  for (int k = 0; k < 3; ++k) d2 += (hi[k] - lo[k]) * (hi[k] - lo[k]);
  return std::sqrt(d2);
}

double capped_share(const DualGraph& dual, const double* p, const std::vector<std::int8_t>& labels) {
  std::vector<double> longest, area;
  const std::size_t f = dual.n_triangles();
  for (std::size_t e = 0; e < f; ++e) {
    if (labels[std::size_t(dual.dual_edges[2 * e])] == labels[std::size_t(dual.dual_edges[2 * e + 1])])
      continue;
    const double* a = p + 3 * std::size_t(dual.triangles[3 * e]);
    const double* b = p + 3 * std::size_t(dual.triangles[3 * e + 1]);
    const double* c = p + 3 * std::size_t(dual.triangles[3 * e + 2]);
    double ab = 0, bc = 0, ca = 0, u[3], v[3];
    for (int k = 0; k < 3; ++k) {
      ab += (a[k] - b[k]) * (a[k] - b[k]);
      bc += (b[k] - c[k]) * (b[k] - c[k]);
      ca += (c[k] - a[k]) * (c[k] - a[k]);
      u[k] = b[k] - a[k];
      v[k] = c[k] - a[k];
    }
    const double wx = u[1] * v[2] - u[2] * v[1], wy = u[2] * v[0] - u[0] * v[2],
                 wz = u[0] * v[1] - u[1] * v[0];
    longest.push_back(std::sqrt(std::max(std::max(ab, bc), ca)));
    area.push_back(0.5 * std::sqrt(wx * wx + wy * wy + wz * wz));
  }
  const std::size_t m = longest.size();
  if (m == 0) return 0.0;
  std::vector<double> sorted = longest;  // the median as numpy takes it
  std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(m / 2), sorted.end());
  double median = sorted[m / 2];
  if (m % 2 == 0)
    median = (*std::max_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(m / 2)) +
              median) / 2.0;
  double total = 0.0, big = 0.0;
  for (std::size_t i = 0; i < m; ++i) {
    total += area[i];
    if (longest[i] > kBigEdge * median) big += area[i];
  }
  return total > 0 ? big / total : 0.0;
}

void check_min_persistence(double m) {
  if (!(m >= 1.0))
    throw InvalidInputError("`min_persistence` must be >= 1, got " + detail::python_float(m));
}

// seeds="persistence": the enclosed voids standing out are inside, the
// outside markers outside.
void persistence_seeds(ClosedComplex& c, ClosedComplex::State& s, const ClosedInput& in,
                       const std::vector<Index>& out_tets, SeedReport& r) {
  check_min_persistence(in.min_persistence);
  const std::vector<Void>& all = c.voids(in.top_voids);
  std::size_t chosen = 0;
  while (chosen < all.size() && all[chosen].persistence >= in.min_persistence) ++chosen;
  if (chosen == 0) {
    const double best = all.empty() ? 1.0 : all[0].persistence;
    throw SeedError("no enclosed volume found: the most persistent void has persistence " +
                    format_g("%.3g", best) + " (< min_persistence=" +
                    format_g("%g", in.min_persistence) +
                    "); the cloud is probably an open surface — use the open patch "
                    "(reconstruct_open / 'Lexicographic open patch') or give inside seeds");
  }
  const std::size_t t = s.tt.n_tetrahedra();
  std::vector<char> inside(t + 1, 0);
  const std::size_t shown = std::min(all.size(), chosen + 3);
  for (std::size_t i = 0; i < shown; ++i) {
    r.voids.push_back(all[i]);
    r.void_members.push_back(c.void_members(all[i]));
    if (i < chosen)
      for (Index x : r.void_members.back()) inside[std::size_t(x)] = 1;
  }
  for (Index x : out_tets) inside[std::size_t(x)] = 0;
  std::vector<Index> in_tets;
  for (std::size_t x = 0; x <= t; ++x)
    if (inside[x]) in_tets.push_back(Index(x));
  append(r, in_tets, 1);
  append(r, out_tets, 0);
  r.source = "persistence";
  r.n_used_voids = std::int64_t(chosen);
  std::string top;
  for (std::size_t i = 0; i < std::min(all.size(), chosen + 2); ++i)
    top += (i ? ", " : "") + format_g("%.3g", all[i].persistence);
  r.message = std::to_string(chosen) + " void(s) with persistence >= " +
              format_g("%g", in.min_persistence) +
              " used as inside seeds (top persistences: " + top + ")";
}

// seeds="labelling": the confident tetrahedra of auto_label on both sides,
// the outside markers winning over an inside label. Where the labelling
// cannot be trusted the persistence voids take over:
// - it has no confident inside tetrahedron;
// - its surface closes an opening with big triangles (capped_share), maybe
//   an open scan;
// - it puts most of the standing-out voids (persistence >= min_persistence,
//   born within the cloud's diagonal) outside: noise thicker than the
//   sampling, where the balls no longer see sides.
// With no void standing out, nothing inside or a clear cap is the SeedError
// pointing to the open patch; a smaller cap gets the labelling and a warning.
// The voids are computed only for the checks that read them.
void labelling_seeds(ClosedComplex& c, ClosedComplex::State& s, const ClosedInput& in,
                     const std::vector<Index>& out_tets, SeedReport& r) {
  check_min_persistence(in.min_persistence);
  const std::size_t n = c.n_points(), t = s.tt.n_tetrahedra();
  std::vector<double> hint;  // the normals in the internal numbering
  AutoLabelOptions options;
  options.threads = s.threads;
  if (in.normals) {
    check_points(in.normals, n, "normals", 0);
    hint.resize(3 * n);
    for (std::size_t i = 0; i < n; ++i)
      for (int k = 0; k < 3; ++k)
        hint[3 * i + std::size_t(k)] = in.normals[3 * std::size_t(s.prep.point_ids[i]) + std::size_t(k)];
    options.normals = hint.data();
  }
  options.noise_labels = in.noise_labels;
  AutoLabels lab;
  s.stage("labelling", [&] {
    lab = auto_label(s.prep.local.data(), n, s.tt.tetrahedra.data(), s.tt.neighbors.data(), t,
                     options);
  });
  std::vector<char> outside_marker(t + 1, 0);
  for (Index x : out_tets) outside_marker[std::size_t(x)] = 1;
  std::vector<Index> in_tets, outside;
  for (std::size_t i = 0; i <= t; ++i) {
    if (outside_marker[i]) {
      outside.push_back(Index(i));
    } else if (lab.seed[i]) {
      (lab.labels[i] ? in_tets : outside).push_back(Index(i));
    }
  }
  std::string message =
      "inside/outside labelling: " + std::to_string(in_tets.size()) + " inside / " +
      std::to_string(outside.size()) + " outside seed tetrahedra, " +
      std::to_string(lab.uncertain) + " uncertain (of " + std::to_string(t) + "), " +
      std::to_string(lab.conflicts) + " conflicts";
  if (lab.noise_mode)  // noise_labels.hpp replaced the ball labelling: say so in the log
    message += "; noise wider than the sampling: scale-aware seeds (" +
               std::to_string(lab.enclosed_components) + " enclosed components of big balls, " +
               std::to_string(lab.outliers) + " outliers)";

  const double capped = capped_share(s.graph(), s.prep.local.data(), lab.labels);
  std::string why;
  const std::vector<Void>* all = nullptr;
  // the voids standing out, once. A void born at a circumradius beyond the
  // cloud's diagonal is no cavity: flat sliver tetrahedra in an outside
  // pocket (measured: births 1e10-1e14 at diagonal ~2, persistence up to 3e8
  // on benchmarks/shapes.py's humanoid_vertices and wire_cube_g5_vertices),
  // so it neither judges the labelling nor makes it fall back
  std::vector<std::size_t> chosen;
  double best = 1.0;  // the largest persistence of a cavity
  auto standing_out = [&] {
    if (!all) {
      all = &c.voids(in.top_voids);
      const double diagonal = bounding_box_diagonal(s.prep.local.data(), n);
      for (std::size_t i = 0; i < all->size(); ++i) {
        if ((*all)[i].birth > diagonal) continue;
        best = std::max(best, (*all)[i].persistence);
        if ((*all)[i].persistence >= in.min_persistence) chosen.push_back(i);
      }
    }
    return chosen.size();
  };
  if (in_tets.empty()) {
    why = "no confident inside tetrahedron";
  } else if (capped > kCappedShare) {
    why = format_g("%.0f", 100 * capped) + "% of its surface area in triangles over " +
          format_g("%g", kBigEdge) + "x the median edge: an opening closed by a cap?";
  } else if (standing_out() > 0) {
    std::size_t members = 0, out = 0;
    for (std::size_t i : chosen)
      for (Index x : c.void_members((*all)[i])) {
        ++members;
        out += lab.labels[std::size_t(x)] == 0;
      }
    const double share = members ? double(out) / double(members) : 0.0;
    if (share > 0.5)
      why = "it puts " + format_g("%.0f", 100 * share) +
            "% of the persistent void outside (noise thicker than the sampling?)";
  }
  if (why.empty()) {
    append(r, in_tets, 1);
    append(r, outside, 0);
    r.source = "labelling";
    r.message = message;
    return;
  }
  if (standing_out() > 0) {
    persistence_seeds(c, s, in, out_tets, r);
    r.message = "labelling not trusted (" + why + "); " + r.message;
    return;
  }
  if (capped > kOpenAreaShare || in_tets.empty()) {
    throw SeedError("no enclosed volume found: the inside/outside labelling found " + why +
                    " and the most persistent void has persistence " + format_g("%.3g", best) +
                    " (< min_persistence=" + format_g("%g", in.min_persistence) +
                    "); the cloud is probably an open surface — use the open patch "
                    "(reconstruct_open / 'Lexicographic open patch') or give inside seeds");
  }
  const std::string warning =
      "unsure inside/outside labelling (" + why + "); no void stands out either: used as is; "
      "if the cloud is an open scan, use the open patch (reconstruct_open)";
  append(r, in_tets, 1);
  append(r, outside, 0);
  r.source = "labelling";
  r.message = message + "; " + warning;
  r.warnings.push_back(warning);
}


}  // namespace

// ------------------------------------------------------------ the dispatch

SeedReport ClosedComplex::resolve_seeds(const ClosedInput& in) {
  State& s = *s_;
  const std::lock_guard<std::recursive_mutex> lock(s.mutex);
  const Index inf = s.infinite();
  std::string source = in.seeds;
  if (std::find(std::begin(kSources), std::end(kSources), source) == std::end(kSources))
    throw InvalidInputError(
        "`seeds` must be one of ('auto', 'explicit', 'normals', 'persistence', 'labelling'), "
        "got '" +
        source + "'");
  check_markers(in.inside, "inside");
  check_markers(in.outside, "outside");
  SeedReport r;
  s.stage("seeds", [&] {
    std::vector<Index> out_tets{inf};
    if (!in.outside.empty())
      out_tets = sorted_unique(set_op(out_tets, sorted_unique(located(*this, inf, in.outside,
                                                                      "outside", true)), 2));

    if (!in.regions.empty()) {  // k labels
      if (!in.inside.empty())
        throw InvalidInputError("give either `inside` or `regions`, not both");
      append(r, out_tets, 0);
      for (std::size_t k = 0; k < in.regions.size(); ++k) {
        const std::string name = "regions[" + std::to_string(k) + "]";
        check_markers(in.regions[k], name);
        if (in.regions[k].empty()) throw SeedError("`" + name + "` has no points");
        append(r, sorted_unique(located(*this, inf, in.regions[k], name, false)),
               std::int32_t(k + 1));
      }
      check_disjoint(r, inf);
      r.source = "regions";
      r.message = std::to_string(in.regions.size()) + " regions plus the outside";
      return;
    }
    if (source == "auto")  // issue 19: without inside markers, the labelling
      source = !in.inside.empty() ? "explicit" : "labelling";

    if (source == "labelling") {  // autolabel.hpp, with its trust checks
      labelling_seeds(*this, s, in, out_tets, r);
      return;
    }

    if (source == "explicit") {
      if (in.inside.empty())
        throw SeedError("`seeds='explicit'` needs at least one `inside` point");
      const std::vector<Index> in_tets =
          sorted_unique(located(*this, inf, in.inside, "inside", false));
      append(r, in_tets, 1);
      append(r, out_tets, 0);
      check_disjoint(r, inf);
      r.source = "explicit";
      r.message = std::to_string(in.inside.size() / 3) + " inside point(s) in " +
                  std::to_string(in_tets.size()) + " tetrahedra; outside = infinity + " +
                  std::to_string(out_tets.size() - 1);
      return;
    }

    if (source == "normals") {
      if (!in.normals)
        throw SeedError("`seeds='normals'` needs `normals` (one oriented normal per point)");
      const NormalSeeds ns = normal_seeds(*this, s, in.normals, in.max_normal_seeds);
      if (ns.inside.empty())
        throw SeedError("no inside seed survived from the normals (all offsets fell "
                        "outside the hull or clashed); are the normals oriented outwards?");
      append(r, ns.inside, 1);
      append(r, set_op(ns.outside, out_tets, 2), 0);
      r.source = "normals";
      r.n_conflicts = ns.clash;
      const std::size_t n_out = r.tetrahedra.size() - ns.inside.size();
      r.message = std::to_string(ns.inside.size()) + " inside / " + std::to_string(n_out) +
                  " outside tetrahedra from normal offsets; " + std::to_string(ns.clash) +
                  " conflicting dropped";
      return;
    }

    persistence_seeds(*this, s, in, out_tets, r);
  });
  return r;
}

}  // namespace lexfilter
