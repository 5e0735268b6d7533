// Numbers written as Python writes them, so that the engine's error
// messages equal those of the Python pipeline character for character.
#pragma once

#include <string>

namespace lexfilter::detail {

// repr(float(x)) in Python: shortest round-trip digits, fixed notation for
// decimal exponents in [-4, 16), else scientific with two exponent digits.
std::string python_float(double x);

// repr(list_of_floats) of the 3 coordinates at xyz: "[1.0, -2.5, 3e-05]"
std::string python_point(const double* xyz);

}  // namespace lexfilter::detail
