// Typed errors of the engine. Each mirrors the lexfilter.LexfilterError
// subclass of the same name (lexfilter/_errors.py); front ends map them
// one to one and keep the message unchanged.
#pragma once

#include <stdexcept>
#include <string>

namespace lexfilter {

struct Error : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// an argument has the wrong shape, range or content
struct InvalidInputError : Error { using Error::Error; };
// a requested (d-1)-cycle bounds no d-chain
struct NotABoundaryError : Error { using Error::Error; };
// a chain given as a boundary is not a cycle
struct NotACycleError : Error { using Error::Error; };
// inside/outside seeds missing, contradictory or unusable
struct SeedError : Error { using Error::Error; };
// a boundary polyline of the open patch is unusable
struct BoundaryError : Error { using Error::Error; };
// the geometry admits no 3D triangulation
struct DegenerateInputError : Error { using Error::Error; };

}  // namespace lexfilter
