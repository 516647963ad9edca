// `regnet train`: the options that reach the model file, and bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/nn/regnet_model.h"
#include "tests/test_util.h"
#include "tools/commands.h"

namespace regnet {
namespace {

int Train(std::vector<std::string> args, std::string* err = nullptr) {
  args.insert(args.begin(), "train");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int code = RunTrain(static_cast<int>(argv.size()), argv.data());
  testing::internal::GetCapturedStdout();
  const std::string text = testing::internal::GetCapturedStderr();
  if (err) *err = text;
  return code;
}

// One batch at level 0 of the tiny network on in-memory synthetic pairs.
std::vector<std::string> TinyRun(const std::string& out,
                                 const std::string& seeds) {
  return {"--config",
          "tiny",
          "--synth",
          "4",
          "--synth-seed",
          seeds,
          "--stage-steps",
          "1,0,0,0",
          "--batch",
          "2",
          "--val-fraction",
          "0",
          "--checkpoint-every",
          "0",
          "--quiet",
          "--out",
          out};
}

TEST(TrainCommand, SeedListAndSolverOptionsReachTheModel) {
  const std::string dir = test::MakeTempDir("train_command");
  const std::string a = dir + "/a.pt";
  ASSERT_EQ(Train(TinyRun(a, "3,4")), 0);
  const ModelInfo info = ReadModelInfo(a);
  EXPECT_NE(info.MetadataValue("data").find("seed(s) 3,4"), std::string::npos)
      << info.MetadataValue("data");
  EXPECT_EQ(info.MetadataValue("lm_adaptive_fine_levels"), "1");
  EXPECT_EQ(info.MetadataValue("detach_between_levels"), "1");

  const std::string b = dir + "/b.pt";
  std::vector<std::string> args = TinyRun(b, "3");
  for (const char* flag : {"--fixed-lambda-fine", "--no-detach"})
    args.push_back(flag);
  args.insert(args.end(), {"--max-error", "20"});
  ASSERT_EQ(Train(args), 0);
  const ModelInfo fixed = ReadModelInfo(b);
  EXPECT_EQ(fixed.MetadataValue("lm_adaptive_fine_levels"), "0");
  EXPECT_EQ(fixed.MetadataValue("detach_between_levels"), "0");
  EXPECT_EQ(fixed.MetadataValue("max_pixel_error_percent"), "20");
}

TEST(TrainCommand, BadSeedListIsRefusedAndWritesNothing) {
  const std::string dir = test::MakeTempDir("train_command");
  for (const std::string seeds : {"3,x", "3,-1", ","}) {
    const std::string out = dir + "/bad.pt";
    std::string err;
    EXPECT_NE(Train(TinyRun(out, seeds), &err), 0) << seeds;
    EXPECT_NE(err.find("--synth-seed"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(out)) << seeds;
  }
}

}  // namespace
}  // namespace regnet
