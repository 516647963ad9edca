// `regnet eval` and `regnet eval-merge`: the command-line face of
// core/eval/evaluation.h (docs/PROTOCOL.md). Opens the data files with
// loaders/io, runs the evaluation, and draws the charts with viz/.
#include "tools/eval_command.h"

#include <fnmatch.h>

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
#include "tools/pair_figure.h"
#include "viz/chart.h"
#include "viz/display.h"
#include "viz/figure.h"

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
    for (const auto& m : s.methods) {
      const MethodFileSummary* e = Find(s, m, file);
      if (!e || e->trajectory_frames == 0) continue;
      std::printf(
          "  %-16s trajectory of %d frames: RPE %.4f m, %.3f deg (delta 1 "
          "frame)\n",
          m.c_str(), e->trajectory_frames, e->trajectory_rpe.translation_rmse,
          e->trajectory_rpe.rotation_rmse_deg);
    }
  }
}

// Draws the charts unless `charts` is false; false (with a note) when none
// were drawn.
bool ChartsOrNote(const EvaluationReport& report, const std::string& out,
                  bool charts, const FigureOutputOptions& output,
                  std::vector<std::string>* notes) {
  if (!charts) {
    notes->push_back("Charts and figures were not drawn (--no-charts).");
    return false;
  }
  std::string why;
  if (!WriteEvaluationCharts(report, out, &why, output)) {
    std::fprintf(stderr, "charts skipped: %s (CSV files are written)\n",
                 why.c_str());
    notes->push_back("Charts and figures skipped: " + why + ".");
    return false;
  }
  return true;
}

// The chart files WriteEvaluationCharts drew, by data file label.
std::map<std::string, std::vector<ReportImage>> ChartImages(
    const EvaluationReport& report, const std::string& out) {
  std::map<std::string, std::vector<ReportImage>> charts;
  for (const auto& file : report.summary.files) {
    const std::string name = EvaluationFileName(file) + ".png";
    for (const auto& [prefix, caption] :
         {std::pair<std::string, std::string>{
              "cdf_", "cumulative distribution of the final errors"},
          {"success_by_bin_", "success ratio per initial-error bin"}}) {
      const fs::path path = fs::path(out) / (prefix + name);
      if (fs::exists(path))
        charts[file].push_back({file + ": " + caption, path.string()});
    }
  }
  return charts;
}

// Charts, figures and report.html; returns the page's path.
std::string WriteHtmlReport(const EvaluationReport& report,
                            const std::string& out, bool charts,
                            const FigureOutputOptions& output, int report_pairs,
                            const ReportPairReader& read_pair) {
  HtmlReportContent content;
  if (ChartsOrNote(report, out, charts, output, &content.notes)) {
    content.charts = ChartImages(report, out);
    content.figures = WriteReportFigures(report, out, report_pairs, read_pair,
                                         &content.notes);
  }
  return WriteReportHtml(report, content, out);
}

// The identity-start record of `method` on (file, pair), or null.
const TrialRecord* IdentityRecord(const EvaluationReport& report,
                                  const std::string& file,
                                  const std::string& pair,
                                  const std::string& method) {
  for (const auto& r : report.records) {
    if (r.file == file && r.pair == pair && r.method == method &&
        r.trial == kIdentityTrial)
      return &r;
  }
  return nullptr;
}

// The first `n` pair names of `file` in the report (name order).
std::vector<std::string> FirstPairs(const EvaluationReport& report,
                                    const std::string& file, int n) {
  std::vector<std::string> pairs;
  for (const auto& r : report.records) {
    if (static_cast<int>(pairs.size()) >= n) break;
    if (r.file == file && (pairs.empty() || pairs.back() != r.pair))
      pairs.push_back(r.pair);
  }
  return pairs;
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

// True when `dir` holds an evaluation (OUT/pairs or OUT/report.json).
bool IsEvaluationDir(const fs::path& dir) {
  return IsDir(dir / "pairs") || IsFile(dir / "report.json");
}

// Refuses an --out that holds anything but an evaluation, and an evaluation
// unless it is resumed (eval) or --force discards it (eval and eval-merge).
void PrepareOutput(const std::string& out, bool force, bool resume) {
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(out, ec))) return;
  REGNET_CHECK(IsDir(out)) << "--out " << out
                           << ": exists and is not a directory";
  if (fs::is_empty(out, ec) && !ec) return;
  REGNET_CHECK(IsEvaluationDir(out))
      << "--out " << out
      << ": a non-empty directory that holds no evaluation; give a new or "
         "empty directory";
  if (resume && !force) return;
  REGNET_CHECK(force) << "--out " << out
                      << ": already holds an evaluation (pass --force to "
                         "replace it)";
  fs::remove_all(out, ec);
  REGNET_CHECK(!ec) << "--out " << out
                    << ": cannot remove the earlier evaluation: "
                    << ec.message();
}

// An empty selection is an error: a run that evaluates nothing would exit 0
// with an empty report.
void CheckSelection(const EvalCommandOptions& options,
                    const std::vector<EvaluationInput>& inputs) {
  size_t total = 0, matched = 0;
  for (const EvaluationInput& in : inputs) {
    total += in.pair_names.size();
    for (const std::string& name : in.pair_names) {
      matched += options.pairs.empty() ||
                 fnmatch(options.pairs.c_str(), name.c_str(), 0) == 0;
    }
  }
  REGNET_CHECK(matched > 0)
      << (options.pairs.empty() ? std::string("--data")
                                : "--pairs '" + options.pairs + "'")
      << " selects none of the " << total << " pairs of " << options.data;
  const Shard shard = ParseShard(options.shard);
  REGNET_CHECK(matched >= static_cast<size_t>(shard.index))
      << "--shard " << options.shard << " selects no pair: only " << matched
      << " pairs are selected";
}

// The learned methods run at their model's input size: say so when --size
// asks for another.
void NoteModelInputSize(const EvalCommandOptions& options) {
  if (options.size.empty()) return;
  for (const std::string& m : SplitList(options.methods)) {
    if (UsesModelInputSize(m)) {
      std::fprintf(stderr,
                   "note: --size %s does not apply to %s, which registers at "
                   "its model's input size\n",
                   options.size.c_str(), m.c_str());
    }
  }
}

}  // namespace

std::map<std::string, std::vector<ReportImage>> WriteReportFigures(
    const EvaluationReport& report, const std::string& out_dir,
    int pairs_per_file, const ReportPairReader& read_pair,
    std::vector<std::string>* notes) {
  std::map<std::string, std::vector<ReportImage>> figures;
  for (const auto& file : report.summary.files) {
    for (const auto& name : FirstPairs(report, file, pairs_per_file)) {
      ImagePair pair;
      try {
        pair = read_pair(file, name);
      } catch (const std::exception& e) {
        notes->push_back("No figure of pair `" + name + "` of `" + file +
                         "`: " + e.what());
        continue;
      }
      const fs::path dir = fs::path(out_dir) / "figures" /
                           EvaluationFileName(file) / EvaluationFileName(name);
      fs::create_directories(dir);
      for (const auto& method : report.summary.methods) {
        const TrialRecord* r = IdentityRecord(report, file, name, method);
        if (!r) continue;
        const PoseEstimate estimate =
            EstimateOf(pair, method, r->cam1_from_cam0);
        double identity_pct = 0.0;
        const Figure figure = QualitativeFigure(
            pair, estimate, GroundTruth(pair), 1.0, &identity_pct);
        const std::string path =
            (dir / (EvaluationFileName(method) + ".png")).string();
        WriteFigurePng(figure, QualitativeFigureOptions(200), path);
        figures[file].push_back({name + ": " + ErrorText(estimate), path});
      }
    }
  }
  return figures;
}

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
  CheckInRange("--trials", e.num_trials, kTrialsRange);
  CheckInRange("--iters", e.iterations_per_level, kItersRange);
  REGNET_CHECK(e.conventional_max_points >= 0)
      << "--max-points must be >= 0, got " << e.conventional_max_points;
  CheckInRange("--jobs", e.num_jobs, kJobsRange);
  CheckInRange("--threads", e.threads_per_method, kThreadsRange);
  REGNET_CHECK(report_pairs >= 0)
      << "--report-pairs must be >= 0, got " << report_pairs;
  EvaluationOptionsFor(*this).Check();
  CheckDatasetOptions(dataset);
  CheckInputFile(e.model_path, "--model");
}

EvaluationReport EvalCommand(const EvalCommandOptions& options) {
  options.Check();
  PrepareOutput(options.out, options.force, /*resume=*/true);
  std::vector<std::shared_ptr<PairDataset>> datasets;
  const std::vector<EvaluationInput> inputs = OpenInputs(options, &datasets);
  CheckSelection(options, inputs);
  NoteModelInputSize(options);
  const EvaluationReport report =
      RunEvaluation(EvaluationOptionsFor(options), inputs, options.out);
  const std::string html = WriteHtmlReport(
      report, options.out, !options.no_charts, options.output,
      options.report_pairs,
      [&](const std::string& label, const std::string& pair) {
        for (const auto& in : inputs) {
          if (in.label != label) continue;
          const auto& names = in.pair_names;
          const auto it = std::find(names.begin(), names.end(), pair);
          REGNET_CHECK(it != names.end())
              << in.path << " has no pair '" << pair << "'";
          return in.read_pair(it - names.begin());
        }
        REGNET_THROW() << "no data file labelled '" << label << "' in this run";
      });
  std::printf(
      "evaluated %d pairs, %d already in %s; %zu trials in the report\n",
      report.pairs_evaluated, report.pairs_skipped, options.out.c_str(),
      report.records.size());
  PrintBrief(report);
  std::printf("summary: %s\nreport: %s\n",
              (fs::path(options.out) / "summary.md").string().c_str(),
              html.c_str());
  return report;
}

void EvalMergeCommandOptions::Check() const {
  REGNET_CHECK(!dirs.empty()) << "eval-merge needs at least one directory";
  REGNET_CHECK(!out.empty()) << "--out is required";
  REGNET_CHECK(report_pairs >= 0)
      << "--report-pairs must be >= 0, got " << report_pairs;
  for (const std::string& dir : dirs) {
    std::error_code ec;
    REGNET_CHECK(!fs::equivalent(dir, out, ec))
        << "--out " << out << " is one of the directories merged";
  }
}

EvaluationReport EvalMergeCommand(const EvalMergeCommandOptions& options) {
  options.Check();
  PrepareOutput(options.out, options.force, /*resume=*/false);
  const EvaluationReport report = MergeEvaluations(options.dirs, options.out);
  const std::string html =
      WriteHtmlReport(report, options.out, !options.no_charts, options.output,
                      options.report_pairs,
                      [&](const std::string& label, const std::string& pair) {
                        for (const auto& f : report.files) {
                          if (f.label != label) continue;
                          const auto dataset = OpenDataset(f.path);
                          return dataset->ReadPair(dataset->IndexOf(pair));
                        }
                        REGNET_THROW() << "no data file labelled '" << label
                                       << "' in the merged report";
                      });
  std::printf("merged %zu directories: %zu trials\n", options.dirs.size(),
              report.records.size());
  PrintBrief(report);
  std::printf("summary: %s\nreport: %s\n",
              (fs::path(options.out) / "summary.md").string().c_str(),
              html.c_str());
  return report;
}

int RunEvalWithFactory(int argc, char** argv, const MethodFactory& factory) {
  CLI::App app(
      "Evaluate registration methods (docs/PROTOCOL.md): DeMoN motion errors "
      "from the identity start and the convergence study from N distorted "
      "starts per pair, every method on the same trials. Writes report.json, "
      "summary.json, summary.md, trials.csv, cdf.csv, success_by_bin.csv, "
      "the charts (PNG, PDF or SVG: --format; without DISPLAY on a private "
      "Xvfb) and report.html (one self-contained page with the tables, charts "
      "and qualitative figures) into --out; per-pair results go to "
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
  AddIntOption(app, "--trials", &e.num_trials,
               "distorted starts per pair (plus the identity start)",
               kTrialsRange);
  app.add_option(
         "--preset", options.preset,
         "distortion: paper (10 deg, 0.1 mean depth) or wide (20 deg, 0.25)")
      ->capture_default_str();
  AddIntOption(app, "--iters", &e.iterations_per_level,
               "LM iterations per pyramid level", kItersRange);
  app.add_option("--max-points", e.conventional_max_points,
                 "conventional: at most about N points per pyramid level (the "
                 "pixel of largest gradient of each block); 0 = every pixel "
                 "with depth, else at least 32")
      ->capture_default_str();
  AddSeedOption(app, &e.seed, "seed of the distortions");
  app.add_option("--out", options.out,
                 "output directory: created, or resumed when it holds an "
                 "evaluation (--force discards that evaluation instead)")
      ->required();
  app.add_option("--model", e.model_path, "model file for the learned methods");
  AddSizeOption(app, &options.size,
                "working size WxH handed to the methods (the learned ones use "
                "their model's input size)");
  AddIntOption(app, "--jobs", &e.num_jobs, "pairs evaluated in parallel",
               kJobsRange);
  AddIntOption(app, "--threads", &e.threads_per_method,
               "threads per method instance", kThreadsRange);
  app.add_option("--shard", options.shard, "evaluate share k of n of the pairs")
      ->capture_default_str();
  app.add_option("--pairs", options.pairs,
                 "only pairs whose name matches this glob; a glob that "
                 "matches no pair is an error");
  AddDatasetOptions(app, &options.dataset);
  app.add_flag("--quiet", e.quiet, "no progress bar");
  app.add_flag("--no-charts", options.no_charts,
               "skip the PNG charts and the figures of report.html");
  app.add_option("--report-pairs", options.report_pairs,
                 "pairs per data file whose qualitative figure (one per "
                 "method) report.html shows")
      ->capture_default_str();
  AddForceOption(app, &options.force);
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
  app.add_option("--out", options.out,
                 "output directory, new or empty (--force replaces an "
                 "evaluation there)")
      ->required();
  app.add_flag("--no-charts", options.no_charts,
               "skip the PNG charts and the figures of report.html");
  app.add_option("--report-pairs", options.report_pairs,
                 "pairs per data file whose qualitative figure (one per "
                 "method) report.html shows; read from the data files' "
                 "recorded paths")
      ->capture_default_str();
  AddForceOption(app, &options.force);
  FigureOutputFlags figure_flags;
  AddFigureOutputOptions(app, &figure_flags);
  return RunCommand(app, argc, argv, [&]() {
    options.output = figure_flags.Parse();
    EvalMergeCommand(options);
    return 0;
  });
}

}  // namespace regnet
