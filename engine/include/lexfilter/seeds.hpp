// Seeds of the closed pipeline: which dual vertices (tetrahedra, the
// infinite vertex) carry which label before the lexicographic cut.
//
// Sources (lexfilter/reconstruction/_closed.py, same rules and messages):
//   "explicit"    inside markers (label 1), outside markers (label 0);
//   "normals"     points offset by half the local spacing along -n / +n;
//   "persistence" the enclosed voids of the Delaunay filtration (voids.hpp);
//   "labelling"   the confident tetrahedra of the inside/outside labelling
//                 (autolabel.hpp) on both sides, the persistence voids where
//                 it is not trusted (seeds.cpp: labelling_seeds);
//   "regions"     k-label partition: group i gets label i + 1 (chosen by
//                 giving regions, whatever `seeds` says).
// The infinite vertex (everything beyond the convex hull) and the outside
// markers always carry label 0. The choice is made in one place,
// ClosedComplex::resolve_seeds (seeds.cpp): a new source plugs in there.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lexfilter/delaunay.hpp"
#include "lexfilter/voids.hpp"

namespace lexfilter {

struct SeedReport {
  std::string source;                  // "explicit", "normals", "persistence", "labelling", "regions"
  std::vector<Index> tetrahedra;       // seed dual vertices; n_tets = the infinite vertex
  std::vector<std::int32_t> labels;    // label of each: 0 outside, 1 inside (region i: i + 1)
  // persistence: the voids used, then up to three more that did not stand
  // out (most persistent first), and the members (ascending tetrahedra) of each
  std::vector<Void> voids;
  std::vector<std::vector<Index>> void_members;
  std::int64_t n_used_voids = 0;
  std::int64_t n_conflicts = 0;        // normals: tetrahedra seeded both ways, dropped
  std::string message;                 // one line for people
  // what the front end should warn about (the labelling used although unsure);
  // each is also part of `message`
  std::vector<std::string> warnings;
};

}  // namespace lexfilter
