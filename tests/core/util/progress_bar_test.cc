#include "core/util/progress_bar.h"

#include <gtest/gtest.h>

#include <string>

namespace regnet {
namespace {

TEST(ProgressBar, PrintsCountsWhenNotATerminal) {
  testing::internal::CaptureStderr();
  {
    ProgressBar bar("convert", 4);
    for (int i = 0; i < 4; ++i) bar.Increment();
    bar.SetMessage("done");
  }
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("convert"), std::string::npos);
  EXPECT_NE(err.find("4/4"), std::string::npos);
  // The final state is printed once.
  EXPECT_EQ(err.find("4/4"), err.rfind("4/4"));
}

TEST(ProgressBar, QuietPrintsNothing) {
  testing::internal::CaptureStderr();
  {
    ProgressBar bar("x", 3, /*quiet=*/true);
    bar.Increment(3);
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

}  // namespace
}  // namespace regnet
