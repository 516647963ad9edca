#include "core/util/malloc_tuning.h"

#include <gtest/gtest.h>

#include <cstdlib>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace regnet {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitizerMalloc = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer)
constexpr bool kSanitizerMalloc = true;
#else
constexpr bool kSanitizerMalloc = false;
#endif
#else
constexpr bool kSanitizerMalloc = false;
#endif

// A large block allocated after TuneMalloc comes from the heap, not from a
// fresh mmap that page-faults on first use and is unmapped again on free.
TEST(TuneMalloc, LargeBlocksComeFromTheHeap) {
#if defined(__GLIBC__)
  if (kSanitizerMalloc) GTEST_SKIP() << "the sanitizer replaces malloc";
  TuneMalloc();
  const size_t mmapped_before = mallinfo2().hblks;
  // Above glibc's largest dynamic mmap threshold (32 MB on 64-bit).
  constexpr size_t kBytes = size_t{64} << 20;
  void* block = std::malloc(kBytes);
  ASSERT_NE(block, nullptr);
  EXPECT_EQ(mallinfo2().hblks, mmapped_before);
  std::free(block);
#else
  GTEST_SKIP() << "malloc tuning applies to glibc only";
#endif
}

}  // namespace
}  // namespace regnet
