// Array views shared by every stage: a pointer and a length, no ownership.
#pragma once

#include <cstddef>
#include <cstdint>

namespace lexfilter {

template <class T>
struct View {
  const T* data = nullptr;
  std::size_t size = 0;
  const T& operator[](std::size_t i) const { return data[i]; }
  const T* begin() const { return data; }
  const T* end() const { return data + size; }
};

}  // namespace lexfilter
