#include "core/eval/eval_report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "core/eval/eval_json.h"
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

// A sequence: pairs "1_2", "2_3", "3_4" chain four frames. keep stays at the
// identity, so each E_k of the relative pose error is the pair's ground truth
// (MakePair: translation (tx, 0.1 tx, 0), no rotation); oracle has none.
TEST(SummaryMarkdown, ReportsTheRelativePoseErrorOfASequence) {
  const std::string dir = test::MakeTempDir("eval_sequence");
  const std::vector<std::string> names = {"1_2", "2_3", "3_4"};
  const EvaluationReport r = RunEvaluation(
      FakeOptions({"oracle", "keep"}, 1), {test::MakeInput("seq", names)}, dir);
  double sum_t2 = 0.0;
  for (const auto& name : names) {
    const double tx = 0.05 + 0.03 * (name.back() - '0');
    sum_t2 += tx * tx * (1.0 + 0.01);
  }
  const MethodFileSummary& keep = r.summary.summaries.at("keep").at("seq");
  const MethodFileSummary& oracle = r.summary.summaries.at("oracle").at("seq");
  EXPECT_EQ(keep.trajectory_frames, 4);
  EXPECT_NEAR(keep.trajectory_rpe.translation_rmse, std::sqrt(sum_t2 / 3),
              1e-12);
  EXPECT_NEAR(keep.trajectory_rpe.rotation_rmse_deg, 0.0, 1e-9);
  EXPECT_NEAR(oracle.trajectory_rpe.translation_rmse, 0.0, 1e-12);
  const std::string md = ReadFile(dir + "/summary.md");
  EXPECT_NE(md.find("| method | frames | RPE transl. RMSE (m) | RPE rot. RMSE "
                    "(deg) |"),
            std::string::npos);
  char row[128];
  std::snprintf(row, sizeof(row), "| keep | 4 | %.4f | 0.000 |",
                std::sqrt(sum_t2 / 3));
  EXPECT_NE(md.find(row), std::string::npos) << md;
  const std::string summary = ReadFile(dir + "/summary.json");
  EXPECT_NE(summary.find("\"translation_rmse_m\""), std::string::npos);
  // Pairs of another data file form no sequence: no trajectory table.
  const std::string other = test::MakeTempDir("eval_no_sequence");
  RunEvaluation(FakeOptions({"keep"}, 1), test::TwoFiles(), other);
  EXPECT_EQ(ReadFile(other + "/summary.md").find("RPE"), std::string::npos);
}

// Mono mode: each file's depth table and the pooled one hold the refined and
// the initial depth's errors of the methods that return depth.
TEST(SummaryMarkdown, ReportsRefinedAndInitialDepthPerFileAndPooled) {
  const std::string dir = test::MakeTempDir("eval_depth");
  EvaluationOptions o = FakeOptions({"depth2", "keep"}, 1);
  o.mode = DepthMode::kMono;
  const EvaluationReport r = RunEvaluation(o, TwoFiles(), dir);
  const std::string md = ReadFile(dir + "/summary.md");
  EXPECT_NE(md.find("| method | pairs | L1-inv | sc-inv | L1-rel | initial "
                    "L1-inv | initial sc-inv | initial L1-rel |"),
            std::string::npos)
      << md;
  // sc-inv and L1-rel do not depend on the pair's translation: the fake's
  // initial depth (1 and 4 against 2) gives log 2 and 0.75 on every pair.
  const size_t pooled = md.find("## " + std::string(kPooledSection));
  ASSERT_NE(pooled, std::string::npos) << md;
  const size_t row = md.find("| depth2 | 8 | ", pooled);
  ASSERT_NE(row, std::string::npos) << md;
  EXPECT_NE(md.find("| 0.0000 | 1.0000 | ", row), std::string::npos) << md;
  EXPECT_NE(md.find("| 0.6931 | 0.7500 |", row), std::string::npos) << md;
  EXPECT_EQ(md.find("| keep |", pooled), std::string::npos) << md;

  const auto summary = nlohmann::json::parse(ReadFile(dir + "/summary.json"));
  const auto& p = summary.at("pooled_depth_errors").at("depth2");
  EXPECT_EQ(p.at("depth_errors").at("num_pairs"), 8);
  EXPECT_EQ(p.at("initial_depth_errors").at("num_pairs"), 8);
  EXPECT_NEAR(p.at("initial_depth_errors").at("sc_inv").get<double>(),
              std::log(2.0), 1e-6);
  EXPECT_FALSE(summary.at("pooled_depth_errors").contains("keep"));
  const std::string file = r.summary.files.front();  // alpha, 5 pairs
  EXPECT_EQ(summary.at("results")
                .at("depth2")
                .at(file)
                .at("initial_depth_errors")
                .at("num_pairs"),
            5);

  // RGB-D mode reports no depth errors at all.
  const std::string rgbd = test::MakeTempDir("eval_depth_rgbd");
  o.mode = DepthMode::kRgbd;
  RunEvaluation(o, TwoFiles(), rgbd);
  EXPECT_EQ(ReadFile(rgbd + "/summary.md").find("L1-inv"), std::string::npos);
}

}  // namespace
}  // namespace regnet
