#include "core/eval/eval_report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <limits>

#include "core/eval/eval_run.h"
#include "core/util/file_util.h"
#include "tests/core/eval/eval_test_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

using test::FakeOptions;
using test::TwoFiles;

TEST(WriteEvaluationReport, WritesTheReportFiles) {
  const std::string dir = test::MakeTempDir("eval_files");
  EvaluationOptions o = FakeOptions({"half", "keep"}, 4);
  const EvaluationReport r = RunEvaluation(o, TwoFiles(), dir);
  EXPECT_EQ(r.pairs_evaluated, 8);
  EXPECT_EQ(r.records.size(), 8u * 2 * 5);
  for (const char* f : {"report.json", "summary.json", "summary.md",
                        "trials.csv", "cdf.csv", "success_by_bin.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) / f)) << f;
  }
  EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(dir) /
                                      "pairs/alpha/a%2F0.json"));
  const std::string summary = ReadFile(dir + "/summary.json");
  EXPECT_NE(summary.find("\"rotation_error_deg\""), std::string::npos);
  EXPECT_NE(summary.find("\"recall\""), std::string::npos);
  EXPECT_NE(summary.find("\"bins\""), std::string::npos);
  const std::string md = ReadFile(dir + "/summary.md");
  EXPECT_NE(md.find("## alpha"), std::string::npos);
  EXPECT_NE(md.find("| seed | 7 |"), std::string::npos);
  EXPECT_NE(md.find("fnv1a64:beta"), std::string::npos);
  // half converges from every start here (halving a <= 10 deg distortion).
  const MethodFileSummary& keep = r.summary.summaries.at("keep").at("alpha");
  const MethodFileSummary& half = r.summary.summaries.at("half").at("alpha");
  EXPECT_EQ(keep.num_trials, 20);
  EXPECT_EQ(keep.num_pairs, 5);
  EXPECT_GE(half.recall_5, keep.recall_5);
  // trials.csv: header + one line per trial.
  const std::string csv = ReadFile(dir + "/trials.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 80);
}

TrialRecord Trial(const std::string& method, int trial, double initial,
                  double final_pct) {
  TrialRecord r;
  r.method = method;
  r.file = "f,1";
  r.pair = "p";
  r.trial = trial;
  r.initial_error_pct = initial;
  r.final_error_pct = final_pct;
  r.termination = "max_iterations";
  return r;
}

// A report of one file with two methods, by hand (success threshold 5 %).
EvaluationReport HandReport() {
  const double inf = std::numeric_limits<double>::infinity();
  EvaluationReport report;
  report.config_json = "{\"success_threshold_pct\": 5.0}";
  report.records = {Trial("a", kIdentityTrial, 9.0, 1.0),
                    Trial("a", 0, 20.0, 4.0), Trial("a", 1, 10.0, inf),
                    Trial("b", 0, 20.0, 6.0), Trial("b", 1, 10.0, 2.0)};
  report.summary = Summarize(report.records, {"a", "b"});
  return report;
}

// Fields with separators are quoted; the success column is empty for the
// identity start and 1 / 0 against the threshold otherwise.
TEST(TrialsCsv, QuotesFieldsAndMarksSuccess) {
  const std::string csv = TrialsCsv(HandReport());
  EXPECT_NE(csv.find("\"f,1\",p,a,identity,9,1,0,0,0,max_iterations,\n"),
            std::string::npos)
      << csv;
  EXPECT_NE(csv.find("\"f,1\",p,a,0,20,4,0,0,0,max_iterations,1\n"),
            std::string::npos);
  EXPECT_NE(csv.find("\"f,1\",p,a,1,10,inf,0,0,0,max_iterations,0\n"),
            std::string::npos);
  EXPECT_NE(csv.find("\"f,1\",p,b,0,20,6,0,0,0,max_iterations,0\n"),
            std::string::npos);
}

// The initial errors come first; fractions are rank / trials, so an infinite
// final error is left out and its curve stays below 1.
TEST(CdfCsv, CurvesOfTheDistortedTrials) {
  EXPECT_EQ(CdfCsv(HandReport()),
            "file,curve,error_pct,fraction\n"
            "\"f,1\",initial,10,0.5\n"
            "\"f,1\",initial,20,1\n"
            "\"f,1\",a,4,0.5\n"
            "\"f,1\",b,2,0.5\n"
            "\"f,1\",b,6,1\n");
}

TEST(SuccessByBinCsv, OneLinePerMethodAndBin) {
  const std::string csv = SuccessByBinCsv(HandReport());
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 2 * 7);
  EXPECT_NE(csv.find("\"f,1\",a,10,15,1,0\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\"f,1\",b,20,25,1,0\n"), std::string::npos);
  EXPECT_NE(csv.find("\"f,1\",b,10,15,1,1\n"), std::string::npos);
  EXPECT_NE(csv.find("\"f,1\",a,0,5,0,\n"), std::string::npos);
}

}  // namespace
}  // namespace regnet
