// The clean-ups' reports (cleanups.hpp) as the dicts of ReconstructionInfo
// (repair, insertion): one conversion for every binding that returns them.
#pragma once

#include <pybind11/pybind11.h>

#include "lexfilter/cleanups.hpp"

namespace lexfilter_python {

inline pybind11::dict manifold_report_dict(const lexfilter::ManifoldReport& r) {
  pybind11::dict d;
  d["rounds"] = r.rounds;
  d["tetrahedra_relabelled"] = r.tetrahedra_relabelled;
  d["nonmanifold_edges_before"] = r.nonmanifold_edges_before;
  d["nonmanifold_vertices_before"] = r.nonmanifold_vertices_before;
  d["nonmanifold_edges_after"] = r.nonmanifold_edges_after;
  d["nonmanifold_vertices_after"] = r.nonmanifold_vertices_after;
  return d;
}

inline pybind11::dict insertion_report_dict(const lexfilter::InsertionReport& r) {
  pybind11::dict d;
  d["points_skipped_before"] = r.points_skipped_before;
  d["points_inserted"] = r.points_inserted;
  d["points_left"] = r.points_left;
  d["passes"] = r.passes;
  return d;
}

}  // namespace lexfilter_python
