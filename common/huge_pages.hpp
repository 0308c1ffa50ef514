#pragma once
// Memory for large, growing buffers in transparent huge pages. A fresh 4 KiB page costs a page
// fault on its first touch, and in a virtual machine a fault costs microseconds: a map that grows
// to a few hundred megabytes, or a log reader's chunk buffers, spent several percent of a replay
// in faults. Allocations of at least one huge page (2 MiB) are mapped huge-page aligned, in
// whole huge pages, and advised to the kernel as huge-page memory, so one fault maps 2 MiB.
// Smaller ones go to the usual allocator. Without transparent huge pages the advice is ignored
// and the memory is ordinary.

#include <sys/mman.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <type_traits>
#include <utility>

namespace semexp {

inline constexpr size_t kHugePageBytes = size_t(2) << 20;

// `bytes` in whole huge pages, huge-page aligned, advised as huge pages before anything touches
// them (memory reused from the heap is already mapped in small pages, so it is mapped here
// afresh); release with release_huge_pages(p, bytes).
inline size_t huge_page_round(size_t bytes) {
  return (bytes + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
}
inline void* allocate_huge_pages(size_t bytes) {
  const size_t rounded = huge_page_round(bytes);
  if (rounded < bytes || rounded > size_t(-1) - kHugePageBytes) throw std::bad_alloc();
  // Map one huge page more than needed and unmap what lies outside the aligned range.
  void* m = ::mmap(nullptr, rounded + kHugePageBytes, PROT_READ | PROT_WRITE,
                   MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (m == MAP_FAILED) throw std::bad_alloc();
  const uintptr_t base = reinterpret_cast<uintptr_t>(m);
  const uintptr_t start = (base + kHugePageBytes - 1) & ~uintptr_t(kHugePageBytes - 1);
  if (start > base) ::munmap(m, start - base);
  const size_t tail = kHugePageBytes - (start - base);
  if (tail > 0) ::munmap(reinterpret_cast<void*>(start + rounded), tail);
  void* p = reinterpret_cast<void*>(start);
#ifdef MADV_HUGEPAGE
  ::madvise(p, rounded, MADV_HUGEPAGE);  // a hint: refused, the pages are 4 KiB ones
#endif
  return p;
}
inline void release_huge_pages(void* p, size_t bytes) noexcept {
  if (p) ::munmap(p, huge_page_round(bytes));
}

// A std::allocator whose allocations of a huge page or more come from allocate_huge_pages. With
// kNoInit, a value-less construct leaves the element default-initialised (for bytes: not
// written), for buffers that are always written before they are read (common/byte_buffer.hpp).
template <typename T, bool kNoInit = false>
struct HugePageAllocator : std::allocator<T> {
  template <typename U>
  struct rebind {
    using other = HugePageAllocator<U, kNoInit>;
  };
  HugePageAllocator() = default;
  template <typename U>
  HugePageAllocator(const HugePageAllocator<U, kNoInit>&) noexcept {}
  static bool huge(size_t n) { return n >= kHugePageBytes / sizeof(T); }
  T* allocate(size_t n) {
    if (!huge(n)) return std::allocator<T>::allocate(n);
    if (n > size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
    return static_cast<T*>(allocate_huge_pages(n * sizeof(T)));
  }
  void deallocate(T* p, size_t n) noexcept {
    if (huge(n))
      release_huge_pages(p, n * sizeof(T));
    else
      std::allocator<T>::deallocate(p, n);
  }
  template <typename U>
  void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
    if constexpr (kNoInit)
      ::new (static_cast<void*>(p)) U;
    else
      ::new (static_cast<void*>(p)) U();
  }
  template <typename U, typename... A>
  void construct(U* p, A&&... a) {
    ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
  }
};
template <typename T, typename U, bool kNoInit>
bool operator==(const HugePageAllocator<T, kNoInit>&, const HugePageAllocator<U, kNoInit>&) {
  return true;
}

// A process-wide choice for programs that free and reallocate large buffers every frame (the
// command line, the benchmarks): freed heap memory is kept for reuse instead of being returned to
// the kernel, and allocations up to 32 MiB come from the heap rather than from fresh mappings.
// Otherwise a replay's per-frame buffers (map delta payloads of hundreds of kB, the frontier
// lists of each plan) were faulted in afresh after every release.
inline void keep_freed_memory() {
#if defined(__GLIBC__)
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
  ::mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

}  // namespace semexp
