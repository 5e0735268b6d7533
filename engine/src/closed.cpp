// The closed pipeline (lexfilter/reconstruction/_closed.py): Delaunay ->
// dual graph -> triangle order -> seeds (seeds.cpp) -> lexicographic cut
// (lexmincut.hpp, Alg 5 and its k-label version; on the kept spanning forest
// when reused) -> cut triangles oriented out of their higher-labelled
// tetrahedron, in the triangle order -> topology.
//
// Each stage below is one function of ClosedComplex or one block of
// reconstruct(), so that clean-ups (make_manifold, insert_skipped_points)
// slot in between the cut and the output.
//
// Memory: the triangles travel as face codes (dual.hpp) from the order to
// the output of a plain cut; the explicit dual graph ((f, 3) triangles,
// (f, 2) dual edges and opposite vertices: 56 bytes a triangle) is built
// only for what walks it (voids, the spanning forest, the clean-ups,
// oriented_faces of a given labelling). A single cut with few seeds orders
// only the triangles between the parts left once every tetrahedron is
// united with its largest neighbour (lexicographic_partition_of_faces_contracted):
// about one in six on a sampled sphere.
#include <algorithm>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "closed_state.hpp"
#include "lexfilter/cleanups.hpp"
#include "lexfilter/lexmincut.hpp"
#include "lexfilter/order.hpp"
#include "lexfilter/threads.hpp"
#include "lexfilter/topology.hpp"
#include "bits.hpp"
#include "parallel.hpp"

namespace lexfilter {

namespace {

// Positions of the outward face of a positively oriented tetrahedron
// opposite its vertex k: (k+1, k+2, k+3) faces out for even k, in for odd.
inline void outward_face(const Index* tet, int k, Index out[3]) {
  out[0] = tet[(k + 1) & 3];
  out[1] = tet[(k + 2) & 3];
  out[2] = tet[(k + 3) & 3];
  if (k & 1) std::swap(out[1], out[2]);
}

// rotated (orientation kept) so that the smallest index comes first
inline void smallest_first(Index f[3]) {
  if (f[1] < f[0] && f[1] < f[2]) {
    std::rotate(f, f + 1, f + 3);
  } else if (f[2] < f[0] && f[2] < f[1]) {
    std::rotate(f, f + 2, f + 3);
  }
}

// The labelling's seeds are guesses. Where its cut pinches (an edge in four
// or more faces, a vertex whose faces form two fans), seeds on both sides of
// the pinch force it: the seeds in the tetrahedra around the pinch (holding
// both ends of the edge; the pinched vertex's star) are removed, the
// infinite vertex kept, and the cut is rerun on the rest. The result stays
// the lexicographic optimum of the seeds that remain (make_manifold instead
// relabels tetrahedra after the cut). Returns how many seeds were removed.
//
// The tetrahedra around the pinches come from one pass over all of them
// with the pinches' vertices marked (a few thousand of a million): no star
// lists of every vertex.
std::size_t drop_seeds_at_pinches(const Pinches& p, const Index* tets, std::size_t t,
                                  const std::vector<Index>& internal_ids, Index infinite,
                                  SeedReport& seeds, int threads) {
  constexpr std::uint8_t kPinched = 1, kEdgeEnd = 2;
  std::vector<std::uint8_t> mark(internal_ids.size(), 0);
  std::vector<std::pair<Index, Index>> edges;  // (smaller, larger) internal vertex
  for (std::size_t e = 0; 2 * e < p.edges.size(); ++e) {
    const Index a = internal_ids[std::size_t(p.edges[2 * e])];
    const Index b = internal_ids[std::size_t(p.edges[2 * e + 1])];
    edges.emplace_back(std::min(a, b), std::max(a, b));
    mark[std::size_t(a)] |= kEdgeEnd;
    mark[std::size_t(b)] |= kEdgeEnd;
  }
  std::sort(edges.begin(), edges.end());
  for (const std::int64_t row : p.vertices)
    mark[std::size_t(internal_ids[std::size_t(row)])] |= kPinched;
  std::vector<std::uint8_t> near(t, 0);
  detail::for_each_index(threads, t, [&](std::size_t i) {
    const Index* q = tets + 4 * i;
    const std::uint8_t m[4] = {mark[std::size_t(q[0])], mark[std::size_t(q[1])],
                               mark[std::size_t(q[2])], mark[std::size_t(q[3])]};
    if ((m[0] | m[1] | m[2] | m[3]) & kPinched) {  // in a pinched vertex's star
      near[i] = 1;
      return;
    }
    for (int x = 0; x < 4; ++x)  // holding both ends of a pinched edge
      for (int y = x + 1; y < 4; ++y)
        if ((m[x] & m[y] & kEdgeEnd) &&
            std::binary_search(edges.begin(), edges.end(),
                               std::make_pair(std::min(q[x], q[y]), std::max(q[x], q[y])))) {
          near[i] = 1;
          return;
        }
  }, 1 << 14);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < seeds.tetrahedra.size(); ++i) {
    const Index x = seeds.tetrahedra[i];
    if (x != infinite && near[std::size_t(x)]) continue;
    seeds.tetrahedra[kept] = x;
    seeds.labels[kept++] = seeds.labels[i];
  }
  const std::size_t removed = seeds.tetrahedra.size() - kept;
  seeds.tetrahedra.resize(kept);
  seeds.labels.resize(kept);
  return removed;
}

// Rounds of drop_seeds_at_pinches before the cut is left as it is (pinches
// near the labelling's seeds are few: porous_g64 needs one round for 3 edges);
// the rounds also stop once one does not halve the pinches
constexpr int kMaxPinchRounds = 8;

}  // namespace

// ------------------------------------------------------------ stages

void ClosedComplex::State::to_local(const double* q, std::size_t k,
                                    std::vector<double>& out) const {
  out.resize(3 * k);
  for (std::size_t i = 0; i < 3 * k; ++i) {
    out[i] = q[i] - prep.centroid[i % 3];
    if (prep.scale != 1.0) out[i] *= prep.scale;
  }
}

std::size_t ClosedComplex::State::triangle_count() {
  if (has_codes) return codes.size();
  if (has_dual) return dual.n_triangles();
  if (n_listed < 0)
    n_listed = std::int64_t(count_listed_faces(tt.neighbors.data(), tt.n_tetrahedra(),
                                               stage_threads(threads, tt.n_tetrahedra())));
  return std::size_t(n_listed);
}

const DualGraph& ClosedComplex::State::graph() {
  if (!has_dual)
    stage("dual_graph", [&] {
      dual = dual_graph(tt.tetrahedra.data(), tt.neighbors.data(), tt.n_tetrahedra(),
                        stage_threads(threads, tt.n_tetrahedra()));
      has_dual = true;
    });
  return dual;
}

const std::vector<FaceCode>& ClosedComplex::State::face_codes() {
  if (!has_codes)
    stage("order", [&] {
      // the tie rule compares the caller's indices: point_ids as the vertex numbers
      codes = face_order(prep.local.data(), tt.tetrahedra.data(), tt.neighbors.data(),
                         tt.n_tetrahedra(), stage_threads(threads, 2 * tt.n_tetrahedra()),
                         prep.point_ids.data());
      has_codes = true;
    });
  return codes;
}

const std::vector<std::int8_t>& ClosedComplex::State::largest_faces() {
  if (!has_up)
    stage("order", [&] {
      up = heaviest_faces(prep.local.data(), tt.tetrahedra.data(), tt.n_tetrahedra(),
                          stage_threads(threads, 2 * tt.n_tetrahedra()), prep.point_ids.data());
      has_up = true;
    });
  return up;
}

std::vector<FaceCode> ClosedComplex::State::face_codes_between(const std::int32_t* part) const {
  return face_order(prep.local.data(), tt.tetrahedra.data(), tt.neighbors.data(),
                    tt.n_tetrahedra(), stage_threads(threads, 2 * tt.n_tetrahedra()),
                    prep.point_ids.data(), part);
}

std::vector<std::int32_t> ClosedComplex::State::faces_of_cut(const FaceCut& cut,
                                                          std::vector<std::int32_t>* local) const {
  const std::size_t m = cut.codes.size();
  std::vector<std::int32_t> faces(3 * m);
  if (local) local->resize(3 * m);
  faces_of_codes(cut.codes.data(), cut.first_larger.data(), m, faces.data(),
                 local ? local->data() : nullptr);
  return faces;
}

void ClosedComplex::State::faces_of_codes(const FaceCode* codes, const std::uint8_t* first_larger,
                                          std::size_t m, std::int32_t* faces,
                                          std::int32_t* local) const {
  const Index* tets = tt.tetrahedra.data();
  const Index* nbrs = tt.neighbors.data();
  const Index* ids = prep.point_ids.data();
  // the codes are in the order, scattered in memory: a code's tetrahedron
  // and neighbour are prefetched kAhead faces ahead, the neighbour's own
  // rows (read when it carries the higher label) kAhead / 2 ahead
  constexpr std::size_t kAhead = 16;
  for (std::size_t i = 0; i < m; ++i) {
    if (i + kAhead < m) {
      const FaceCode ahead = codes[i + kAhead];
      __builtin_prefetch(tets + 4 * std::size_t(ahead >> 2));
      __builtin_prefetch(nbrs + ahead);
    }
    if (i + kAhead / 2 < m && !first_larger[i + kAhead / 2]) {
      const Index j = nbrs[codes[i + kAhead / 2]];
      if (j >= 0) {
        __builtin_prefetch(tets + 4 * std::size_t(j));
        __builtin_prefetch(nbrs + 4 * std::size_t(j));
      }
    }
    const FaceCode c = codes[i];
    Index x = Index(c >> 2);
    int k = int(c & 3);
    bool flip = false;
    if (!first_larger[i]) {  // the higher label across the face
      const Index j = nbrs[c];
      if (j < 0) {
        flip = true;  // the outside labelled higher (given seeds): face into x
      } else {
        // x's face in j: the last match, as dual_graph's opposite vertex
        k = 3;
        while (k > 0 && nbrs[4 * std::size_t(j) + k] != x) --k;
        x = j;
      }
    }
    Index* face = faces + 3 * i;
    outward_face(tets + 4 * std::size_t(x), k, face);
    if (!signs.empty() && signs[std::size_t(x)] < 0) flip = !flip;
    if (flip) std::swap(face[1], face[2]);
    if (local) std::copy(face, face + 3, local + 3 * i);
    for (int a = 0; a < 3; ++a) face[a] = ids[std::size_t(face[a])];
    smallest_first(face);
  }
}

const PointLocator& ClosedComplex::State::point_locator() {
  if (!locator)
    stage("locator", [&] {
      locator = std::make_unique<PointLocator>(prep.local.data(), prep.local.size() / 3,
                                               tt.tetrahedra.data(), tt.neighbors.data(),
                                               tt.n_tetrahedra());
    });
  return *locator;
}

ClosedComplex::ClosedComplex(const double* points, std::size_t n, int threads,
                             const Progress& progress)
    : s_(std::make_unique<State>()) {
  check_points(points, n, "points");
  State& s = *s_;
  s.progress = progress;
  s.threads = stage_threads(threads, n);
  s.input_points.assign(points, points + 3 * n);
  s.stage("delaunay", [&] {
    s.prep = prepare_points(points, n);
    DelaunayOptions options;
    options.threads = s.threads;
    s.tt = delaunay_3d(s.prep.local.data(), n, options);
    for (std::size_t i = 0; i < n; ++i)
      if (s.tt.vertex_of_point[i] != Index(i)) s.dropped_rows.push_back(s.prep.point_ids[i]);
    std::sort(s.dropped_rows.begin(), s.dropped_rows.end());
  });
  s.progress = {};
}

ClosedComplex::ClosedComplex(const AdoptedTriangulation& a, int threads)
    : s_(std::make_unique<State>()) {
  State& s = *s_;
  const std::size_t n = a.n_points, t = a.n_tets;
  s.threads = stage_threads(threads, n);
  s.input_points.assign(a.points, a.points + 3 * n);
  std::copy(a.centroid, a.centroid + 3, s.prep.centroid);
  s.prep.scale = a.scale;
  s.prep.local.assign(a.local, a.local + 3 * n);
  s.prep.point_ids.assign(a.point_ids, a.point_ids + n);
  s.prep.internal_ids.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Index row = a.point_ids[i];
    if (row < 0 || std::size_t(row) >= n) throw InvalidInputError("`point_ids` is not a permutation");
    s.prep.internal_ids[std::size_t(row)] = Index(i);
  }
  s.tt.tetrahedra.assign(a.tetrahedra, a.tetrahedra + 4 * t);
  s.tt.neighbors.assign(a.neighbors, a.neighbors + 4 * t);
  for (Index v : s.tt.tetrahedra)
    if (v < 0 || std::size_t(v) >= n) throw InvalidInputError("`tetrahedra` has a vertex out of range");
  s.tt.vertex_of_point.assign(a.vertex_of_point, a.vertex_of_point + n);
  if (a.signs) s.signs.assign(a.signs, a.signs + t);
  for (std::size_t i = 0; i < n; ++i)
    if (s.tt.vertex_of_point[i] != Index(i)) s.dropped_rows.push_back(s.prep.point_ids[i]);
  std::sort(s.dropped_rows.begin(), s.dropped_rows.end());
  // built now: it checks that the neighbours are symmetric (InvalidInputError),
  // which face_order takes for granted
  s.graph();
}

ClosedComplex::~ClosedComplex() = default;

std::size_t ClosedComplex::n_points() const { return s_->prep.point_ids.size(); }
const PreparedPoints& ClosedComplex::prepared() const { return s_->prep; }
const Tetrahedralization& ClosedComplex::tetrahedralization() const { return s_->tt; }
const DualGraph& ClosedComplex::dual() {
  const std::lock_guard<std::recursive_mutex> lock(s_->mutex);
  return s_->graph();
}
const std::vector<Index>& ClosedComplex::dropped_points() const { return s_->dropped_rows; }
const std::vector<std::pair<std::string, double>>& ClosedComplex::stage_timings() const {
  return s_->timings;
}

const std::vector<Index>& ClosedComplex::order() {
  State& s = *s_;
  const std::lock_guard<std::recursive_mutex> lock(s.mutex);
  if (!s.has_order) {
    const std::vector<FaceCode>& codes = s.face_codes();
    // dual graph row of each code: the tetrahedra list their faces in row order
    const std::size_t t = s.tt.n_tetrahedra();
    const Index* nbrs = s.tt.neighbors.data();
    std::vector<std::uint32_t> row(4 * t);
    std::uint32_t next = 0;
    for (std::size_t i = 0; i < t; ++i)
      for (int k = 0; k < 4; ++k) {
        const Index j = nbrs[4 * i + k];
        row[4 * i + k] = next;
        next += (j < 0 || std::size_t(j) > i);
      }
    s.order.resize(codes.size());
    for (std::size_t r = 0; r < codes.size(); ++r) s.order[r] = Index(row[codes[r]]);
    s.has_order = true;
  }
  return s.order;
}

const std::vector<double>& ClosedComplex::tet_values() {
  State& s = *s_;
  const std::lock_guard<std::recursive_mutex> lock(s.mutex);
  if (!s.has_values)
    s.stage("filtration_values", [&] {
      delaunay_radius_values(s.prep.local.data(), s.tt.tetrahedra.data(), s.tt.n_tetrahedra(),
                             s.graph(), s.tet_values, s.triangle_values,
                             stage_threads(s.threads, s.triangle_count()));
      s.has_values = true;
    });
  return s.tet_values;
}

const std::vector<double>& ClosedComplex::triangle_values() {
  const std::lock_guard<std::recursive_mutex> lock(s_->mutex);
  tet_values();
  return s_->triangle_values;
}

const std::vector<Void>& ClosedComplex::voids(std::size_t top) {
  State& s = *s_;
  const std::lock_guard<std::recursive_mutex> lock(s.mutex);
  auto it = s.voids.find(top);
  if (it != s.voids.end()) return it->second;
  tet_values();
  std::vector<Void> found;
  const std::string name = "voids_" + std::to_string(top);
  s.stage(name.c_str(), [&] {
    found = persistent_voids(s.tt.tetrahedra.data(), s.prep.local.data(), s.tt.n_tetrahedra(),
                             s.graph(), s.tet_values, s.triangle_values, top,
                             stage_threads(s.threads, s.triangle_count()));
  });
  return s.voids.emplace(top, std::move(found)).first->second;
}

std::vector<Index> ClosedComplex::void_members(const Void& v) {
  State& s = *s_;
  const std::lock_guard<std::recursive_mutex> lock(s.mutex);
  tet_values();
  if (v.tetrahedron < 0 || std::size_t(v.tetrahedron) >= s.tt.n_tetrahedra() ||
      v.death_triangle < 0 || std::size_t(v.death_triangle) >= s.triangle_count())
    throw InvalidInputError("the void does not belong to this complex");
  if (!s.members)
    s.members = std::make_unique<VoidMembers>(s.tt.neighbors.data(), s.tt.n_tetrahedra(),
                                              s.triangle_values.data());
  return (*s.members)(v);
}

std::vector<Index> ClosedComplex::locate(const double* xyz, std::size_t k) {
  State& s = *s_;
  const std::lock_guard<std::recursive_mutex> lock(s.mutex);
  const PointLocator& loc = s.point_locator();
  std::vector<double> local;
  s.to_local(xyz, k, local);
  std::vector<Index> out(k);
  for (std::size_t i = 0; i < k; ++i) out[i] = loc.locate(local.data() + 3 * i);
  return out;
}

namespace {

// The cut triangles of a labelling (labels differ across the dual edge),
// each oriented out of its higher-labelled tetrahedron, in two passes that
// read the big arrays in sequence: the rows of the dual graph in their own
// order (a tetrahedron's rows are adjacent, so its labels and vertices are
// near), then the triangle order, which only tests bits of a row bitmap
// (with running counts: f / 4 bytes, in cache) and gathers the few cut
// faces. One pass along the order touching rows, labels and tetrahedra at
// random cost three times as much at 1M points (0.8 s against 0.23 s).
std::vector<std::int32_t> cut_faces(const ClosedComplex::State& s, const std::vector<Index>& ord,
                                    const std::int32_t* labels) {
  const std::size_t f = s.dual.n_triangles();
  const Index* rows = s.dual.dual_edges.data();
  const Index* opposite = s.dual.opposite.data();
  const Index* tets = s.tt.tetrahedra.data();
  const bool signed_rows = !s.signs.empty();
  std::vector<std::uint64_t> bits((f + 63) / 64, 0);
  std::vector<Index> by_row;
  by_row.reserve(3 * (f / 8 + 16));
  for (std::size_t e = 0; e < f; ++e) {
    const Index u = rows[2 * e], v = rows[2 * e + 1];
    const std::int32_t lu = labels[u], lv = labels[v];
    if (lu == lv) continue;
    bits[e >> 6] |= std::uint64_t{1} << (e & 63);
    // out of the higher label; when that is the outside (v == n_tets, as a
    // given labelling may have it), into u
    const bool outside_higher = lv > lu && v == s.dual.n_tets;
    const bool first = lu > lv || outside_higher;
    const Index x = first ? u : v;
    const Index o = opposite[2 * e + (first ? 0 : 1)];
    const Index* tet = tets + 4 * std::size_t(x);
    int k = 0;
    while (tet[k] != o) ++k;
    Index face[3];
    outward_face(tet, k, face);
    const bool negative = signed_rows && s.signs[std::size_t(x)] < 0;
    if (negative != outside_higher) std::swap(face[1], face[2]);
    by_row.insert(by_row.end(), face, face + 3);
  }
  // rank of a cut row among the cut rows: set bits before its word + in it;
  // word and count side by side, one cache line per test
  struct Word {
    std::uint64_t bits;
    std::uint64_t before;
  };
  std::vector<Word> words(bits.size());
  std::uint64_t count = 0;
  for (std::size_t w = 0; w < bits.size(); ++w) {
    words[w] = {bits[w], count};
    count += detail::popcount64(bits[w]);
  }
  std::vector<std::uint64_t>().swap(bits);
  // the cut rows in the triangle order, without a branch per triangle (a
  // cut is one triangle in seven, at random: the branch would mispredict)
  std::vector<std::uint32_t> rank_rows(count + 1);
  std::size_t k = 0;
  for (const Index e : ord) {
    const Word& w = words[std::size_t(e) >> 6];
    const unsigned b = unsigned(e) & 63;
    const std::uint64_t below = w.bits & ((std::uint64_t{1} << b) - 1);
    rank_rows[k] = std::uint32_t(w.before + detail::popcount64(below));
    k += (w.bits >> b) & 1;
  }
  std::vector<Word>().swap(words);
  const Index* ids = s.prep.point_ids.data();
  std::vector<std::int32_t> faces(3 * count);
  constexpr std::size_t kAhead = 16;  // the rows are at random: their loads ahead
  for (std::size_t i = 0; i < count; ++i) {
    if (i + kAhead < count)
      __builtin_prefetch(by_row.data() + 3 * std::size_t(rank_rows[i + kAhead]));
    const Index* r = by_row.data() + 3 * std::size_t(rank_rows[i]);
    Index face[3] = {ids[std::size_t(r[0])], ids[std::size_t(r[1])], ids[std::size_t(r[2])]};
    smallest_first(face);
    std::copy(face, face + 3, faces.data() + 3 * i);
  }
  return faces;
}

// The faces of a cut on the codes built on a second thread while the
// union-find runs: each run of the cut (FaceCutObserver, largest first)
// goes through faces_of_codes on the worker as soon as it is found; after
// the cut both threads build the runs left, then put the faces of all runs
// in the triangle order (the reverse of the runs'), this thread the faces
// and the worker the local faces. faces_of_cut's output, bit for bit. The
// worker is stopped and joined on every way out (the destructor: an error
// of the cut, a cancelled stage); its own error is rethrown by finish().
class FacesAlongside {
 public:
  // with_local: also the local faces (faces_of_cut's `local`)
  FacesAlongside(const ClosedComplex::State& s, bool with_local)
      : s_(s), with_local_(with_local), worker_([this] { work(); }) {}
  ~FacesAlongside() {
    if (!worker_.joinable()) return;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      closed_ = cancelled_ = true;
    }
    wake_.notify_all();
    worker_.join();
  }
  FacesAlongside(const FacesAlongside&) = delete;
  FacesAlongside& operator=(const FacesAlongside&) = delete;

  // the cut's observer: hands each run to the worker (on the cutting thread)
  FaceCutObserver observer() {
    return [this](FaceCut& cut, bool last) {
      Run run;
      run.codes.swap(cut.codes);
      run.first_larger.swap(cut.first_larger);
      bool wake = false;
      {
        const std::lock_guard<std::mutex> lock(mutex_);
        runs_.push_back(std::move(run));
        if (last) closed_ = true;
        wake = last || runs_.size() - taken_ >= kWakeRuns;
      }
      if (wake) wake_.notify_all();
    };
  }

  // after the cut: its faces (faces_of_cut(cut, local))
  std::vector<std::int32_t> finish(std::vector<std::int32_t>* local) {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;  // (the cut's last run did so already)
    }
    wake_.notify_all();
    while (Run* run = take(false)) build(*run);
    std::vector<std::int32_t> faces;
    if (all_built()) in_order(&Run::faces, faces);  // the worker orders the local faces
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return done_; });
    }
    worker_.join();
    if (error_) std::rethrow_exception(error_);
    if (local) *local = std::move(local_);
    return faces;
  }

 private:
  struct Run {
    std::vector<FaceCode> codes;
    std::vector<std::uint8_t> first_larger;
    std::vector<std::int32_t> faces, local;  // built from the codes
  };

  // the next run to build, or null when none is left (or when cancelled);
  // the worker waits for kWakeRuns of them while the cut runs
  Run* take(bool wait) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (wait && taken_ == runs_.size())
      wake_.wait(lock, [&] { return runs_.size() - taken_ >= kWakeRuns || closed_; });
    if (cancelled_ || taken_ == runs_.size()) return nullptr;
    return &runs_[taken_++];  // a deque's elements stay where they are
  }

  void build(Run& run) {
    const std::size_t m = run.codes.size();
    run.faces.resize(3 * m);
    if (with_local_) run.local.resize(3 * m);
    s_.faces_of_codes(run.codes.data(), run.first_larger.data(), m, run.faces.data(),
                      with_local_ ? run.local.data() : nullptr);
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      ++built_;
    }
    wake_.notify_all();
  }

  // waits until the other thread has built its last run; false when the
  // worker failed or is cancelled. After it, no run comes or changes any
  // more: the queue is read without the lock
  bool all_built() {
    std::unique_lock<std::mutex> lock(mutex_);
    wake_.wait(lock, [&] { return built_ == runs_.size() || failed_ || cancelled_; });
    return !failed_ && !cancelled_;
  }

  // the runs' faces (or local faces) as one array in the triangle order;
  // each run's own array is freed once copied
  void in_order(std::vector<std::int32_t> Run::*part, std::vector<std::int32_t>& out) {
    std::size_t m = 0;
    for (const Run& r : runs_) m += r.codes.size();
    out.resize(3 * m);
    std::int32_t* to = out.data() + 3 * m;
    for (Run& r : runs_) {
      const std::int32_t* from = (r.*part).data();
      for (std::size_t i = 0; i < r.codes.size(); ++i) {
        to -= 3;
        std::copy(from + 3 * i, from + 3 * i + 3, to);
      }
      std::vector<std::int32_t>().swap(r.*part);
    }
  }

  void work() {
    try {
      while (Run* run = take(true)) build(*run);
      if (all_built() && with_local_) in_order(&Run::local, local_);
    } catch (...) {
      error_ = std::current_exception();
    }
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      failed_ = error_ != nullptr;
      done_ = true;
    }
    wake_.notify_all();
  }

  // runs queued before the worker is woken: a wake-up per run switches
  // threads 440 times at 1M points, which costs the cut on a busy core
  static constexpr std::size_t kWakeRuns = 8;

  const ClosedComplex::State& s_;
  const bool with_local_;
  std::mutex mutex_;
  std::condition_variable wake_;
  // mutex_ guards the queue and the counts; a taken run is its taker's
  std::deque<Run> runs_;
  std::size_t taken_ = 0, built_ = 0;
  bool closed_ = false, cancelled_ = false, failed_ = false, done_ = false;
  std::exception_ptr error_;         // the worker's, read once it is done
  std::vector<std::int32_t> local_;  // the worker's until it is done
  std::thread worker_;               // last: starts once the members above exist
};

// triangles from which a cut on the codes builds its faces alongside (on
// two threads; below, the worker's start would cost more than it saves)
constexpr std::size_t kAlongsideTriangles = 16 * kFaceCutRun;

}  // namespace

std::vector<std::int32_t> ClosedComplex::oriented_faces(const std::int32_t* labels) {
  State& s = *s_;
  const std::lock_guard<std::recursive_mutex> lock(s.mutex);
  s.graph();  // built on first use
  return cut_faces(s, order(), labels);
}

// ------------------------------------------------------------ one call

ClosedResult ClosedComplex::reconstruct(const ClosedInput& input, bool reuse,
                                        const Progress& progress) {
  State& s = *s_;
  const std::lock_guard<std::recursive_mutex> lock(s.mutex);
  s.progress = progress;
  struct Reset {
    State& s;
    ~Reset() { s.progress = {}; }
  } reset{s};
  const std::size_t first_timing = s.timings.size();
  ClosedResult result;
  const std::size_t t = s.tt.n_tetrahedra(), n = n_points();
  result.n_tetrahedra = std::int64_t(t);
  result.n_triangles = std::int64_t(s.triangle_count());
  result.dropped_points = s.dropped_rows;
  result.points_dropped = std::int64_t(s.dropped_rows.size());

  // seeds (the one dispatch over the seed sources, seeds.cpp)
  result.seeds = resolve_seeds(input);
  auto count_seeds = [&] {  // again after drop_seeds_at_pinches
    result.inside_seeds = result.outside_seeds = 0;
    for (std::int32_t l : result.seeds.labels)
      (l > 0 ? result.inside_seeds : result.outside_seeds)++;
  };
  count_seeds();
  result.seed_message = result.seeds.message;

  // after the output, whichever way the cut went (the topology of the plain
  // cut's faces may be known already: has_topology)
  std::vector<std::int32_t> labels(t + 1);
  // the output faces in the internal numbering, when the output stage kept
  // them: the same counts (they do not depend on the vertex numbers), and
  // the Morton numbering keeps the topology's passes over the vertices local
  std::vector<std::int32_t> local_faces;
  auto final_faces = [&]() -> const std::vector<std::int32_t>& {
    return local_faces.empty() ? result.faces : local_faces;
  };
  bool has_topology = false;
  auto topology_of_faces = [&] {
    s.stage("topology", [&] {
      result.topology =
          surface_topology(final_faces().data(), final_faces().size() / 3, s.threads);
    });
    has_topology = true;
  };
  auto finish = [&] {
    if (!has_topology) topology_of_faces();
    // the vertices on a face are input points one to one
    result.points_used = result.topology.n_vertices;
    std::vector<std::int32_t>().swap(local_faces);
    labels.resize(t);
    result.tet_labels = std::move(labels);
    result.timings.assign(s.timings.begin() + std::ptrdiff_t(first_timing), s.timings.end());
    return std::move(result);
  };

  // the lexicographic cut
  auto seed_view = [&] {
    return LabelledSeeds{{result.seeds.tetrahedra.data(), result.seeds.tetrahedra.size()},
                         {result.seeds.labels.data(), result.seeds.labels.size()}};
  };
  const bool plain = !reuse && !input.make_manifold && !input.insert_skipped_points;
  const bool guessed = result.seeds.source == "labelling";
  // On the face codes: no dual graph, no (f,) cut mask; the cut comes out
  // in the order with its sides, the same faces as oriented_faces(labels).
  // One cut with few seeds (markers, voids): each tetrahedron united first
  // with its largest neighbour, only the faces between the parts so made
  // are ordered and visited (on a 1M sphere about one in six). The
  // labelling seeds most tetrahedra (24.6k of 25k on bench_autolabel's 5k
  // sphere), which are not united so, and its seeds are cut again after
  // each round of pinches: on the whole order, made once.
  const bool contracted = plain && !guessed;
  const std::vector<std::int8_t>* up = contracted ? &s.largest_faces() : nullptr;
  const std::vector<FaceCode>* codes = guessed ? &s.face_codes() : nullptr;
  auto cut_on_codes = [&](const FaceCutObserver& found = nullptr) {
    if (!contracted)
      return lexicographic_partition_of_faces(s.tt.neighbors.data(), t,
                                              {codes->data(), codes->size()}, seed_view(),
                                              labels.data(), found);
    return lexicographic_partition_of_faces_contracted(
        s.tt.neighbors.data(), t, up->data(), seed_view(),
        [&](const std::int32_t* part) { return s.face_codes_between(part); },
        stage_threads(s.threads, t), labels.data(), found);
  };
  // the same with its faces (faces_of_cut) built alongside on a second
  // thread when there is one: cut_for_faces() starts the worker (kept in
  // `alongside`) and runs the cut, faces_of() returns the faces
  std::unique_ptr<FacesAlongside> alongside;
  auto cut_for_faces = [&](bool with_local) {
    alongside.reset();
    if (s.threads < 2 || 2 * t < kAlongsideTriangles) return cut_on_codes();
    alongside = std::make_unique<FacesAlongside>(s, with_local);
    return cut_on_codes(alongside->observer());
  };
  auto faces_of = [&](const FaceCut& cut, std::vector<std::int32_t>* local) {
    if (!alongside) return s.faces_of_cut(cut, local);
    std::vector<std::int32_t> faces = alongside->finish(local);
    alongside.reset();
    return faces;
  };
  // the faces of a new cut on the codes, and their topology
  auto recut = [&] {
    result.faces = faces_of(cut_for_faces(false), nullptr);
    result.topology = surface_topology(result.faces.data(), result.faces.size() / 3, s.threads);
  };
  auto count = [&] {  // the pinches of the cut
    return result.topology.non_manifold_edges + result.topology.non_manifold_vertices;
  };
  auto pinched = [&] { return count() > 0; };
  // drop_seeds_at_pinches until the cut of result.faces (its topology known)
  // no longer pinches near a seed
  auto unpinch = [&] {
    std::size_t removed = 0;
    int rounds = 0;
    std::vector<std::int32_t>().swap(local_faces);  // result.faces changes below
    std::string counts = std::to_string(count());  // the pinches after each round
    while (pinched() && rounds < kMaxPinchRounds) {
      const Pinches p = pinches(result.faces.data(), result.faces.size() / 3, s.threads);
      const std::size_t k = drop_seeds_at_pinches(p, s.tt.tetrahedra.data(), t, s.prep.internal_ids,
                                                  s.infinite(), result.seeds,
                                                  stage_threads(s.threads, t));
      if (k == 0) break;  // the cut pinches away from every seed
      removed += k;
      ++rounds;
      const std::int64_t before = count();
      recut();
      counts += " -> " + std::to_string(count());
      // pinches that do not at least halve are the noise's, not the seeds'
      // (a noisy 1M sphere: thousands of them, each round a full cut)
      if (2 * count() > before) break;
    }
    if (removed == 0) return;
    count_seeds();
    std::string line = "; " + std::to_string(removed) +
                       " seed tetrahedra around pinches of the cut left to it (pinches " +
                       counts + ")";
    if (pinched())
      line += ", " + std::to_string(result.topology.non_manifold_edges) +
              " non-manifold edges and " + std::to_string(result.topology.non_manifold_vertices) +
              " vertices remain (make_manifold repairs them)";
    // before the warnings, which end the message
    std::string& message = result.seeds.message;
    const std::size_t at = result.seeds.warnings.empty()
                               ? std::string::npos
                               : message.rfind("; " + result.seeds.warnings.front());
    message.insert(at == std::string::npos ? message.size() : at, line);
    result.seed_message = message;
  };
  if (plain) {
    FaceCut cut;
    // on two threads "cut" is the pass with the faces built alongside,
    // "output" the wait for what is left (the last run, the faces in order)
    s.stage("cut", [&] { cut = cut_for_faces(true); });
    s.stage("output", [&] { result.faces = faces_of(cut, &local_faces); });
    if (guessed) {
      topology_of_faces();
      if (pinched()) s.stage("pinches", unpinch);
    }
    return finish();
  }
  if (guessed)  // the seeds first, then the cut below with the clean-ups
    s.stage("pinches", [&] {
      recut();
      unpinch();
    });

  // on the dual graph: the spanning forest (reuse), the clean-ups
  const LabelledSeeds seeds = seed_view();
  s.graph();
  const std::vector<Index>& ord = order();
  std::vector<std::uint8_t> cut(s.dual.n_triangles());
  OrderedGraph<Index, Index> graph;
  graph.n_vertices = std::int64_t(t) + 1;
  graph.edges = {s.dual.dual_edges.data(), s.dual.dual_edges.size()};
  graph.order = {ord.data(), ord.size()};
  graph.order_is_permutation = true;  // the complex's own order
  graph.threads = s.threads;
  if (reuse && !s.has_forest)
    s.stage("forest", [&] {
      s.forest.resize(2 * std::min(s.dual.n_triangles(), t));
      const std::int64_t k = maximum_spanning_forest(graph, s.forest.data());
      s.forest.resize(2 * std::size_t(k));
      s.has_forest = true;
    });
  s.stage("cut", [&] {
    if (reuse)
      partition_on_forest(graph.n_vertices, View<std::int32_t>{s.forest.data(), s.forest.size()},
                          graph.edges, seeds, labels.data(), cut.data());
    else
      lexicographic_partition(graph, seeds, labels.data(), cut.data());
  });

  // the optional clean-ups (cleanups.hpp), in _closed.py's order: the
  // repair first, then the insertion (its moves keep a 2-manifold one)
  if (input.make_manifold || input.insert_skipped_points) {
    const std::size_t f = s.dual.n_triangles();
    const TetMesh mesh{s.tt.tetrahedra.data(), s.tt.neighbors.data(), t, n,
                       s.dual.triangles.data(), s.dual.dual_edges.data(), f};
    const VertexTetrahedra around = vertex_tetrahedra(s.tt.tetrahedra.data(), t, n, s.threads);
    if (input.make_manifold)
      s.stage("repair", [&] { result.manifold = make_manifold_labels(mesh, around, labels); });
    if (input.insert_skipped_points)
      s.stage("insertion", [&] {
        std::vector<Index> rank(f);
        for (std::size_t i = 0; i < f; ++i) rank[std::size_t(ord[i])] = Index(i);
        // the labelling's seeds are guesses, not the user's: only the outside stays fixed
        const Index inf = Index(t);
        const bool guessed = result.seeds.source == "labelling";
        const Index* fixed = guessed ? &inf : result.seeds.tetrahedra.data();
        const std::size_t n_fixed = guessed ? 1 : result.seeds.tetrahedra.size();
        // visited in input order (point_ids: the input row of each vertex)
        result.insertion = insert_skipped_points(mesh, around, rank.data(),
                                                 s.prep.point_ids.data(), fixed, n_fixed, labels);
      });
  }

  s.stage("output", [&] { result.faces = oriented_faces(labels.data()); });
  return finish();
}

ClosedResult reconstruct_closed(const ClosedInput& input, const Progress& progress) {
  ClosedComplex complex(input.points, input.n_points, input.threads, progress);
  const std::size_t built = complex.stage_timings().size();
  ClosedResult r = complex.reconstruct(input, false, progress);
  // the construction's stages first
  const auto& all = complex.stage_timings();
  std::vector<std::pair<std::string, double>> timings(all.begin(),
                                                      all.begin() + std::ptrdiff_t(built));
  timings.insert(timings.end(), r.timings.begin(), r.timings.end());
  r.timings = std::move(timings);
  return r;
}

}  // namespace lexfilter
