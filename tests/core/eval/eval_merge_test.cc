#include "core/eval/eval_merge.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "core/eval/eval_json.h"
#include "core/eval/eval_run.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/core/eval/eval_test_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;
using test::FakeOptions;
using test::TwoFiles;

TEST(MergeEvaluations, ShardsMergeToTheSummaryOfOneRun) {
  const std::string full = test::MakeTempDir("eval_one");
  EvaluationOptions o = FakeOptions({"half", "keep"}, 4);
  const std::string reference = SummaryJson(RunEvaluation(o, TwoFiles(), full));
  std::vector<std::string> shard_dirs;
  int evaluated = 0;
  for (int k = 1; k <= 3; ++k) {
    shard_dirs.push_back(test::MakeTempDir("eval_shard"));
    EvaluationOptions s = o;
    s.shard_index = k;
    s.shard_count = 3;
    const EvaluationReport r = RunEvaluation(s, TwoFiles(), shard_dirs.back());
    evaluated += r.pairs_evaluated;
    EXPECT_NE(SummaryJson(r), reference);
  }
  EXPECT_EQ(evaluated, 8);
  const std::string merged = test::MakeTempDir("eval_merged");
  const EvaluationReport m = MergeEvaluations(shard_dirs, merged);
  EXPECT_EQ(SummaryJson(m), reference);
  EXPECT_EQ(ReadFile(merged + "/summary.json"), reference);
  EXPECT_EQ(m.records.size(), 80u);

  // Merging a directory of another configuration is refused.
  const std::string other_dir = test::MakeTempDir("eval_other");
  EvaluationOptions other = o;
  other.num_trials = 2;
  RunEvaluation(other, TwoFiles(), other_dir);
  EXPECT_THROW(MergeEvaluations({full, other_dir}, test::MakeTempDir("eval_x")),
               Error);
  // Overlapping directories with the same results merge fine.
  EXPECT_EQ(SummaryJson(MergeEvaluations({full, shard_dirs[0]},
                                         test::MakeTempDir("eval_overlap"))),
            reference);
}

// Names in `dir` that start with '.' (the merge's temporaries).
std::vector<std::string> HiddenEntries(const std::string& dir) {
  std::vector<std::string> hidden;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name[0] == '.') hidden.push_back(name);
  }
  return hidden;
}

// Each bad pair file in an input is refused with its path and what is wrong,
// and neither --out nor a temporary beside it is left.
TEST(MergeEvaluations, RefusesABadPairFileAndWritesNothing) {
  const std::string base = test::MakeTempDir("eval_merge_bad");
  const std::string good = base + "/good", shard = base + "/shard";
  const std::string out = base + "/merged";
  RunEvaluation(FakeOptions({"half", "keep"}, 4), TwoFiles(), good);
  for (const auto& bad : test::BadPairEdits()) {
    fs::remove_all(shard);
    fs::copy(good, shard, fs::copy_options::recursive);
    const std::string path = PairFilePath(shard, "alpha", "a/0");
    test::EditPairFile(path, bad);
    try {
      MergeEvaluations({good, shard}, out);
      ADD_FAILURE() << bad.name << " was merged";
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path + ": "), std::string::npos)
          << bad.name << ": " << what;
      EXPECT_NE(what.find(bad.message), std::string::npos)
          << bad.name << ": " << what;
    }
    EXPECT_FALSE(fs::exists(out)) << bad.name;
    EXPECT_TRUE(HiddenEntries(base).empty()) << bad.name;
  }
  // The same directories unedited merge.
  fs::remove_all(shard);
  fs::copy(good, shard, fs::copy_options::recursive);
  EXPECT_EQ(MergeEvaluations({good, shard}, out).records.size(), 80u);
  EXPECT_TRUE(HiddenEntries(base).empty());
}

// Pair files that agree with themselves but not with each other are refused
// too: another data file under the same label, other results for one pair.
TEST(MergeEvaluations, RefusesPairFilesThatDisagree) {
  const std::string base = test::MakeTempDir("eval_merge_disagree");
  EvaluationOptions o = FakeOptions({"half", "keep"}, 4);
  RunEvaluation(o, TwoFiles(), base + "/a");
  EvaluationInput other_beta = test::MakeInput("beta", {"b3"});
  other_beta.hash = "fnv1a64:other";
  RunEvaluation(o, {other_beta}, base + "/b");
  EXPECT_THROW(MergeEvaluations({base + "/a", base + "/b"}, base + "/m1"),
               Error);
  EXPECT_FALSE(fs::exists(base + "/m1"));

  fs::copy(base + "/a", base + "/c", fs::copy_options::recursive);
  const std::string path = PairFilePath(base + "/c", "beta", "b1");
  PairFile f = ReadPairFile(path);
  f.records[2].final_error_pct += 1.0;
  WritePairFile(f, path);
  try {
    MergeEvaluations({base + "/a", base + "/c"}, base + "/m2");
    ADD_FAILURE() << "different results for one pair were merged";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("hold different results"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(base + "/m2"));
}

// --out may be an empty directory; one holding anything is refused as it is.
TEST(MergeEvaluations, WritesOnlyANewOrEmptyOut) {
  const std::string base = test::MakeTempDir("eval_merge_out");
  RunEvaluation(FakeOptions({"keep"}, 1), TwoFiles(), base + "/a");
  fs::create_directories(base + "/empty");
  EXPECT_EQ(MergeEvaluations({base + "/a"}, base + "/empty/").records.size(),
            16u);
  EXPECT_TRUE(fs::exists(base + "/empty/summary.json"));
  EXPECT_THROW(MergeEvaluations({base + "/a"}, base + "/a"), Error);
  EXPECT_THROW(MergeEvaluations({base + "/a"}, base + "/empty"), Error);
  EXPECT_EQ(ListPairFiles(base + "/empty").size(), 8u);
  EXPECT_TRUE(HiddenEntries(base).empty());
}

}  // namespace
}  // namespace regnet
