// This executable carries its own copies of loaders/synth_renderer.cc and
// loaders/procedural_texture.cc, compiled without SSE2 (tests/CMakeLists.txt):
// their portable branches (four-lane arrays instead of SSE registers, scalar
// texture filtering) must render the very pixels of the SSE2 build, so a
// platform without SSE2 gets the same data for the same seed.
#include <gtest/gtest.h>

#include "tests/loaders/synth/synth_recorded_pixels.h"

namespace regnet {
namespace {

TEST(SynthGeneratorWithoutSse2, RendersTheRecordedPixels) {
  if (!LibmMatchesTheRecording()) GTEST_SKIP() << kOtherLibm;
  for (const RecordedRun& run : kRecordedRuns) {
    EXPECT_EQ(HashOfRun(run), run.hash) << "seed " << run.seed;
  }
}

}  // namespace
}  // namespace regnet
