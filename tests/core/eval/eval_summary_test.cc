#include "core/eval/eval_summary.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace regnet {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(Bins, EdgesBelongToTheUpperBin) {
  EXPECT_EQ(InitialErrorBin(0.0), 0);
  EXPECT_EQ(InitialErrorBin(4.999999), 0);
  EXPECT_EQ(InitialErrorBin(5.0), 1);
  EXPECT_EQ(InitialErrorBin(9.99), 1);
  EXPECT_EQ(InitialErrorBin(10.0), 2);
  EXPECT_EQ(InitialErrorBin(25.0), 5);
  EXPECT_EQ(InitialErrorBin(29.999), 5);
  EXPECT_EQ(InitialErrorBin(30.0), 6);
  EXPECT_EQ(InitialErrorBin(100.0), 6);
  // Documented choice: above 100 % (and inf / NaN) is counted in the last bin.
  EXPECT_EQ(InitialErrorBin(250.0), 6);
  EXPECT_EQ(InitialErrorBin(kInf), 6);
  EXPECT_EQ(InitialErrorBin(kNaN), 6);
  const auto bins = EmptyErrorBins();
  ASSERT_EQ(bins.size(), 7u);
  EXPECT_EQ(bins[0].lo, 0.0);
  EXPECT_EQ(bins[0].hi, 5.0);
  EXPECT_EQ(bins[5].lo, 25.0);
  EXPECT_EQ(bins[5].hi, 30.0);
  EXPECT_EQ(bins[6].lo, 30.0);
  EXPECT_EQ(bins[6].hi, 100.0);
}

TrialRecord Rec(const std::string& method, const std::string& file, int trial,
                double initial, double final_pct, double rot = 0.0,
                double trans = 0.0) {
  TrialRecord r;
  r.method = method;
  r.file = file;
  r.pair = "p" + std::to_string(trial);
  r.trial = trial;
  r.initial_error_pct = initial;
  r.final_error_pct = final_pct;
  r.rotation_error_deg = rot;
  r.translation_error_deg = trans;
  r.termination = "max_iterations";
  return r;
}

TEST(Summarize, SuccessIsStrictlyBelowTheThreshold) {
  std::vector<TrialRecord> records = {
      Rec("m", "f", 0, 1.0, 4.9999), Rec("m", "f", 1, 1.0, 5.0),
      Rec("m", "f", 2, 1.0, 5.0001), Rec("m", "f", 3, 1.0, kInf),
      Rec("m", "f", 4, 1.0, kNaN)};
  const auto s = Summarize(records, {"m"});
  const MethodFileSummary& e = s.summaries.at("m").at("f");
  EXPECT_EQ(e.num_trials, 5);
  EXPECT_DOUBLE_EQ(e.success_ratio, 0.2);
  EXPECT_EQ(e.bins[0].count, 5);
  EXPECT_DOUBLE_EQ(e.bins[0].success_ratio, 0.2);
  EXPECT_TRUE(std::isnan(e.bins[1].success_ratio));  // empty bin
  EXPECT_EQ(e.bins[1].count, 0);
}

// The verdict as a classifier: trusted = not a failure; precision over the
// trusted trials, recall over the successes.
TEST(Summarize, VerdictPrecisionAndRecall) {
  std::vector<TrialRecord> records = {
      Rec("m", "f", 0, 9.0, 1.0),    // trusted success
      Rec("m", "f", 1, 9.0, 2.0),    // trusted success
      Rec("m", "f", 2, 9.0, 30.0),   // trusted failure: lowers precision
      Rec("m", "f", 3, 9.0, 3.0),    // untrusted success: lowers recall
      Rec("m", "f", 4, 9.0, 40.0),   // untrusted failure
      Rec("m", "f", 5, 9.0, 50.0)};  // threw
  records[3].termination = "failure";
  records[4].termination = "failure";
  records[5].termination = "exception";
  const EvaluationSummary s = Summarize(records, {"m"});
  const MethodFileSummary& e = s.summaries.at("m").at("f");
  EXPECT_EQ(e.num_trials, 6);
  EXPECT_EQ(e.num_trusted, 3);
  EXPECT_DOUBLE_EQ(e.verdict_precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(e.verdict_recall, 2.0 / 3.0);
}

TEST(Summarize, BinsRecallAndMotionErrors) {
  std::vector<TrialRecord> records;
  // Identity trials: motion errors (rot 1, 2, 6 -> mean 3, median 2).
  for (double rot : {1.0, 2.0, 6.0}) {
    records.push_back(Rec("m", "f", kIdentityTrial, 50.0, 50.0, rot, 2 * rot));
  }
  // Distorted: (initial, final).
  const std::vector<std::pair<double, double>> trials = {
      {0.0, 0.5},  {4.9, 1.0},   {5.0, 1.5},    {12.0, 2.0},
      {30.0, 4.0}, {100.0, 5.0}, {150.0, 10.0}, {kInf, 0.1}};
  for (size_t i = 0; i < trials.size(); ++i) {
    records.push_back(Rec("m", "f", static_cast<int>(i), trials[i].first,
                          trials[i].second, 90.0));
  }
  // Another file, which must not mix in.
  records.push_back(Rec("m", "g", 0, 1.0, 99.0));
  const auto s = Summarize(records, {"m"});
  ASSERT_EQ(s.files, (std::vector<std::string>{"f", "g"}));
  const MethodFileSummary& e = s.summaries.at("m").at("f");
  EXPECT_EQ(e.num_pairs, 3);
  EXPECT_DOUBLE_EQ(e.rotation_error_deg.mean, 3.0);
  EXPECT_DOUBLE_EQ(e.rotation_error_deg.median, 2.0);
  EXPECT_DOUBLE_EQ(e.translation_error_deg.mean, 6.0);
  EXPECT_DOUBLE_EQ(e.translation_error_deg.median, 4.0);
  EXPECT_EQ(e.num_trials, 8);
  // final < 1: 0.5, 0.1; < 2: + 1.0, 1.5; < 5: + 2.0, 4.0.
  EXPECT_DOUBLE_EQ(e.recall_1, 2.0 / 8);
  EXPECT_DOUBLE_EQ(e.recall_2, 4.0 / 8);
  EXPECT_DOUBLE_EQ(e.recall_5, 6.0 / 8);
  EXPECT_DOUBLE_EQ(e.success_ratio, 6.0 / 8);
  const std::vector<int> counts = {2, 1, 1, 0, 0, 0, 4};
  for (int b = 0; b < 7; ++b) EXPECT_EQ(e.bins[b].count, counts[b]) << b;
  EXPECT_DOUBLE_EQ(e.bins[0].success_ratio, 1.0);
  // [30, 100]: 30 -> 4.0 ok, 100 -> 5.0 no, 150 -> 10 no, inf -> 0.1 ok.
  EXPECT_DOUBLE_EQ(e.bins[6].success_ratio, 0.5);
  EXPECT_EQ(e.initial_above_100, 2);
  EXPECT_EQ(s.summaries.at("m").at("g").num_trials, 1);
  EXPECT_DOUBLE_EQ(s.summaries.at("m").at("g").success_ratio, 0.0);
}

// Depth errors are means over the identity trials that returned depth; the
// methods keep the given order and unknown ones follow in sorted order.
TEST(Summarize, DepthErrorsAndMethodOrder) {
  std::vector<TrialRecord> records;
  for (int k = 0; k < 3; ++k) {
    TrialRecord r = Rec("m", "f", kIdentityTrial, 1.0, 1.0);
    if (k < 2) {
      r.depth_l1_inv = 0.1 * (k + 1);
      r.depth_sc_inv = 0.2 * (k + 1);
      r.depth_l1_rel = 0.3 * (k + 1);
    }
    records.push_back(r);
  }
  records.push_back(Rec("z", "f", 0, 1.0, 1.0));
  records.push_back(Rec("b", "f", 0, 1.0, 1.0));
  const auto s = Summarize(records, {"m"});
  EXPECT_EQ(s.methods, (std::vector<std::string>{"m", "b", "z"}));
  const MethodFileSummary& e = s.summaries.at("m").at("f");
  EXPECT_EQ(e.num_pairs, 3);
  EXPECT_EQ(e.depth_pairs, 2);
  EXPECT_DOUBLE_EQ(e.depth_l1_inv, 0.15);
  EXPECT_DOUBLE_EQ(e.depth_sc_inv, 0.3);
  EXPECT_DOUBLE_EQ(e.depth_l1_rel, 0.45);
  EXPECT_EQ(s.summaries.at("b").at("f").depth_pairs, 0);
  EXPECT_TRUE(std::isnan(s.summaries.at("b").at("f").depth_l1_inv));
}

// The initial depth's errors are means over the identity trials that have
// them; the pooled summary weighs every pair of every file the same.
TEST(Summarize, InitialDepthErrorsPerFileAndPooled) {
  std::vector<TrialRecord> records;
  // File f: two pairs with both depths; file g: one pair with the refined
  // depth only, one with both.
  const struct {
    const char* file;
    double refined, initial;
  } pairs[] = {
      {"f", 0.1, 0.4}, {"f", 0.3, 0.8}, {"g", 0.5, kNaN}, {"g", 0.7, 1.2}};
  for (const auto& p : pairs) {
    TrialRecord r = Rec("m", p.file, kIdentityTrial, 1.0, 1.0);
    r.depth_l1_inv = r.depth_sc_inv = r.depth_l1_rel = p.refined;
    r.initial_depth_l1_inv = p.initial;
    r.initial_depth_sc_inv = 2 * p.initial;
    r.initial_depth_l1_rel = 3 * p.initial;
    records.push_back(r);
  }
  records.push_back(Rec("m", "g", 0, 1.0, 1.0));  // distorted: no depth
  const auto s = Summarize(records, {"m"});
  const MethodFileSummary& f = s.summaries.at("m").at("f");
  EXPECT_EQ(f.initial_depth_pairs, 2);
  EXPECT_DOUBLE_EQ(f.initial_depth_l1_inv, 0.6);
  EXPECT_DOUBLE_EQ(f.initial_depth_sc_inv, 1.2);
  EXPECT_DOUBLE_EQ(f.initial_depth_l1_rel, 1.8);
  const MethodFileSummary& g = s.summaries.at("m").at("g");
  EXPECT_EQ(g.depth_pairs, 2);
  EXPECT_EQ(g.initial_depth_pairs, 1);
  EXPECT_DOUBLE_EQ(g.initial_depth_l1_inv, 1.2);
  const MethodFileSummary& all = s.pooled.at("m");
  EXPECT_EQ(all.num_pairs, 4);
  EXPECT_EQ(all.num_trials, 1);
  EXPECT_EQ(all.depth_pairs, 4);
  EXPECT_DOUBLE_EQ(all.depth_l1_inv, 0.4);
  EXPECT_EQ(all.initial_depth_pairs, 3);
  EXPECT_DOUBLE_EQ(all.initial_depth_l1_inv, 0.8);
  EXPECT_DOUBLE_EQ(all.initial_depth_l1_rel, 2.4);
  EXPECT_EQ(all.trajectory_frames, 0);
}

TEST(Summarize, MeanMedian) {
  EXPECT_TRUE(std::isnan(ComputeMeanMedian({}).mean));
  EXPECT_DOUBLE_EQ(ComputeMeanMedian({4, 1, 3, 2}).median, 2.5);
  EXPECT_DOUBLE_EQ(ComputeMeanMedian({4, 1, 3, 2}).mean, 2.5);
}

// Identity trials of method "m" on file "seq" over the pairs `names`, pair k
// with ground truth next_from_prev[k] and the estimate keeping the identity.
std::vector<TrialRecord> SequenceRecords(
    const std::vector<std::string>& names,
    const std::vector<Rigid3d>& next_from_prev) {
  std::vector<TrialRecord> records;
  for (size_t k = 0; k < names.size(); ++k) {
    TrialRecord r = Rec("m", "seq", kIdentityTrial, 1.0, 1.0);
    r.pair = names[k];
    r.gt_cam1_from_cam0 = next_from_prev[k];
    records.push_back(r);
  }
  return records;
}

TEST(Summarize, RelativePoseErrorOfTheChainedIdentityTrials) {
  // The camera moves 0.1 then 0.2 along x; the estimates keep the identity,
  // so E_k = gt_k and the RMSE is sqrt((0.1^2 + 0.2^2) / 2).
  const std::vector<Rigid3d> gt = {
      Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.1, 0, 0)),
      Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.2, 0, 0))};
  // Out of order: the chain is found from the names.
  const EvaluationSummary s =
      Summarize(SequenceRecords({"2.0_3.0", "1.0_2.0"}, {gt[1], gt[0]}), {"m"});
  const MethodFileSummary& e = s.summaries.at("m").at("seq");
  EXPECT_EQ(e.trajectory_frames, 3);
  EXPECT_EQ(e.trajectory_rpe.delta, 1);
  EXPECT_EQ(e.trajectory_rpe.num_pairs, 2);
  EXPECT_NEAR(e.trajectory_rpe.translation_rmse, std::sqrt((0.01 + 0.04) / 2.0),
              1e-12);
  EXPECT_NEAR(e.trajectory_rpe.rotation_rmse_deg, 0.0, 1e-12);
}

TEST(Summarize, NoTrajectoryWithoutAChainOrGroundTruth) {
  const std::vector<Rigid3d> gt(2);
  // A gap between the pairs.
  EXPECT_EQ(Summarize(SequenceRecords({"1.0_2.0", "3.0_4.0"}, gt), {"m"})
                .summaries.at("m")
                .at("seq")
                .trajectory_frames,
            0);
  // Pair files written without the ground truth.
  std::vector<TrialRecord> records =
      SequenceRecords({"1.0_2.0", "2.0_3.0"}, gt);
  records[1].gt_cam1_from_cam0.reset();
  const MethodFileSummary e =
      Summarize(records, {"m"}).summaries.at("m").at("seq");
  EXPECT_EQ(e.trajectory_frames, 0);
  EXPECT_TRUE(std::isnan(e.trajectory_rpe.translation_rmse));
}

}  // namespace
}  // namespace regnet
