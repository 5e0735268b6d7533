// TEST DOUBLE of lexfilter::reconstruct_closed, linked only into the
// filter_lexfilter_test_double plugin (CMake option LEXFILTER_ENGINE_TEST_DOUBLE)
// and never installed. It lets tests/test_meshlab_plugin.py check what the
// adapter does (loading, registration, parameters, the selection it reads,
// the layer it adds, errors) without the real engine. It is not a
// reconstruction: it echoes its input so the tests can see it.
//
// - fewer than 4 points: DegenerateInputError, as the engine does;
// - otherwise: the 4 faces of the tetrahedron on input points 0..3,
//   inside_seeds / outside_seeds = the number of inside / outside markers
//   (the selected vertices with seedsource=selection), points_used = 4, and
//   a seed_message that says it came from the test double.
#include <string>

#include "lexfilter/closed.hpp"
#include "lexfilter/errors.hpp"

namespace lexfilter {

ClosedResult reconstruct_closed(const ClosedInput& input, const Progress& progress) {
  if (input.n_points < 4)
    throw DegenerateInputError("test double: need at least 4 points, got " +
                               std::to_string(input.n_points));
  if (progress) progress("test double", 0.5);
  ClosedResult r;
  r.faces = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  r.points_used = 4;
  r.inside_seeds = std::int64_t(input.inside.size() / 3);
  r.outside_seeds = std::int64_t(input.outside.size() / 3);
  r.seed_message = "test double: " + std::to_string(r.inside_seeds) + " inside and " +
                   std::to_string(r.outside_seeds) + " outside markers, min_persistence " +
                   std::to_string(input.min_persistence);
  r.topology.n_vertices = 4;
  r.topology.n_edges = 6;
  r.topology.n_faces = 4;
  r.topology.connected_components = 1;
  r.topology.euler_characteristic = 2;
  r.topology.genus = 0;
  r.topology.watertight = true;
  r.topology.two_manifold = true;
  if (progress) progress("test double", 1.0);
  return r;
}

}  // namespace lexfilter
