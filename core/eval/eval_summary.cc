#include "core/eval/eval_summary.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include "core/geometry/trajectory.h"

namespace regnet {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Bin edges of docs/PROTOCOL.md section 3, in % of the width.
constexpr double kBinEdges[] = {0, 5, 10, 15, 20, 25, 30, 100};
constexpr int kNumBins = 7;
// Recall thresholds, % of the width.
constexpr double kRecallPct[] = {1.0, 2.0, 5.0};

double Ratio(int num, int den) {
  return den == 0 ? kNaN : static_cast<double>(num) / den;
}

// The values one method's trials on one file contribute to its summary.
// The DeMoN depth errors of identity trials.
struct DepthTotals {
  std::vector<double> l1_inv, sc_inv, l1_rel;

  // Adds a trial's errors unless all three are undefined (no depth).
  void Add(double l1_inv_value, double sc_inv_value, double l1_rel_value) {
    if (!std::isfinite(l1_inv_value) && !std::isfinite(sc_inv_value) &&
        !std::isfinite(l1_rel_value))
      return;
    l1_inv.push_back(l1_inv_value);
    sc_inv.push_back(sc_inv_value);
    l1_rel.push_back(l1_rel_value);
  }
  int Count() const { return static_cast<int>(l1_inv.size()); }
};

struct TrialTotals {
  std::vector<double> rot, trans, time;
  DepthTotals depth, initial_depth;
  // The identity trials (pair name, estimate, ground truth) for the
  // trajectory.
  std::vector<const TrialRecord*> identity;
  int trials = 0, success = 0, above_100 = 0, trusted = 0, trusted_success = 0;
  int recall[3] = {0, 0, 0};
  int bin_count[kNumBins] = {0};
  int bin_success[kNumBins] = {0};
};

void AddTrial(const TrialRecord& r, double success_threshold_pct,
              TrialTotals* a) {
  a->time.push_back(r.time_ms);
  if (r.trial == kIdentityTrial) {
    a->identity.push_back(&r);
    a->rot.push_back(r.rotation_error_deg);
    a->trans.push_back(r.translation_error_deg);
    a->depth.Add(r.depth_l1_inv, r.depth_sc_inv, r.depth_l1_rel);
    a->initial_depth.Add(r.initial_depth_l1_inv, r.initial_depth_sc_inv,
                         r.initial_depth_l1_rel);
    return;
  }
  ++a->trials;
  // NaN and inf compare false: never a success.
  const bool success = r.final_error_pct < success_threshold_pct;
  a->success += success;
  const bool trusted = r.termination != "failure" &&
                       r.termination != "exception" &&
                       r.termination != "non_finite_pose";
  a->trusted += trusted;
  a->trusted_success += trusted && success;
  for (int k = 0; k < 3; ++k) a->recall[k] += r.final_error_pct < kRecallPct[k];
  const int b = InitialErrorBin(r.initial_error_pct);
  ++a->bin_count[b];
  a->bin_success[b] += success;
  if (!(r.initial_error_pct <= 100.0)) ++a->above_100;
}

// The relative pose error (delta = 1 frame) of the trajectory chained from the
// identity trials, when their pairs form one chain of frames and each has its
// ground truth; leaves `out` without a trajectory otherwise.
void AddTrajectoryError(const std::vector<const TrialRecord*>& identity,
                        MethodFileSummary* out) {
  std::vector<std::string> names;
  for (const TrialRecord* r : identity) {
    if (!r->gt_cam1_from_cam0) return;
    names.push_back(r->pair);
  }
  const auto order = SequenceChainOrder(names, nullptr);
  if (!order) return;
  std::vector<Rigid3d> estimated, ground_truth;
  for (size_t i : *order) {
    estimated.push_back(identity[i]->cam1_from_cam0);
    ground_truth.push_back(*identity[i]->gt_cam1_from_cam0);
  }
  // The relative error does not depend on where the chains start.
  out->trajectory_frames = static_cast<int>(order->size()) + 1;
  out->trajectory_rpe = ComputeRelativePoseError(
      ChainPairMotions(Rigid3d::Identity(), ground_truth),
      ChainPairMotions(Rigid3d::Identity(), estimated), 1);
}

MethodFileSummary SummaryOf(const TrialTotals& a, bool with_trajectory) {
  MethodFileSummary out;
  out.rotation_error_deg = ComputeMeanMedian(a.rot);
  out.translation_error_deg = ComputeMeanMedian(a.trans);
  out.num_pairs = static_cast<int>(a.rot.size());
  out.num_trials = a.trials;
  out.success_ratio = Ratio(a.success, a.trials);
  out.recall_1 = Ratio(a.recall[0], a.trials);
  out.recall_2 = Ratio(a.recall[1], a.trials);
  out.recall_5 = Ratio(a.recall[2], a.trials);
  out.num_trusted = a.trusted;
  out.verdict_precision = Ratio(a.trusted_success, a.trusted);
  out.verdict_recall = Ratio(a.trusted_success, a.success);
  out.bins = EmptyErrorBins();
  for (int b = 0; b < kNumBins; ++b) {
    out.bins[b].count = a.bin_count[b];
    out.bins[b].success_ratio = Ratio(a.bin_success[b], a.bin_count[b]);
  }
  out.initial_above_100 = a.above_100;
  out.depth_pairs = a.depth.Count();
  out.depth_l1_inv = ComputeMeanMedian(a.depth.l1_inv).mean;
  out.depth_sc_inv = ComputeMeanMedian(a.depth.sc_inv).mean;
  out.depth_l1_rel = ComputeMeanMedian(a.depth.l1_rel).mean;
  out.initial_depth_pairs = a.initial_depth.Count();
  out.initial_depth_l1_inv = ComputeMeanMedian(a.initial_depth.l1_inv).mean;
  out.initial_depth_sc_inv = ComputeMeanMedian(a.initial_depth.sc_inv).mean;
  out.initial_depth_l1_rel = ComputeMeanMedian(a.initial_depth.l1_rel).mean;
  out.time_ms = ComputeMeanMedian(a.time);
  if (with_trajectory) AddTrajectoryError(a.identity, &out);
  return out;
}

}  // namespace

int InitialErrorBin(double e) {
  // NaN (no valid pixel), +inf (a point behind v1) and > 100 go to the last
  // bin.
  if (std::isnan(e)) return kNumBins - 1;
  for (int b = 0; b < kNumBins - 1; ++b) {
    if (e < kBinEdges[b + 1]) return b;
  }
  return kNumBins - 1;
}

std::vector<ErrorBin> EmptyErrorBins() {
  std::vector<ErrorBin> bins(kNumBins);
  for (int b = 0; b < kNumBins; ++b) {
    bins[b].lo = kBinEdges[b];
    bins[b].hi = kBinEdges[b + 1];
    bins[b].count = 0;
    bins[b].success_ratio = kNaN;
  }
  return bins;
}

MeanMedian ComputeMeanMedian(std::vector<double> values) {
  MeanMedian mm{kNaN, kNaN};
  if (values.empty()) return mm;
  double sum = 0.0;
  for (double v : values) sum += v;
  mm.mean = sum / values.size();
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  mm.median =
      n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  return mm;
}

EvaluationSummary Summarize(const std::vector<TrialRecord>& records,
                            const std::vector<std::string>& methods,
                            double success_threshold_pct) {
  EvaluationSummary s;
  s.methods = methods;
  std::set<std::string> known(methods.begin(), methods.end());
  std::set<std::string> extra, files;
  for (const auto& r : records) {
    if (!known.count(r.method)) extra.insert(r.method);
    files.insert(r.file);
  }
  s.methods.insert(s.methods.end(), extra.begin(), extra.end());
  s.files.assign(files.begin(), files.end());

  std::map<std::string, std::map<std::string, TrialTotals>> totals;
  std::map<std::string, TrialTotals> pooled;
  for (const auto& r : records) {
    AddTrial(r, success_threshold_pct, &totals[r.method][r.file]);
    AddTrial(r, success_threshold_pct, &pooled[r.method]);
  }
  for (const auto& m : s.methods) {
    const auto mit = totals.find(m);
    if (mit == totals.end()) continue;
    for (const auto& f : s.files) {
      if (!mit->second.count(f)) continue;
      s.summaries[m][f] = SummaryOf(mit->second.at(f), true);
    }
    s.pooled[m] = SummaryOf(pooled.at(m), false);
  }
  return s;
}

}  // namespace regnet
