// `regnet train`: the options that reach the model file, and bad input.
#include "tools/train_command.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/nn/regnet_model.h"
#include "tests/test_util.h"
#include "tests/tools/command_test_util.h"

namespace regnet {
namespace {

int Train(std::vector<std::string> args, std::string* err = nullptr) {
  args.insert(args.begin(), "train");
  const test::CommandOutput run = test::RunCommand(args);
  if (err) *err = run.err;
  return run.exit_code;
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

TEST(TrainCommand, CallableWithOptions) {
  TrainCommandOptions options;
  options.out = test::MakeTempDir("train_command") + "/direct.pt";
  options.synth = 2;
  options.synth_seed = "7";
  options.stage_steps = "1,0,0,0";
  options.train.config = "tiny";
  options.train.batch_size = 2;
  options.train.val_fraction = 0;
  options.train.checkpoint_every = 0;
  options.train.quiet = true;
  TrainSummary summary;
  const test::CommandOutput run = test::CaptureOutput([&]() {
    summary = TrainCommand(options);
    return 0;
  });
  EXPECT_EQ(summary.steps, 1);
  EXPECT_NE(run.out.find("trained 1 batches"), std::string::npos) << run.out;
  EXPECT_NE(ReadModelInfo(options.out).MetadataValue("data").find("seed(s) 7"),
            std::string::npos);
}

TEST(TrainCommandOptions, CheckRefusesBadValues) {
  TrainCommandOptions options;
  options.out = "m.pt";
  options.synth = 4;
  EXPECT_NO_THROW(options.Check());
  TrainCommandOptions bad = options;
  bad.out = "";
  test::ExpectRefused(bad, "--out");
  bad = options;
  bad.synth = 0;
  test::ExpectRefused(bad, "--synth");  // no data at all
  bad = options;
  bad.synth_seed = "1,two";
  test::ExpectRefused(bad, "--synth-seed");
  bad = options;
  bad.stage_steps = "1,2,3";
  test::ExpectRefused(bad, "--stage-steps");
  bad = options;
  bad.stage_steps = "1,2,3,x";
  test::ExpectRefused(bad, "--stage-steps");
  bad = options;
  bad.steps = 10;
  bad.stage_steps = "1,1,1,1";
  test::ExpectRefused(bad, "--stage-steps");
  bad = options;
  bad.train.batch_size = 0;
  test::ExpectRefused(bad, "--batch");
  bad = options;
  bad.train.learning_rate = 0;
  test::ExpectRefused(bad, "--lr");
  bad = options;
  bad.train.val_fraction = 1;
  test::ExpectRefused(bad, "--val-fraction");
  bad = options;
  bad.train.num_threads = 0;
  test::ExpectRefused(bad, "--threads");
  bad = options;
  bad.train.num_threads = 100000;
  test::ExpectRefused(bad, "--threads");
  bad = options;
  bad.dataset.tum_stride = 0;
  test::ExpectRefused(bad, "--tum-stride");
  bad = options;
  bad.train.resume_path = test::MakeTempDir("train_command");
  test::ExpectRefused(bad, "--resume");
}

TEST(TrainCommandOptions, ExistingOutputsNeedForce) {
  const std::string dir = test::MakeTempDir("train_command");
  TrainCommandOptions options;
  options.out = dir + "/m.pt";
  options.synth = 4;
  options.train.log_path = dir + "/log.csv";
  options.train.checkpoint_every = 10;
  for (const std::string& existing :
       {options.out, options.train.log_path, options.out + ".ckpt"}) {
    std::ofstream(existing) << "x";
    test::ExpectRefused(options, existing);
    options.force = true;
    EXPECT_NO_THROW(options.Check());
    options.force = false;
    std::filesystem::remove(existing);
  }
  // A resumed run continues its own checkpoint and log.
  std::ofstream(options.out + ".ckpt") << "x";
  std::ofstream(options.train.log_path) << "x";
  options.train.resume_path = options.out + ".ckpt";
  EXPECT_NO_THROW(options.Check());
}

}  // namespace
}  // namespace regnet
