#pragma once

// The evaluation of docs/PROTOCOL.md: DeMoN's motion (and depth) errors from
// the identity start and RegNet's convergence study (N distorted starts per
// pair), every method on exactly the same trials; per-pair results stored so
// runs resume, shard and merge; per-method, per-file summaries, JSON / Markdown
// / CSV reports. Torch-free: methods come through RegistrationMethod and a
// factory.

#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry/image_pair.h"
#include "core/geometry/pose_distortion.h"
#include "core/geometry/rigid3.h"
#include "core/methods/registration_method.h"

namespace regnet {

// Distortion presets of docs/PROTOCOL.md section 3.
enum class DistortionPreset {
  kPaper,  // a = 10 deg per axis, b = 0.1 (the paper's training distortion)
  kWide,   // a = 20 deg per axis, b = 0.25
};
const char* DistortionPresetName(DistortionPreset preset);
// "paper" or "wide"; throws regnet::Error otherwise.
DistortionPreset ParseDistortionPreset(const std::string& name);
// "rgbd" / "mono".
const char* DepthModeName(DepthMode mode);
DepthMode ParseDepthMode(const std::string& name);

// Creates a method by name; CreateRegistrationMethod unless a test injects
// another.
using MethodFactory = std::function<std::unique_ptr<RegistrationMethod>(
    const std::string& name, const MethodOptions& options)>;

struct EvaluationOptions {
  // Method names (docs/PROTOCOL.md section 4), in report order; at least one,
  // unique.
  std::vector<std::string> methods;
  // rgbd: D0 is given to the methods and used for the reprojection error; mono:
  // the final error uses the depth the method returns (D0 when it returns
  // none).
  DepthMode mode = DepthMode::kRgbd;
  // Distorted starts per pair (docs/PROTOCOL.md: 100). 0 runs the identity
  // start only.
  int num_trials = 100;
  DistortionPreset preset = DistortionPreset::kPaper;
  // LM iterations per pyramid level (the fixed budget of every trial).
  int iterations_per_level = 5;
  // conventional's point budget per pyramid level
  // (MethodOptions::conventional_max_points); 0 = every pixel with depth.
  int conventional_max_points = MethodOptions().conventional_max_points;
  // Seed of the distortions; start k of pair P depends on (seed, P's name, k)
  // only.
  uint64_t seed = 0;
  // Success: final reprojection error strictly below this, in % of the width.
  double success_threshold_pct = 5.0;
  // Working resolution handed to the methods (0 x 0 = the stored resolution).
  int width = 0;
  int height = 0;
  // Model file for the learned methods ("" when none is used).
  std::string model_path;
  // Pairs evaluated at once, each thread with its own method instances.
  int num_jobs = 1;
  // Only pairs whose name matches this shell glob (fnmatch); "" = all.
  std::string pair_glob;
  // This run evaluates item i of the selected (file, pair) list when
  // i % shard_count == shard_index - 1 (1-based k of --shard k/n).
  int shard_index = 1;
  int shard_count = 1;
  // No progress bar.
  bool quiet = false;
  // Empty = CreateRegistrationMethod. Tests inject their own methods here.
  MethodFactory method_factory;

  // Threads each method instance may use (MethodOptions::num_threads).
  int threads_per_method = 1;

  void Check() const;
  // The preset's bounds with this run's seed (core/pose_distortion.h).
  DistortionOptions Distortion() const;
  // What a method is created with.
  MethodOptions MethodOptionsForRun() const;
};

// Index of the identity start in TrialRecord::trial.
constexpr int kIdentityTrial = -1;

// One run of one method from one start on one pair.
struct TrialRecord {
  std::string method;
  // Label of the data file (its file name without extension) and the pair's
  // name.
  std::string file;
  std::string pair;
  // kIdentityTrial ("identity" in the reports) or the distorted start 0..N-1.
  int trial = kIdentityTrial;
  // Reprojection errors in % of the image width (docs/PROTOCOL.md section 3);
  // +inf when the pose is not finite or no pixel is valid (stored as null in
  // JSON).
  double initial_error_pct = 0.0;
  double final_error_pct = 0.0;
  // DeMoN motion errors of the final pose (docs/PROTOCOL.md section 1).
  double rotation_error_deg = 0.0;
  double translation_error_deg = 0.0;
  // Wall time of Register(), ms.
  double time_ms = 0.0;
  // TerminationTypeName of the method's summary, or "exception" when it threw.
  std::string termination;
  // DeMoN depth errors of the depth the method returned (identity start only;
  // NaN when the method returned no depth).
  double depth_l1_inv = std::numeric_limits<double>::quiet_NaN();
  double depth_sc_inv = std::numeric_limits<double>::quiet_NaN();
  double depth_l1_rel = std::numeric_limits<double>::quiet_NaN();
  // The final pose (cam1_from_cam0), so a trial can be replayed or drawn.
  Rigid3d cam1_from_cam0;
};

// The starting pose of distorted trial `trial` (0-based) of a pair:
// DistortedPose (core/pose_distortion.h) of the ground truth with mean(D0) of
// v0, the preset and the seed: it depends on (seed, pair.name, trial) only,
// never on the pair's position, the shard, the thread or the method.
Rigid3d TrialStart(const ImagePair& pair, const EvaluationOptions& options,
                   int trial);

// Runs every method from the identity start and from the N distorted starts on
// one pair. `methods` are in options.methods order. Records are ordered by
// method, then trial (identity first). In mono mode the methods get the pair
// without depth (both views); the reprojection error then uses the depth a
// method returns (D0 when it returns none). Initial errors always use D0. A
// method that throws or returns a non-finite pose is recorded with the start
// pose and termination "exception" / "non_finite_pose".
std::vector<TrialRecord> EvaluatePair(
    const ImagePair& pair, const std::string& file_label,
    const EvaluationOptions& options,
    const std::vector<RegistrationMethod*>& methods);

// Bins of the initial reprojection error (docs/PROTOCOL.md section 3): [0,5),
// [5,10),
// ..., [25,30), [30,100]. Initial errors above 100 % (and +inf) are counted in
// the last bin and also in MethodFileSummary::initial_above_100.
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
  // Distorted trials whose initial error exceeds 100 % (inside the last bin).
  int initial_above_100 = 0;
  // Mean DeMoN depth errors over the identity trials that returned depth; NaN
  // when none did (then depth_pairs = 0).
  int depth_pairs = 0;
  double depth_l1_inv = 0.0;
  double depth_sc_inv = 0.0;
  double depth_l1_rel = 0.0;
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
};

// Aggregates trial records into per-method, per-file summaries. `methods` fixes
// the order (methods absent from it are appended in sorted order).
EvaluationSummary Summarize(const std::vector<TrialRecord>& records,
                            const std::vector<std::string>& methods,
                            double success_threshold_pct = 5.0);

// One data file as the evaluation sees it (tools/ opens it with loaders/).
struct EvaluationInput {
  // The path as given, and its label in the reports (unique per run).
  std::string path;
  std::string label;
  // Content hash of the file ("fnv1a64:<hex>"), for the report.
  std::string hash;
  // Pair names in dataset order; read_pair(i) reads pair i (thread-safe).
  std::vector<std::string> pair_names;
  std::function<ImagePair(size_t)> read_pair;
};

// Everything a report is built from.
struct EvaluationReport {
  // The run's configuration (what must agree between resumed / sharded runs),
  // and the data files and model that produced the records.
  std::string config_json;
  std::vector<EvaluationInput> files;  // path, label, hash only
  std::string model_path;
  std::string model_hash;
  std::vector<TrialRecord> records;  // sorted by file, pair, method, trial
  EvaluationSummary summary;
  // Pairs evaluated by this call and pairs skipped because they were in the
  // directory already.
  int pairs_evaluated = 0;
  int pairs_skipped = 0;
};

// The label of a data file: its file name without directory and extension.
std::string DataFileLabel(const std::string& path);
// FNV-1a 64 of a file's bytes as "fnv1a64:<16 hex digits>"; throws when
// unreadable.
std::string HashFile(const std::string& path);
// The file name under DIR/pairs/<label>/ of a pair: characters outside
// [A-Za-z0-9._-] become %XX, so "group/0" -> "group%2F0".
std::string EvaluationFileName(const std::string& name);

// Evaluates every selected pair of `inputs` that is not in out_dir/pairs yet
// (resume), writes each pair's records to out_dir/pairs/<label>/<pair>.json
// atomically, then rebuilds the report from all pair files in out_dir (which
// must share this run's configuration) with WriteEvaluationReport.
EvaluationReport RunEvaluation(const EvaluationOptions& options,
                               const std::vector<EvaluationInput>& inputs,
                               const std::string& out_dir);

// Copies the pair files of several evaluation directories into out_dir and
// rebuilds the report; the configurations must agree and a pair present twice
// must hold the same trials. The summary equals that of one run over all the
// pairs.
EvaluationReport MergeEvaluations(const std::vector<std::string>& dirs,
                                  const std::string& out_dir);

// Reads all pair files of out_dir/pairs into a report (sorted, summarised).
EvaluationReport LoadEvaluation(const std::string& out_dir);

// Writes report.json, summary.json, summary.md, trials.csv, cdf.csv and
// success_by_bin.csv into out_dir (each atomically).
void WriteEvaluationReport(const EvaluationReport& report,
                           const std::string& out_dir);

// The summary.json text of a report (also what tests compare).
std::string SummaryJson(const EvaluationReport& report);

}  // namespace regnet
