#include "core/util/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

namespace regnet {
namespace {

TEST(ParallelFor, VisitsEveryIndexOnce) {
  for (int threads : {1, 2, 4}) {
    std::vector<std::atomic<int>> seen(97);
    ParallelFor(97, threads, [&](int i) { seen[i]++; });
    for (const auto& s : seen) EXPECT_EQ(s.load(), 1);
  }
}

TEST(ParallelFor, RethrowsTheFirstError) {
  EXPECT_THROW(ParallelFor(10, 2,
                           [](int i) {
                             if (i == 3) throw std::runtime_error("boom");
                           }),
               std::runtime_error);
}

}  // namespace
}  // namespace regnet
