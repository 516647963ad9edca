#include "viz/display.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "core/util/file_util.h"
#include "tests/test_util.h"
#include "tests/viz/viz_test_util.h"
#include "viz/figure.h"
#include "viz/png.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;

// The child half of the tests below: runs only when a parent test starts this
// binary again with REGNET_DISPLAY_CHILD set to "render DIR", "abort DIR" or
// "none DIR", and DISPLAY unset.
TEST(DisplayChild, RendersWithoutDisplay) {
  const char* task = std::getenv("REGNET_DISPLAY_CHILD");
  if (task == nullptr) GTEST_SKIP() << "started by the DisplayTest tests";
  const std::string mode(task, std::string(task).find(' '));
  const std::string dir = std::string(task).substr(mode.size() + 1);
  ASSERT_EQ(std::getenv("DISPLAY"), nullptr);
  if (mode == "none") {
    EXPECT_FALSE(HasDisplay());
    WriteFileAtomic(dir + "/reason.txt", NoDisplayReason());
    return;
  }
  ASSERT_TRUE(HasDisplay()) << NoDisplayReason();
  WriteFileAtomic(dir + "/display.txt", PrivateXvfbDisplay());
  if (mode == "abort") std::abort();
  Figure figure;
  figure.title = "headless";
  figure.panels.push_back(ImagePanel::Scalar("ramp", ImageF(32, 16, 1, 0.5f),
                                             ColorMap::kViridis, 0.0, 1.0,
                                             "value (units)"));
  WriteFigurePng(figure, FigureOptions(), dir + "/child.png");
}

class DisplayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    int status = 0;
    test::RunShell("command -v Xvfb >/dev/null", &status);
    if (status != 0) GTEST_SKIP() << "Xvfb is not installed";
    dir_ = test::MakeTempDir("display_child");
  }

  // Runs this binary's DisplayChild test with DISPLAY unset; returns its exit
  // status.
  int RunChild(const std::string& mode, const std::string& env = "") {
    const std::string self = fs::read_symlink("/proc/self/exe").string();
    int status = 0;
    test::RunShell("env -u DISPLAY " + env + " REGNET_DISPLAY_CHILD='" + mode +
                       " " + dir_ + "' '" + self +
                       "' --gtest_filter=DisplayChild.* >/dev/null 2>&1",
                   &status);
    return status;
  }

  // Whether the X server of display ":N" still holds its lock file, waiting
  // up to 5 s for it to go.
  static bool ServerStillRuns(const std::string& display) {
    const std::string lock = "/tmp/.X" + display.substr(1) + "-lock";
    for (int i = 0; i < 100 && fs::exists(lock); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    return fs::exists(lock);
  }

  std::string dir_;
};

TEST_F(DisplayTest, WithoutDisplayAPrivateXvfbRendersAndStopsAtExit) {
  ASSERT_EQ(RunChild("render"), 0);
  ASSERT_TRUE(fs::exists(dir_ + "/child.png"));
  const ImageRgb8 png = ReadPng(dir_ + "/child.png");
  EXPECT_GT(test::CountColors(png), 20u) << "the headless render is blank";
  const std::string display = ReadFile(dir_ + "/display.txt");
  ASSERT_EQ(display[0], ':') << display;
  EXPECT_FALSE(ServerStillRuns(display)) << display << " outlived its process";
}

TEST_F(DisplayTest, PrivateXvfbStopsWhenTheProcessAborts) {
  EXPECT_NE(RunChild("abort"), 0);
  const std::string display = ReadFile(dir_ + "/display.txt");
  ASSERT_EQ(display[0], ':') << display;
  EXPECT_FALSE(ServerStillRuns(display)) << display << " outlived its process";
}

TEST_F(DisplayTest, WithoutXvfbThereIsNoDisplayAndTheReasonSaysSo) {
  ASSERT_EQ(RunChild("none", "PATH=/nonexistent"), 0);
  EXPECT_NE(ReadFile(dir_ + "/reason.txt").find("Xvfb is not installed"),
            std::string::npos);
}

}  // namespace
}  // namespace regnet
