#include "loaders/io/exr_depth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/util/check.h"
#include "core/util/dynamic_library.h"
#include "core/util/file_util.h"
#include "core/util/fnv1a.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

ImageF Ramp(int w, int h) {
  ImageF depth(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) depth.at(x, y) = 0.5f + 0.01f * (x + 7 * y);
  depth.at(1, 0) = std::numeric_limits<float>::quiet_NaN();
  return depth;
}

TEST(ExrDepth, RoundTripsOneChannelBitForBitAndDeterministically) {
  const std::string dir = test::MakeTempDir("exr_depth");
  const ImageF depth = Ramp(9, 5);
  GetExrDepthCodec().Write(dir + "/a.exr", depth);
  GetExrDepthCodec().Write(dir + "/b.exr", depth);
  // No capture date: the same depth gives the same bytes.
  EXPECT_EQ(ReadFile(dir + "/a.exr"), ReadFile(dir + "/b.exr"));
  int channels = 0;
  const ImageF back = GetExrDepthCodec().Read(dir + "/a.exr", &channels);
  EXPECT_EQ(channels, 1);
  ASSERT_EQ(back.width(), 9);
  ASSERT_EQ(back.height(), 5);
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 9; ++x) {
      if (std::isnan(depth.at(x, y))) {
        EXPECT_TRUE(std::isnan(back.at(x, y)));  // as stored
      } else {
        EXPECT_EQ(back.at(x, y), depth.at(x, y)) << x << "," << y;
      }
    }
  }
  // OpenImageIO was opened for this, from its own library.
  EXPECT_TRUE(IsLibraryLoaded("libregnet_exr"));
}

TEST(ExrDepth, UnreadableFileIsNamed) {
  const std::string path = test::MakeTempDir("exr_depth") + "/not.exr";
  WriteFileAtomic(path, "not an EXR file");
  int channels = 0;
  try {
    GetExrDepthCodec().Read(path, &channels);
    ADD_FAILURE() << "read " << path;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": cannot read EXR"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace regnet
