// `regnet eval` and `regnet eval-merge`: the command-line face of
// core/evaluation.h (docs/PROTOCOL.md). Opens the data files with loaders/,
// runs the evaluation, and draws the charts with viz/.
#include "tools/eval_command.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <vector>

#include "core/util/check.h"
#include "loaders/io/dataset.h"
#include "tools/command_util.h"
#include "tools/commands.h"
#include "viz/chart.h"
#include "viz/display.h"

namespace regnet {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

std::string FileNameSafe(const std::string& label) {
  return EvaluationFileName(label);
}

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
                  bool charts) {
  if (!charts) return;
  std::string why;
  if (!WriteEvaluationCharts(report, out, &why)) {
    std::fprintf(stderr, "charts skipped: %s (CSV files are written)\n",
                 why.c_str());
  }
}

}  // namespace

bool WriteEvaluationCharts(const EvaluationReport& report,
                           const std::string& out_dir, std::string* why) {
  if (!HasDisplay()) {
    if (why) *why = "no X display (run under xvfb-run for PNG charts)";
    return false;
  }
  const EvaluationSummary& s = report.summary;
  for (const auto& file : s.files) {
    // Cumulative distribution of the final errors, initial errors as reference.
    LineChartSpec cdf;
    cdf.title = file + ": cumulative distribution of reprojection errors";
    cdf.x_label = "reprojection error (% of the image width)";
    cdf.y_label = "fraction of trials";
    cdf.x_min = 0.0;
    cdf.x_max = 30.0;
    cdf.y_min = 0.0;
    cdf.y_max = 1.0;
    auto curve = [&](const std::string& name, const std::vector<double>& values,
                     bool dashed) {
      std::vector<double> v = values;
      std::sort(v.begin(), v.end());
      LineSeries series;
      series.name = name;
      series.dashed = dashed;
      series.x.push_back(0.0);
      series.y.push_back(0.0);
      for (size_t i = 0; i < v.size(); ++i) {
        if (!std::isfinite(v[i])) break;
        series.x.push_back(v[i]);
        series.y.push_back(static_cast<double>(i + 1) / v.size());
      }
      cdf.series.push_back(std::move(series));
    };
    // The starts are the same for every method: the initial errors come from
    // the first method with trials.
    std::vector<double> initial;
    for (const auto& m : s.methods) {
      std::vector<double> final_errors, initial_errors;
      for (const auto& r : report.records) {
        if (r.file != file || r.method != m || r.trial == kIdentityTrial)
          continue;
        final_errors.push_back(r.final_error_pct);
        initial_errors.push_back(r.initial_error_pct);
      }
      if (final_errors.empty()) continue;
      if (initial.empty()) initial = initial_errors;
      curve(m, final_errors, false);
    }
    if (cdf.series.empty()) continue;
    curve("initial", initial, true);
    RenderLineChart(
        cdf,
        (fs::path(out_dir) / ("cdf_" + FileNameSafe(file) + ".png")).string());

    // Success ratio per initial-error bin, one series per method.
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
        series.x.push_back(b.lo +
                           2.5);  // bin centre; the last bin drawn at 32.5
        series.y.push_back(b.success_ratio);
      }
      if (!series.x.empty()) bins.series.push_back(std::move(series));
    }
    if (!bins.series.empty()) {
      RenderLineChart(bins, (fs::path(out_dir) /
                             ("success_by_bin_" + FileNameSafe(file) + ".png"))
                                .string());
    }
  }
  return true;
}

int RunEvalWithFactory(int argc, char** argv, const MethodFactory& factory) {
  CLI::App app(
      "Evaluate registration methods (docs/PROTOCOL.md): DeMoN "
      "motion "
      "errors from the identity start and the convergence study from N "
      "distorted "
      "starts per pair, every method on the same trials. Writes report.json, "
      "summary.json, summary.md, trials.csv, cdf.csv, success_by_bin.csv and "
      "PNG "
      "charts (with an X display) into --out; per-pair results go to "
      "OUT/pairs/<file>/<pair>.json, so an interrupted run resumes and --shard "
      "k/n "
      "outputs combine with `regnet eval-merge`.",
      "regnet eval");
  std::string data, methods, mode = "rgbd", preset = "paper", out, model, size,
                             shard = "1/1", pairs;
  EvaluationOptions options;
  bool no_charts = false;
  app.add_option("--data", data, "data files, comma separated (A.h5[,B.h5])")
      ->required();
  app.add_option("--methods", methods,
                 "methods, comma separated (conventional, learned-feature, "
                 "regnet, regnet-nj, opencv-rgbd, open3d, sift, sift-pnp)")
      ->required();
  app.add_option("--mode", mode, "rgbd (D0 given) or mono")
      ->capture_default_str();
  app.add_option("--trials", options.num_trials,
                 "distorted starts per pair (plus the identity start)")
      ->capture_default_str();
  app.add_option(
         "--preset", preset,
         "distortion: paper (10 deg, 0.1 mean depth) or wide (20 deg, 0.25)")
      ->capture_default_str();
  app.add_option("--iters", options.iterations_per_level,
                 "LM iterations per pyramid level")
      ->capture_default_str();
  app.add_option("--max-points", options.conventional_max_points,
                 "conventional: at most about N points per pyramid level (the "
                 "pixel of largest gradient of each block); 0 = every pixel "
                 "with depth, else at least 32")
      ->capture_default_str();
  app.add_option("--seed", options.seed, "seed of the distortions")
      ->capture_default_str();
  app.add_option("--out", out, "output directory (created; resumed if present)")
      ->required();
  app.add_option("--model", model, "model file for the learned methods");
  app.add_option("--size", size, "working size WxH handed to the methods");
  app.add_option("--jobs", options.num_jobs, "pairs evaluated in parallel")
      ->capture_default_str();
  app.add_option("--threads", options.threads_per_method,
                 "threads per method instance")
      ->capture_default_str();
  app.add_option("--shard", shard, "evaluate share k of n of the pairs")
      ->capture_default_str();
  app.add_option("--pairs", pairs, "only pairs whose name matches this glob");
  app.add_flag("--quiet", options.quiet, "no progress bar");
  app.add_flag("--no-charts", no_charts, "skip the PNG charts");
  return RunCommand(app, argc, argv, [&]() {
    options.methods = SplitList(methods);
    options.mode = ParseDepthMode(mode);
    options.preset = ParseDistortionPreset(preset);
    options.model_path = model;
    if (!size.empty()) ParseSize(size, &options.width, &options.height);
    const Shard s = ParseShard(shard);
    options.shard_index = s.index;
    options.shard_count = s.count;
    options.pair_glob = pairs;
    options.method_factory = factory;
    options.Check();

    std::vector<std::shared_ptr<PairDataset>> datasets;
    std::vector<EvaluationInput> inputs;
    const std::vector<std::string> paths = SplitList(data);
    REGNET_CHECK(!paths.empty()) << "--data names no file";
    for (const auto& path : paths) {
      std::shared_ptr<PairDataset> ds(OpenDataset(path).release());
      datasets.push_back(ds);
      EvaluationInput in;
      in.path = path;
      in.label = DataFileLabel(path);
      in.hash = fs::is_regular_file(path) ? HashFile(path) : "directory";
      in.pair_names = ds->PairNames();
      in.read_pair = [ds](size_t i) { return ds->ReadPair(i); };
      inputs.push_back(std::move(in));
    }
    const EvaluationReport report = RunEvaluation(options, inputs, out);
    ChartsOrNote(report, out, !no_charts);
    std::printf(
        "evaluated %d pairs, %d already in %s; %zu trials in the report\n",
        report.pairs_evaluated, report.pairs_skipped, out.c_str(),
        report.records.size());
    PrintBrief(report);
    std::printf("summary: %s\n",
                (fs::path(out) / "summary.md").string().c_str());
    return 0;
  });
}

int RunEval(int argc, char** argv) {
  return RunEvalWithFactory(argc, argv, MethodFactory());
}

int RunEvalMerge(int argc, char** argv) {
  CLI::App app(
      "Merge `regnet eval` output directories (e.g. of --shard k/n runs) into "
      "one "
      "report. The runs must share their configuration; the summary equals "
      "that of "
      "one run over all the pairs.",
      "regnet eval-merge");
  std::vector<std::string> dirs;
  std::string out;
  bool no_charts = false;
  app.add_option("dirs", dirs, "evaluation output directories")->required();
  app.add_option("--out", out, "output directory")->required();
  app.add_flag("--no-charts", no_charts, "skip the PNG charts");
  return RunCommand(app, argc, argv, [&]() {
    const EvaluationReport report = MergeEvaluations(dirs, out);
    ChartsOrNote(report, out, !no_charts);
    std::printf("merged %zu directories: %zu trials\n", dirs.size(),
                report.records.size());
    PrintBrief(report);
    std::printf("summary: %s\n",
                (fs::path(out) / "summary.md").string().c_str());
    return 0;
  });
}

}  // namespace regnet
