#include "tools/command_util.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <new>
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
  // Obviously impossible sizes are refused before anything is allocated.
  ParseSize("16384x4096", &w, &h);
  for (const char* big : {"100000x100000", "16385x16", "16384x4097"})
    EXPECT_THROW(ParseSize(big, &w, &h), Error) << big;
}

TEST(AddIntOption, RefusesValuesOutsideTheSharedRangeAndSaysWhichInTheHelp) {
  CLI::App app;
  int jobs = 1;
  AddIntOption(app, "--jobs", &jobs, "pairs in parallel", kJobsRange);
  EXPECT_NE(app.help().find("pairs in parallel, an integer in [1, 1024]"),
            std::string::npos)
      << app.help();
  Parse(app, {"--jobs", "1024"});
  EXPECT_EQ(jobs, 1024);
  for (const char* bad : {"0", "1025", "100000", "-3", "two", "1e3"}) {
    CLI::App again;
    AddIntOption(again, "--jobs", &jobs, "pairs in parallel", kJobsRange);
    EXPECT_THROW(Parse(again, {"--jobs", bad}), CLI::ParseError) << bad;
  }
  EXPECT_NO_THROW(CheckInRange("--iters", 100000, kItersRange));
  try {
    CheckInRange("--iters", 100001, kItersRange);
    ADD_FAILURE() << "100001 iterations accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "--iters must be in [0, 100000], got 100001");
  }
}

TEST(AddSeedOption, AcceptsEveryUint64AndNothingElse) {
  uint64_t seed = 0;
  CLI::App app;
  AddSeedOption(app, &seed, "seed");
  Parse(app, {"--seed", "18446744073709551615"});
  EXPECT_EQ(seed, 18446744073709551615ull);
  for (const char* bad : {"-1", "18446744073709551616", "+3", "3.0", "x"}) {
    CLI::App again;
    AddSeedOption(again, &seed, "seed");
    EXPECT_THROW(Parse(again, {"--seed", bad}), CLI::ParseError) << bad;
  }
}

TEST(AddGridOption, OnlyOddGridsInRange) {
  int grid = 0;
  CLI::App app;
  AddGridOption(app, &grid, "cells per axis");
  Parse(app, {"--grid", "5"});
  EXPECT_EQ(grid, 5);
  for (const char* bad : {"4", "1", "1003", "-5"}) {
    CLI::App again;
    AddGridOption(again, &grid, "cells per axis");
    EXPECT_THROW(Parse(again, {"--grid", bad}), CLI::ParseError) << bad;
  }
  EXPECT_THROW(CheckGrid(4), Error);
}

TEST(CheckOutputPath, RefusesExistingOutputsUnlessForced) {
  namespace fs = std::filesystem;
  const std::string dir = test::MakeTempDir("command_util");
  const std::string file = dir + "/f.h5", empty = dir + "/empty",
                    full = dir + "/full";
  std::ofstream(file) << "x";
  fs::create_directory(empty);
  fs::create_directory(full);
  std::ofstream(full + "/a") << "x";
  EXPECT_NO_THROW(CheckOutputPath(dir + "/new.h5", "--out", false));
  EXPECT_NO_THROW(CheckOutputPath(empty, "--out", false));
  EXPECT_NO_THROW(CheckOutputPath("", "--ply", false));
  for (const std::string& existing : {file, full}) {
    try {
      CheckOutputPath(existing, "--to", false);
      ADD_FAILURE() << existing << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(
          std::string(e.what()),
          "--to " + existing + ": already exists (pass --force to replace it)");
    }
    EXPECT_NO_THROW(CheckOutputPath(existing, "--to", true));
  }
}

TEST(CheckInputFile, NamesTheFlag) {
  const std::string dir = test::MakeTempDir("command_util");
  EXPECT_NO_THROW(CheckInputFile("", "--model"));
  try {
    CheckInputFile(dir, "--model");
    ADD_FAILURE() << "a directory accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "--model " + dir + ": is a directory, expected a file");
  }
}

TEST(UsesModelInputSize, AnyLearnedStage) {
  EXPECT_TRUE(UsesModelInputSize("regnet"));
  EXPECT_TRUE(UsesModelInputSize("sift-pnp+learned-feature"));
  EXPECT_FALSE(UsesModelInputSize("conventional"));
  EXPECT_FALSE(UsesModelInputSize("sift+conventional"));
}

TEST(RunCommand, OutOfMemoryNamesTheSizeFlagsGiven) {
  CLI::App app{"test", "regnet test"};
  std::string size;
  int jobs = 1;
  AddSizeOption(app, &size, "working size");
  AddIntOption(app, "--jobs", &jobs, "jobs", kJobsRange);
  const test::CommandOutput run = test::RunCommand(
      [&](int argc, char** argv) {
        return RunCommand(app, argc, argv,
                          []() -> int { throw std::bad_alloc(); });
      },
      {"test", "--size", "9000x9000", "--jobs", "8"});
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.err.find("regnet test: error: out of memory with --size "
                         "9000x9000, --jobs 8"),
            std::string::npos)
      << run.err;
  EXPECT_EQ(run.err.find("std::bad_alloc"), std::string::npos) << run.err;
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
