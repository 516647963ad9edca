#pragma once

// Per-method, per-file summaries of trial records (docs/PROTOCOL.md section
// 3): DeMoN motion errors from the identity start, success ratio and recall
// over the distorted starts, success per initial-error bin, depth errors, and
// on sequences the relative pose error of the chained trajectory (section 6).

#include <map>
#include <string>
#include <vector>

#include "core/eval/eval_trial.h"
#include "core/eval/metrics.h"

namespace regnet {

// Bins of the initial reprojection error (docs/PROTOCOL.md section 3): [0,5),
// [5,10), ..., [25,30), [30,100]. Initial errors above 100 % (and +inf) are
// counted in the last bin and also in MethodFileSummary::initial_above_100.
struct ErrorBin {
  double lo = 0.0;
  double hi = 0.0;
  int count = 0;
  // Successful trials / count; NaN when count == 0.
  double success_ratio = 0.0;
};
// The bin index of an initial error, 0..6.
int InitialErrorBin(double initial_error_pct);
std::vector<ErrorBin> EmptyErrorBins();

// Mean and median; NaN for no values.
struct MeanMedian {
  double mean = 0.0;
  double median = 0.0;
};
MeanMedian ComputeMeanMedian(std::vector<double> values);

// One method on one data file.
struct MethodFileSummary {
  // DeMoN motion errors over the identity trials (one per pair).
  MeanMedian rotation_error_deg;
  MeanMedian translation_error_deg;
  int num_pairs = 0;
  // Over the distorted trials.
  int num_trials = 0;
  double success_ratio = 0.0;  // final < threshold; NaN without trials
  // Fraction of distorted trials with final error < 1, 2 and 5 % of the width.
  double recall_1 = 0.0;
  double recall_2 = 0.0;
  double recall_5 = 0.0;
  std::vector<ErrorBin> bins;
  // The verdict as a classifier of the distorted trials (a trial is trusted
  // unless its termination is failure, exception or non_finite_pose): the
  // number trusted, the fraction of those that succeeded (precision) and of
  // the successes that were trusted (recall); NaN when undefined.
  int num_trusted = 0;
  double verdict_precision = 0.0;
  double verdict_recall = 0.0;
  // Distorted trials whose initial error exceeds 100 % (inside the last bin).
  int initial_above_100 = 0;
  // Mean DeMoN depth errors over the identity trials that returned depth; NaN
  // when none did (then depth_pairs = 0).
  int depth_pairs = 0;
  double depth_l1_inv = 0.0;
  double depth_sc_inv = 0.0;
  double depth_l1_rel = 0.0;
  // The same means of the depth that entered the methods' joint refinement
  // of depth and pose (TrialRecord::initial_depth_*), over the identity trials
  // that have it.
  int initial_depth_pairs = 0;
  double initial_depth_l1_inv = 0.0;
  double initial_depth_sc_inv = 0.0;
  double initial_depth_l1_rel = 0.0;
  // On a sequence, whose pairs chain consecutive frames (a TUM sequence paired
  // with stride 1): the trajectory chained from the identity trials' poses,
  // its number of frames and its relative pose error against the chained
  // ground truth at delta = 1 frame (docs/PROTOCOL.md section 6). 0 frames
  // (and NaN errors) when the pairs form no chain or a pair file lacks the
  // ground truth.
  int trajectory_frames = 0;
  RelativePoseError trajectory_rpe;
  // Mean and median wall time per trial (all trials), ms. Not in summary.json,
  // which depends on the trials' outcomes only.
  MeanMedian time_ms;
};

// Summaries per method (options order), then per file label (sorted).
struct EvaluationSummary {
  std::vector<std::string> methods;
  std::vector<std::string> files;
  // summaries[method][file]
  std::map<std::string, std::map<std::string, MethodFileSummary>> summaries;
  // pooled[method]: the method's trials of every file as one set (every pair
  // weighs the same, whatever its file), without a trajectory.
  std::map<std::string, MethodFileSummary> pooled;
};

// Aggregates trial records into per-method, per-file summaries. `methods` fixes
// the order (methods absent from it are appended in sorted order).
EvaluationSummary Summarize(const std::vector<TrialRecord>& records,
                            const std::vector<std::string>& methods,
                            double success_threshold_pct = 5.0);

}  // namespace regnet
