// Tests for io/detail/huge_page_allocator.h: arrays below and above the huge-page threshold
// hold what is written to them, and large ones start on a 2 MiB boundary (Linux).
#include "io/detail/huge_page_allocator.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <numeric>
#include <vector>

namespace imos::io::detail {
namespace {

TEST(HugePageAllocator, ArraysOfEverySizeHoldTheirValues) {
  for (const size_t bytes : {size_t{0}, size_t{4}, kMinHugeBytes - 4, kMinHugeBytes,
                             kMinHugeBytes + 4, size_t{5} << 20}) {
    SCOPED_TRACE(bytes);
    std::vector<int32_t, HugePageAllocator<int32_t>> a(bytes / 4);
    std::iota(a.begin(), a.end(), 0);
    a.push_back(-1);  // grows through allocate / deallocate
    for (size_t i = 0; i + 1 < a.size(); ++i) ASSERT_EQ(a[i], static_cast<int32_t>(i));
    EXPECT_EQ(a.back(), -1);
  }
}

#if defined(__linux__)
TEST(HugePageAllocator, LargeArraysStartOnAHugePage) {
  std::vector<char, HugePageAllocator<char>> a(size_t{3} << 20);
  EXPECT_EQ(reinterpret_cast<uintptr_t>(a.data()) % (size_t{2} << 20), 0u);
}
#endif

}  // namespace
}  // namespace imos::io::detail
