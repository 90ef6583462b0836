#include "io/detail/huge_page_allocator.h"

#if defined(__linux__)
#include <sys/mman.h>

#include <cstdint>
#endif

namespace imos::io::detail {

#if defined(__linux__)
namespace {

constexpr size_t kHugePage = size_t{2} << 20;

size_t mapped_size(size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }

}  // namespace

void* allocate_huge(size_t bytes) {
  if (bytes < kMinHugeBytes) return ::operator new(bytes);
  const size_t size = mapped_size(bytes);
  // Map one huge page more than needed and unmap the ends, so that the rest starts on a 2 MiB
  // boundary (the kernel only backs aligned 2 MiB ranges with huge pages).
  void* raw = ::mmap(nullptr, size + kHugePage, PROT_READ | PROT_WRITE,
                     MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  const uintptr_t begin = reinterpret_cast<uintptr_t>(raw);
  const uintptr_t aligned = (begin + kHugePage - 1) / kHugePage * kHugePage;
  if (aligned > begin) ::munmap(raw, aligned - begin);
  if (const size_t tail = begin + size + kHugePage - (aligned + size); tail > 0) {
    ::munmap(reinterpret_cast<void*>(aligned + size), tail);
  }
  void* p = reinterpret_cast<void*>(aligned);
  ::madvise(p, size, MADV_HUGEPAGE);  // advice only: without it the pages are 4 KiB
  return p;
}

void deallocate_huge(void* p, size_t bytes) noexcept {
  if (bytes < kMinHugeBytes) {
    ::operator delete(p);
    return;
  }
  ::munmap(p, mapped_size(bytes));
}

#else

void* allocate_huge(size_t bytes) { return ::operator new(bytes); }
void deallocate_huge(void* p, size_t) noexcept { ::operator delete(p); }

#endif

}  // namespace imos::io::detail
