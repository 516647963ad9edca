#include "core/eval/eval_options.h"

#include <gtest/gtest.h>

#include "core/util/check.h"
#include "tests/core/eval/eval_test_util.h"

namespace regnet {
namespace {

using test::FakeOptions;

TEST(EvaluationOptions, CheckRejectsBadValues) {
  EvaluationOptions o = FakeOptions({"keep"}, 3);
  EXPECT_NO_THROW(o.Check());
  EvaluationOptions bad = o;
  bad.methods = {};
  EXPECT_THROW(bad.Check(), Error);
  bad = o;
  bad.methods = {"keep", "keep"};
  EXPECT_THROW(bad.Check(), Error);
  bad = o;
  bad.num_trials = -1;
  EXPECT_THROW(bad.Check(), Error);
  bad = o;
  bad.shard_index = 3;
  bad.shard_count = 2;
  EXPECT_THROW(bad.Check(), Error);
  bad = o;
  bad.width = 320;
  EXPECT_THROW(bad.Check(), Error);
}

// The run's distortion is the preset's bounds with the run's seed.
TEST(EvaluationOptions, DistortionIsThePresetWithTheSeed) {
  EvaluationOptions o = FakeOptions({"keep"}, 3);
  EXPECT_EQ(o.Distortion().max_rotation_deg, 10.0);
  EXPECT_EQ(o.Distortion().max_translation_ratio, 0.1);
  EXPECT_EQ(o.Distortion().seed, 7u);
  o.preset = DistortionPreset::kWide;
  EXPECT_EQ(o.Distortion().max_rotation_deg, 20.0);
  EXPECT_EQ(o.Distortion().max_translation_ratio, 0.25);
  EXPECT_EQ(o.Distortion().seed, 7u);
}

TEST(EvaluationOptions, DepthModeNames) {
  EXPECT_EQ(ParseDepthMode("mono"), DepthMode::kMono);
  EXPECT_EQ(ParseDepthMode(DepthModeName(DepthMode::kRgbd)), DepthMode::kRgbd);
  EXPECT_THROW(ParseDepthMode("stereo"), Error);
}

}  // namespace
}  // namespace regnet
