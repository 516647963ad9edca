#include "core/eval/eval_run.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <vector>

#include "core/eval/eval_json.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/core/eval/eval_test_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

using test::FakeFactory;
using test::FakeOptions;
using test::MakeInput;
using test::TwoFiles;

// Pairs are matched by name: the order of a file's pairs does not change any
// trial.
TEST(RunEvaluation, MatchesPairsByName) {
  const std::string d1 = test::MakeTempDir("eval_order1");
  const std::string d2 = test::MakeTempDir("eval_order2");
  EvaluationOptions o = FakeOptions({"half"}, 3);
  RunEvaluation(o, {MakeInput("f", {"p1", "p2", "p3"})}, d1);
  RunEvaluation(o, {MakeInput("f", {"p3", "p1", "p2"})}, d2);
  EXPECT_EQ(SummaryJson(LoadEvaluation(d1)), SummaryJson(LoadEvaluation(d2)));
  const auto a = LoadEvaluation(d1).records;
  const auto b = LoadEvaluation(d2).records;
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].pair, b[i].pair);
    EXPECT_EQ(a[i].final_error_pct, b[i].final_error_pct);
  }
}

TEST(RunEvaluation, ResumeSkipsDonePairsAndGivesTheSameSummary) {
  const std::string full = test::MakeTempDir("eval_full");
  const std::string resumed = test::MakeTempDir("eval_resumed");
  EvaluationOptions o = FakeOptions({"half", "keep"}, 4);
  const std::string reference = SummaryJson(RunEvaluation(o, TwoFiles(), full));

  // A first, partial run (the a/* pairs only), then the whole set.
  EvaluationOptions partial = o;
  partial.pair_glob = "a/*";
  EXPECT_EQ(RunEvaluation(partial, TwoFiles(), resumed).pairs_evaluated, 5);
  std::atomic<int> reads{0}, calls{0};
  EvaluationOptions counted = o;
  counted.method_factory = FakeFactory(&calls);
  counted.num_jobs = 2;
  const EvaluationReport r = RunEvaluation(counted, TwoFiles(&reads), resumed);
  EXPECT_EQ(r.pairs_skipped, 5);
  EXPECT_EQ(r.pairs_evaluated, 3);
  EXPECT_EQ(reads.load(), 3);
  EXPECT_EQ(calls.load(), 3 * 2 * 5);
  EXPECT_EQ(SummaryJson(r), reference);
  EXPECT_EQ(ReadFile(resumed + "/summary.json"), reference);

  // Resuming with another configuration is refused, naming the difference.
  EvaluationOptions other = o;
  other.seed = 8;
  try {
    RunEvaluation(other, TwoFiles(), resumed);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("seed"), std::string::npos)
        << e.what();
  }
}

// A resumed run evaluates a pair again when its pair file is bad, saying on
// stderr which file and why; the summary is that of a clean run.
TEST(RunEvaluation, ResumeRecomputesABadPairFileNamingIt) {
  namespace fs = std::filesystem;
  const std::string base = test::MakeTempDir("eval_resume_bad");
  const std::string full = base + "/full", resumed = base + "/resumed";
  EvaluationOptions o = FakeOptions({"half", "keep"}, 4);
  const std::string reference = SummaryJson(RunEvaluation(o, TwoFiles(), full));
  for (const auto& bad : test::BadPairEdits()) {
    fs::remove_all(resumed);
    fs::copy(full, resumed, fs::copy_options::recursive);
    const std::string path = PairFilePath(resumed, "alpha", "a/0");
    test::EditPairFile(path, bad);
    std::atomic<int> reads{0};
    testing::internal::CaptureStderr();
    const EvaluationReport r = RunEvaluation(o, TwoFiles(&reads), resumed);
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(r.pairs_evaluated, 1) << bad.name;
    EXPECT_EQ(r.pairs_skipped, 7) << bad.name;
    EXPECT_EQ(reads.load(), 1) << bad.name;
    EXPECT_EQ(SummaryJson(r), reference) << bad.name;
    EXPECT_NE(err.find("recomputing " + path + ": "), std::string::npos)
        << bad.name << ": " << err;
    EXPECT_NE(err.find(bad.message), std::string::npos)
        << bad.name << ": " << err;
    EXPECT_NO_THROW(ReadPairFile(path)) << bad.name;
  }
}

// A bad pair file that this run does not select cannot be recomputed: the run
// stops before any work, naming it.
TEST(RunEvaluation, ABadPairFileOutsideTheSelectionStopsTheRun) {
  const std::string dir = test::MakeTempDir("eval_resume_other");
  EvaluationOptions o = FakeOptions({"half", "keep"}, 4);
  RunEvaluation(o, TwoFiles(), dir);
  const std::string path = PairFilePath(dir, "beta", "b1");
  test::EditPairFile(path, test::BadPairEdits()[0]);
  EvaluationOptions partial = o;
  partial.pair_glob = "a/*";
  std::atomic<int> reads{0};
  try {
    RunEvaluation(partial, TwoFiles(&reads), dir);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": "), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(reads.load(), 0);
}

// A sound pair file of a pair its data file does not have is refused.
TEST(RunEvaluation, APairFileOfAPairNotInTheDataFileStopsTheRun) {
  const std::string dir = test::MakeTempDir("eval_resume_foreign");
  EvaluationOptions o = FakeOptions({"keep"}, 1);
  RunEvaluation(o, {MakeInput("alpha", {"a/0", "a/9"})}, dir);
  try {
    RunEvaluation(o, TwoFiles(), dir);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(PairFilePath(dir, "alpha", "a/9") +
                                         " holds pair 'a/9', which"),
              std::string::npos)
        << e.what();
  }
}

TEST(RunEvaluation, RejectsUnknownMethodsBeforeAnyWork) {
  std::atomic<int> reads{0};
  EvaluationOptions o = FakeOptions({"keep", "nope"}, 1);
  const std::string dir = test::MakeTempDir("eval_unknown");
  EXPECT_THROW(RunEvaluation(o, TwoFiles(&reads), dir), Error);
  EXPECT_EQ(reads.load(), 0);
}

}  // namespace
}  // namespace regnet
