// What a ClosedComplex keeps (closed.cpp: stages and the cut; seeds.cpp:
// the seed sources). Internal to the engine.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "lexfilter/closed.hpp"
#include "lexfilter/errors.hpp"
#include "lexfilter/lexmincut.hpp"
#include "lexfilter/locate.hpp"

namespace lexfilter {

struct ClosedComplex::State {
  std::vector<double> input_points;  // (n, 3) as given (normal offsets start there)
  PreparedPoints prep;
  Tetrahedralization tt;             // internal numbering, vertex_of_point kept
  // built on first use (graph()): the filtration values and voids, the
  // spanning forest, the clean-ups and oriented_faces read it; the plain
  // cut runs on the face codes without it (624 bytes a point at 1M)
  bool has_dual = false;
  DualGraph dual;
  std::vector<std::int8_t> signs;    // empty: every row positively oriented (CGAL)
  std::vector<Index> dropped_rows;   // input rows that are not vertices, ascending
  int threads = 1;
  Progress progress;                 // of the running call
  // one call at a time (a front end may ask from two threads: the Python
  // API computes the order beside other work); recursive: stages nest
  std::recursive_mutex mutex;
  std::vector<std::pair<std::string, double>> timings;

  bool has_codes = false;
  std::vector<FaceCode> codes;       // the triangles as face codes, smallest first
  bool has_up = false;
  std::vector<std::int8_t> up;       // each tetrahedron's largest face (heaviest_faces)
  bool has_order = false;
  std::vector<Index> order;          // the same as dual graph rows (order())
  bool has_values = false;
  std::vector<double> tet_values, triangle_values;
  std::map<std::size_t, std::vector<Void>> voids;
  std::unique_ptr<VoidMembers> members;
  std::unique_ptr<PointLocator> locator;
  bool has_forest = false;
  std::vector<std::int32_t> forest;  // 2 k endpoints, smallest edge first

  // runs f as the stage `name`: progress before and after, seconds recorded
  template <class F>
  void stage(const char* name, F&& f) {
    if (progress && !progress(name, 0.0)) throw Error("cancelled");
    const auto t0 = std::chrono::steady_clock::now();
    f();
    timings.emplace_back(
        name, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (progress && !progress(name, 1.0)) throw Error("cancelled");
  }

  Index infinite() const { return Index(tt.n_tetrahedra()); }
  std::int64_t n_listed = -1;                 // triangle_count() once counted
  std::size_t triangle_count();               // the Delaunay triangles (dual edges)
  const DualGraph& graph();                   // the dual graph, built on first use
  const std::vector<FaceCode>& face_codes();  // the order as face codes (face_order)
  const std::vector<std::int8_t>& largest_faces();  // up (heaviest_faces), on first use
  // the faces between different parts in the order (face_order with part)
  std::vector<FaceCode> face_codes_between(const std::int32_t* part) const;
  // the cut triangles oriented out of their higher-labelled side, in input
  // rows, smallest index first (as ClosedComplex::oriented_faces); with
  // `local`, also the same faces in the internal numbering (not rotated)
  std::vector<std::int32_t> faces_of_cut(const FaceCut& cut,
                                         std::vector<std::int32_t>* local = nullptr) const;
  // the same for m cut triangles (codes and sides) in any order, written to
  // faces (3 m entries) and, when not null, local (3 m)
  void faces_of_codes(const FaceCode* codes, const std::uint8_t* first_larger, std::size_t m,
                      std::int32_t* faces, std::int32_t* local) const;
  // local coordinates of input-space query points
  void to_local(const double* q, std::size_t k, std::vector<double>& out) const;
  const PointLocator& point_locator();
};

}  // namespace lexfilter
