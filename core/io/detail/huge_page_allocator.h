// A std::allocator stand-in that backs large arrays with transparent huge pages (2 MiB), for
// index structures that are filled right after they are allocated (io::MeshQuery).
//
// Why: the first write to a fresh 4 KiB page costs a page fault, and in the virtual machines
// imos is built and run on one costs ~12 us: filling 32 MB of new memory takes ~95 ms, against
// ~2 ms when the memory is advised as huge pages (one fault per 2 MiB). The index of a
// 116k-face mesh fills ~25 MB.
//
// Arrays of at least kMinHugeBytes get their own mapping, aligned to and rounded up to 2 MiB
// and advised MADV_HUGEPAGE (honoured when /sys/kernel/mm/transparent_hugepage/enabled is
// "always" or "madvise"; otherwise they get ordinary pages). Smaller arrays, and every array
// off Linux, come from operator new. Private to io/.
#ifndef IMOS_IO_DETAIL_HUGE_PAGE_ALLOCATOR_H_
#define IMOS_IO_DETAIL_HUGE_PAGE_ALLOCATOR_H_

#include <cstddef>
#include <new>

namespace imos::io::detail {

/// Allocations at least this large go to huge pages: half a huge page, so that rounding up to
/// whole huge pages at most doubles an array's memory (and adds a quarter to a 116k-face
/// mesh's index), while it fills 50x faster.
inline constexpr size_t kMinHugeBytes = size_t{1} << 20;

/// `bytes` of memory for objects of alignment <= alignof(std::max_align_t).
/// @throws std::bad_alloc when no memory is left
void* allocate_huge(size_t bytes);
/// Frees what allocate_huge(bytes) returned (the same `bytes`).
void deallocate_huge(void* p, size_t bytes) noexcept;

template <class T>
struct HugePageAllocator {
  using value_type = T;
  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}
  T* allocate(size_t n) { return static_cast<T*>(allocate_huge(n * sizeof(T))); }
  void deallocate(T* p, size_t n) noexcept { deallocate_huge(p, n * sizeof(T)); }
  template <class U>
  bool operator==(const HugePageAllocator<U>&) const noexcept { return true; }
  template <class U>
  bool operator!=(const HugePageAllocator<U>&) const noexcept { return false; }
};

}  // namespace imos::io::detail

#endif  // IMOS_IO_DETAIL_HUGE_PAGE_ALLOCATOR_H_
