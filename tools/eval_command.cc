// `regnet eval` and `regnet eval-merge`: the command-line face of
// core/eval/evaluation.h (docs/PROTOCOL.md). Opens the data files with
// loaders/io, runs the evaluation, and draws the charts with viz/.
#include "tools/eval_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "core/util/check.h"
#include "core/util/file_util.h"
#include "core/util/string_util.h"
#include "loaders/io/dataset.h"
#include "tools/command_util.h"
#include "tools/commands.h"
#include "viz/chart.h"
#include "viz/display.h"

namespace regnet {
namespace fs = std::filesystem;

namespace {

// The summary of one method on one file, or null.
const MethodFileSummary* Find(const EvaluationSummary& s, const std::string& m,
                              const std::string& file) {
  const auto mit = s.summaries.find(m);
  if (mit == s.summaries.end()) return nullptr;
  const auto fit = mit->second.find(file);
  return fit == mit->second.end() ? nullptr : &fit->second;
}

void PrintBrief(const EvaluationReport& report) {
  const EvaluationSummary& s = report.summary;
  for (const auto& file : s.files) {
    std::printf("%s\n  %-16s %9s %9s %9s %9s %8s %8s\n", file.c_str(), "method",
                "rot mean", "rot med", "tra mean", "tra med", "success",
                "trials");
    for (const auto& m : s.methods) {
      const MethodFileSummary* e = Find(s, m, file);
      if (!e) continue;
      std::printf("  %-16s %9.3f %9.3f %9.3f %9.3f %8.3f %8d\n", m.c_str(),
                  e->rotation_error_deg.mean, e->rotation_error_deg.median,
                  e->translation_error_deg.mean,
                  e->translation_error_deg.median, e->success_ratio,
                  e->num_trials);
    }
  }
}

void ChartsOrNote(const EvaluationReport& report, const std::string& out,
                  bool charts, const FigureOutputOptions& output) {
  if (!charts) return;
  std::string why;
  if (!WriteEvaluationCharts(report, out, &why, output)) {
    std::fprintf(stderr, "charts skipped: %s (CSV files are written)\n",
                 why.c_str());
  }
}

// The cumulative distribution of `values` (sorted; +inf ends the curve).
LineSeries CdfSeries(const std::string& name, std::vector<double> values,
                     bool dashed) {
  std::sort(values.begin(), values.end());
  LineSeries series;
  series.name = name;
  series.dashed = dashed;
  series.x.push_back(0.0);
  series.y.push_back(0.0);
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) break;
    series.x.push_back(values[i]);
    series.y.push_back(static_cast<double>(i + 1) / values.size());
  }
  return series;
}

// Cumulative distribution of the final errors of every method on `file`, the
// initial errors as reference. Empty series when no method has trials there.
LineChartSpec CdfChart(const EvaluationReport& report,
                       const std::string& file) {
  LineChartSpec cdf;
  cdf.title = file + ": cumulative distribution of reprojection errors";
  cdf.x_label = "reprojection error (% of the image width)";
  cdf.y_label = "fraction of trials";
  cdf.x_min = 0.0;
  cdf.x_max = 30.0;
  cdf.y_min = 0.0;
  cdf.y_max = 1.0;
  // The starts are the same for every method: the initial errors come from
  // the first method with trials.
  std::vector<double> initial;
  for (const auto& m : report.summary.methods) {
    std::vector<double> final_errors, initial_errors;
    for (const auto& r : report.records) {
      if (r.file != file || r.method != m || r.trial == kIdentityTrial)
        continue;
      final_errors.push_back(r.final_error_pct);
      initial_errors.push_back(r.initial_error_pct);
    }
    if (final_errors.empty()) continue;
    if (initial.empty()) initial = initial_errors;
    cdf.series.push_back(CdfSeries(m, final_errors, false));
  }
  if (!cdf.series.empty())
    cdf.series.push_back(CdfSeries("initial", initial, true));
  return cdf;
}

// Success ratio per initial-error bin on `file`, one series per method.
LineChartSpec SuccessByBinChart(const EvaluationSummary& s,
                                const std::string& file) {
  LineChartSpec bins;
  bins.title = file + ": success ratio per initial reprojection error";
  bins.x_label =
      "initial reprojection error bin (% of width; last = [30, 100])";
  bins.y_label = "success ratio (final < 5 %)";
  bins.x_min = 0.0;
  bins.x_max = 35.0;
  bins.y_min = 0.0;
  bins.y_max = 1.0;
  for (const auto& m : s.methods) {
    const MethodFileSummary* e = Find(s, m, file);
    if (!e) continue;
    LineSeries series;
    series.name = m;
    series.markers = true;
    for (const auto& b : e->bins) {
      if (b.count == 0) continue;
      // The bin's centre; the last bin is drawn at 32.5.
      series.x.push_back(b.lo + 2.5);
      series.y.push_back(b.success_ratio);
    }
    if (!series.x.empty()) bins.series.push_back(std::move(series));
  }
  return bins;
}

// The options RunEvaluation gets: options.evaluation with the parsed lists,
// mode, preset, size, shard and glob.
EvaluationOptions EvaluationOptionsFor(const EvalCommandOptions& options) {
  EvaluationOptions e = options.evaluation;
  e.methods = SplitList(options.methods);
  e.mode = ParseDepthMode(options.mode);
  e.preset = ParseDistortionPreset(options.preset);
  if (!options.size.empty()) ParseSize(options.size, &e.width, &e.height);
  const Shard shard = ParseShard(options.shard);
  e.shard_index = shard.index;
  e.shard_count = shard.count;
  e.pair_glob = options.pairs;
  return e;
}

// One evaluation input per data file; `datasets` keeps them open.
std::vector<EvaluationInput> OpenInputs(
    const EvalCommandOptions& options,
    std::vector<std::shared_ptr<PairDataset>>* datasets) {
  std::vector<EvaluationInput> inputs;
  for (const auto& path : SplitList(options.data)) {
    std::shared_ptr<PairDataset> ds(
        OpenDataset(path, options.dataset).release());
    datasets->push_back(ds);
    EvaluationInput in;
    in.path = path;
    in.label = DataFileLabel(path);
    in.hash = IsFile(path) ? HashFile(path) : "directory";
    in.pair_names = ds->PairNames();
    in.read_pair = [ds](size_t i) { return ds->ReadPair(i); };
    inputs.push_back(std::move(in));
  }
  return inputs;
}

}  // namespace

bool WriteEvaluationCharts(const EvaluationReport& report,
                           const std::string& out_dir, std::string* why,
                           const FigureOutputOptions& output) {
  if (!HasDisplay()) {
    if (why) *why = NoDisplayReason();
    return false;
  }
  for (const auto& file : report.summary.files) {
    const std::string name = EvaluationFileName(file) + ".png";
    const LineChartSpec cdf = CdfChart(report, file);
    if (cdf.series.empty()) continue;
    WriteLineChart(cdf, output, (fs::path(out_dir) / ("cdf_" + name)).string());
    const LineChartSpec bins = SuccessByBinChart(report.summary, file);
    if (!bins.series.empty()) {
      WriteLineChart(bins, output,
                     (fs::path(out_dir) / ("success_by_bin_" + name)).string());
    }
  }
  return true;
}

void EvalCommandOptions::Check() const {
  REGNET_CHECK(!SplitList(data).empty()) << "--data names no file";
  REGNET_CHECK(!SplitList(methods).empty()) << "--methods names no method";
  REGNET_CHECK(mode == "rgbd" || mode == "mono")
      << "--mode must be rgbd or mono, got '" << mode << "'";
  REGNET_CHECK(preset == "paper" || preset == "wide")
      << "--preset must be paper or wide, got '" << preset << "'";
  REGNET_CHECK(!out.empty()) << "--out is required";
  const EvaluationOptions& e = evaluation;
  REGNET_CHECK(e.num_trials >= 0)
      << "--trials must be >= 0, got " << e.num_trials;
  REGNET_CHECK(e.iterations_per_level >= 0)
      << "--iters must be >= 0, got " << e.iterations_per_level;
  REGNET_CHECK(e.conventional_max_points >= 0)
      << "--max-points must be >= 0, got " << e.conventional_max_points;
  REGNET_CHECK(e.num_jobs >= 1) << "--jobs must be >= 1, got " << e.num_jobs;
  REGNET_CHECK(e.threads_per_method >= 1)
      << "--threads must be >= 1, got " << e.threads_per_method;
  EvaluationOptionsFor(*this).Check();
  CheckDatasetOptions(dataset);
}

EvaluationReport EvalCommand(const EvalCommandOptions& options) {
  options.Check();
  std::vector<std::shared_ptr<PairDataset>> datasets;
  const std::vector<EvaluationInput> inputs = OpenInputs(options, &datasets);
  const EvaluationReport report =
      RunEvaluation(EvaluationOptionsFor(options), inputs, options.out);
  ChartsOrNote(report, options.out, !options.no_charts, options.output);
  std::printf(
      "evaluated %d pairs, %d already in %s; %zu trials in the report\n",
      report.pairs_evaluated, report.pairs_skipped, options.out.c_str(),
      report.records.size());
  PrintBrief(report);
  std::printf("summary: %s\n",
              (fs::path(options.out) / "summary.md").string().c_str());
  return report;
}

void EvalMergeCommandOptions::Check() const {
  REGNET_CHECK(!dirs.empty()) << "eval-merge needs at least one directory";
  REGNET_CHECK(!out.empty()) << "--out is required";
}

EvaluationReport EvalMergeCommand(const EvalMergeCommandOptions& options) {
  options.Check();
  const EvaluationReport report = MergeEvaluations(options.dirs, options.out);
  ChartsOrNote(report, options.out, !options.no_charts, options.output);
  std::printf("merged %zu directories: %zu trials\n", options.dirs.size(),
              report.records.size());
  PrintBrief(report);
  std::printf("summary: %s\n",
              (fs::path(options.out) / "summary.md").string().c_str());
  return report;
}

int RunEvalWithFactory(int argc, char** argv, const MethodFactory& factory) {
  CLI::App app(
      "Evaluate registration methods (docs/PROTOCOL.md): DeMoN motion errors "
      "from the identity start and the convergence study from N distorted "
      "starts per pair, every method on the same trials. Writes report.json, "
      "summary.json, summary.md, trials.csv, cdf.csv, success_by_bin.csv and "
      "the charts (PNG, PDF or SVG: --format; without DISPLAY on a private "
      "Xvfb) into --out; per-pair results go to "
      "OUT/pairs/<file>/<pair>.json, so an interrupted run resumes and "
      "--shard k/n outputs combine with `regnet eval-merge`.",
      "regnet eval");
  EvalCommandOptions options;
  EvaluationOptions& e = options.evaluation;
  e.method_factory = factory;
  app.add_option("--data", options.data,
                 "data files, comma separated (A.h5[,B.h5])")
      ->required();
  app.add_option("--methods", options.methods,
                 "methods, comma separated (conventional, learned-feature, "
                 "regnet, regnet-nj, opencv-rgbd, open3d, sift, sift-pnp)")
      ->required();
  app.add_option("--mode", options.mode, "rgbd (D0 given) or mono")
      ->capture_default_str();
  app.add_option("--trials", e.num_trials,
                 "distorted starts per pair (plus the identity start)")
      ->capture_default_str();
  app.add_option(
         "--preset", options.preset,
         "distortion: paper (10 deg, 0.1 mean depth) or wide (20 deg, 0.25)")
      ->capture_default_str();
  app.add_option("--iters", e.iterations_per_level,
                 "LM iterations per pyramid level")
      ->capture_default_str();
  app.add_option("--max-points", e.conventional_max_points,
                 "conventional: at most about N points per pyramid level (the "
                 "pixel of largest gradient of each block); 0 = every pixel "
                 "with depth, else at least 32")
      ->capture_default_str();
  app.add_option("--seed", e.seed, "seed of the distortions")
      ->capture_default_str();
  app.add_option("--out", options.out,
                 "output directory (created; resumed if present)")
      ->required();
  app.add_option("--model", e.model_path, "model file for the learned methods");
  app.add_option("--size", options.size,
                 "working size WxH handed to the methods");
  app.add_option("--jobs", e.num_jobs, "pairs evaluated in parallel")
      ->capture_default_str();
  app.add_option("--threads", e.threads_per_method,
                 "threads per method instance")
      ->capture_default_str();
  app.add_option("--shard", options.shard, "evaluate share k of n of the pairs")
      ->capture_default_str();
  app.add_option("--pairs", options.pairs,
                 "only pairs whose name matches this glob");
  AddDatasetOptions(app, &options.dataset);
  app.add_flag("--quiet", e.quiet, "no progress bar");
  app.add_flag("--no-charts", options.no_charts, "skip the charts");
  FigureOutputFlags figure_flags;
  AddFigureOutputOptions(app, &figure_flags);
  return RunCommand(app, argc, argv, [&]() {
    options.output = figure_flags.Parse();
    EvalCommand(options);
    return 0;
  });
}

int RunEval(int argc, char** argv) {
  return RunEvalWithFactory(argc, argv, MethodFactory());
}

int RunEvalMerge(int argc, char** argv) {
  CLI::App app(
      "Merge `regnet eval` output directories (e.g. of --shard k/n runs) into "
      "one report. The runs must share their configuration; the summary "
      "equals that of one run over all the pairs.",
      "regnet eval-merge");
  EvalMergeCommandOptions options;
  app.add_option("dirs", options.dirs, "evaluation output directories")
      ->required();
  app.add_option("--out", options.out, "output directory")->required();
  app.add_flag("--no-charts", options.no_charts, "skip the charts");
  FigureOutputFlags figure_flags;
  AddFigureOutputOptions(app, &figure_flags);
  return RunCommand(app, argc, argv, [&]() {
    options.output = figure_flags.Parse();
    EvalMergeCommand(options);
    return 0;
  });
}

}  // namespace regnet
