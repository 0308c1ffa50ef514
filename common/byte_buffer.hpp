#pragma once
// A byte vector for buffers that are always written before they are read.

#include <cstdint>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#include "common/huge_pages.hpp"

namespace semexp {

// An allocator whose value-less construct leaves the element uninitialised, so that resizing a
// byte buffer that is about to be overwritten does not zero-fill it first (for a 4 MiB chunk,
// that fill cost as much as the chunk's CRC). Large buffers are in huge pages.
template <typename T>
struct NoInitAllocator : HugePageAllocator<T> {
  template <typename U>
  struct rebind {
    using other = NoInitAllocator<U>;
  };
  NoInitAllocator() = default;
  template <typename U>
  NoInitAllocator(const NoInitAllocator<U>&) noexcept {}
  template <typename U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    ::new (static_cast<void*>(p)) U;
  }
  template <typename U, typename... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
};
// Bytes that are written before they are read: decompressed chunks, compressed output.
using ByteBuffer = std::vector<uint8_t, NoInitAllocator<uint8_t>>;

}  // namespace semexp
