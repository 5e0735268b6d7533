// Bit counts of the bitmaps of face codes.
#pragma once

#include <cstdint>

namespace lexfilter::detail {

// The set bits of x. Without -mpopcnt, __builtin_popcountll is a call into
// libgcc at each use (12 % of the open patch's output stage at 1M points):
// the same count inline.
inline unsigned popcount64(std::uint64_t x) {
#if defined(__POPCNT__)
  return unsigned(__builtin_popcountll(x));
#else
  x = x - ((x >> 1) & 0x5555555555555555u);
  x = (x & 0x3333333333333333u) + ((x >> 2) & 0x3333333333333333u);
  x = (x + (x >> 4)) & 0x0F0F0F0F0F0F0F0Fu;
  return unsigned((x * 0x0101010101010101u) >> 56);
#endif
}

}  // namespace lexfilter::detail
