// Large scratch arrays for the graph passes: uninitialised, huge pages asked for.
//
// The union-find and peeling passes touch arrays of millions of entries in
// random order; with 4 KiB pages nearly every access also misses the TLB.
// NumPy asks Linux for transparent huge pages (madvise) on large arrays and
// so does this, before the first touch; elsewhere it is a plain allocation.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace lexfilter {

// An owning, non-copyable array of n trivially copyable T (or std::atomic
// of one, which has a trivial default constructor), NOT initialised.
//
// Guarantees: size() == n; data() is valid for n elements (nullptr when
// n == 0); std::bad_alloc when the memory is not available.
// Complexity: O(1) (pages are faulted in on first touch).
template <class T>
class LargeArray {
 public:
  LargeArray() = default;
  explicit LargeArray(std::size_t n) : size_(n) {
    if (n == 0) return;
    constexpr std::size_t kHuge = std::size_t{2} << 20;
    const std::size_t bytes = n * sizeof(T);
    if (bytes >= kHuge) {
      // aligned to 2 MiB so that every 2 MiB of the array can be one page
      const std::size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
      data_ = static_cast<T*>(std::aligned_alloc(kHuge, rounded));
#if defined(__linux__) && defined(MADV_HUGEPAGE)
      if (data_) madvise(data_, rounded, MADV_HUGEPAGE);
#endif
    } else {
      data_ = static_cast<T*>(std::malloc(bytes));
    }
    if (!data_) throw std::bad_alloc();
  }
  LargeArray(std::size_t n, T value) : LargeArray(n) { fill(value); }
  ~LargeArray() { std::free(data_); }
  LargeArray(const LargeArray&) = delete;
  LargeArray& operator=(const LargeArray&) = delete;
  LargeArray(LargeArray&& o) noexcept : data_(o.data_), size_(o.size_) {
    o.data_ = nullptr;
    o.size_ = 0;
  }
  LargeArray& operator=(LargeArray&& o) noexcept {
    if (this != &o) {
      std::free(data_);
      data_ = o.data_;
      size_ = o.size_;
      o.data_ = nullptr;
      o.size_ = 0;
    }
    return *this;
  }

  void fill(T value) {
    for (std::size_t i = 0; i < size_; ++i) data_[i] = value;
  }
  T* data() { return data_; }
  const T* data() const { return data_; }
  std::size_t size() const { return size_; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }

 private:
  T* data_ = nullptr;
  std::size_t size_ = 0;
};

// Resizes an empty vector to n value-initialised elements, asking Linux for
// transparent huge pages on its storage before the first touch (as
// LargeArray): for the triangulation's arrays, which the order, the cut and
// the output read in random order. Elsewhere, or when the storage was
// already touched, it is a plain resize.
template <class T>
void resize_on_huge_pages(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto first = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t lo = (first + kHuge - 1) / kHuge * kHuge;
  const std::uintptr_t hi = (first + n * sizeof(T)) / kHuge * kHuge;
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#endif
  v.resize(n);
}

}  // namespace lexfilter
