#include "tools/command_util.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/util/check.h"
#include "tests/test_util.h"
#include "tests/tools/command_test_util.h"
#include "tests/tools/synthetic_file.h"

namespace regnet {
namespace {

// Parses `args` (after the program name) with `app`.
void Parse(CLI::App& app, std::vector<std::string> args) {
  args.insert(args.begin(), "test");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  app.parse(static_cast<int>(argv.size()), argv.data());
}

TEST(AddDatasetOptions, FlagsFillTheOptions) {
  CLI::App app;
  DatasetOptions options;
  AddDatasetOptions(app, &options);
  Parse(app, {"--tum-stride", "3", "--tum-pairs", "1.0:2.0", "--tum-intrinsics",
              "500,500,320,240"});
  EXPECT_EQ(options.tum_stride, 3);
  EXPECT_EQ(options.tum_pairs, "1.0:2.0");
  EXPECT_EQ(options.tum_intrinsics, "500,500,320,240");
  // Absent flags keep the defaults.
  CLI::App defaults;
  DatasetOptions untouched;
  AddDatasetOptions(defaults, &untouched);
  Parse(defaults, {});
  EXPECT_EQ(untouched.tum_stride, DatasetOptions().tum_stride);
  EXPECT_TRUE(untouched.tum_pairs.empty());
}

TEST(CheckDatasetOptions, NamesTheFlag) {
  DatasetOptions options;
  EXPECT_NO_THROW(CheckDatasetOptions(options));
  options.tum_stride = 0;
  try {
    CheckDatasetOptions(options);
    ADD_FAILURE() << "stride 0 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--tum-stride"), std::string::npos);
  }
}

TEST(PairIndices, AllPairsOrTheNamedOnesInOrder) {
  const std::string path = test::WriteSyntheticFile(
      test::MakeTempDir("command_util") + "/s.h5", 16, 12, 1, 3);
  const auto dataset = OpenDataset(path);
  const std::vector<std::string>& names = dataset->PairNames();
  EXPECT_EQ(PairIndices(*dataset, {}), (std::vector<size_t>{0, 1, 2}));
  EXPECT_EQ(PairIndices(*dataset, {names[2], names[0]}),
            (std::vector<size_t>{2, 0}));
  EXPECT_THROW(PairIndices(*dataset, {"absent"}), Error);
}

TEST(ParseSize, AcceptsWxHOnly) {
  int w = 0, h = 0;
  ParseSize("320x240", &w, &h);
  EXPECT_EQ(w, 320);
  EXPECT_EQ(h, 240);
  for (const char* bad : {"320", "x240", "320x", "0x240", "32ox240", "-1x2"})
    EXPECT_THROW(ParseSize(bad, &w, &h), Error) << bad;
}

TEST(ParseShard, AcceptsKOverN) {
  const Shard shard = ParseShard("2/3");
  EXPECT_EQ(shard.index, 2);
  EXPECT_EQ(shard.count, 3);
  EXPECT_TRUE(shard.Contains(1));
  EXPECT_TRUE(shard.Contains(4));
  EXPECT_FALSE(shard.Contains(2));
  for (const char* bad : {"0/3", "4/3", "1", "1/x", "a/2"})
    EXPECT_THROW(ParseShard(bad), Error) << bad;
}

TEST(RunCommand, ReportsErrorsAsOneLine) {
  const test::CommandOutput unknown = test::RunCommand({"no-such-command"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("unknown command"), std::string::npos);
  const test::CommandOutput failed =
      test::RunCommand({"info", "/no/such/file.h5"});
  EXPECT_EQ(failed.exit_code, 1);
  EXPECT_EQ(failed.err.rfind("regnet info: error: ", 0), 0u) << failed.err;
  EXPECT_EQ(std::count(failed.err.begin(), failed.err.end(), '\n'), 1);
}

}  // namespace
}  // namespace regnet
