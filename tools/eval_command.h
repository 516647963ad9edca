#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/eval/evaluation.h"
#include "loaders/io/dataset.h"
#include "viz/figure_output.h"

namespace regnet {

// `regnet eval --data FILES --methods M --out DIR`: docs/PROTOCOL.md's
// evaluation.
struct EvalCommandOptions {
  // Datasets, comma separated (--data).
  std::string data;
  // Method names, comma separated (--methods).
  std::string methods;
  // rgbd (D0 given) or mono (--mode).
  std::string mode = "rgbd";
  // Distortion preset of the starts (--preset): paper or wide.
  std::string preset = "paper";
  // Working size "WxH" handed to the methods (--size); "" = the stored size.
  std::string size;
  // "k/n" (--shard): evaluate share k of n of the pairs.
  std::string shard = "1/1";
  // Only pairs whose name matches this glob (--pairs); "" = all.
  std::string pairs;
  // Output directory (--out), created, or resumed when it holds an
  // evaluation.
  std::string out;
  // No PNG charts and no figures in report.html (--no-charts).
  bool no_charts = false;
  // Pairs per data file whose qualitative figure report.html shows, one per
  // method (--report-pairs), >= 0: the first ones in name order.
  int report_pairs = 2;
  // Discard an evaluation already in --out and start over (--force).
  bool force = false;
  // Formats, size and DPI of the charts (--format, --figure-size, --dpi).
  FigureOutputOptions output;
  // The evaluation's other settings: --trials, --iters, --max-points, --seed,
  // --model, --jobs, --threads and --quiet set them one to one. Its method
  // list, mode, preset, size, shard and glob come from the fields above. Tests
  // inject their methods through evaluation.method_factory.
  EvaluationOptions evaluation;
  // How TUM sequences are paired (--tum-*).
  DatasetOptions dataset;

  void Check() const;
};

// Runs the evaluation into options.out, draws the charts and the report's
// qualitative figures (when asked and a display is there), writes
// options.out/report.html and prints a brief summary per file on stdout.
EvaluationReport EvalCommand(const EvalCommandOptions& options);

// `regnet eval-merge DIR... --out DIR`: sharded evaluations into one report.
struct EvalMergeCommandOptions {
  // `regnet eval` output directories of one configuration.
  std::vector<std::string> dirs;
  // Output directory (--out): new or empty.
  std::string out;
  // No PNG charts and no figures in report.html (--no-charts).
  bool no_charts = false;
  // As EvalCommandOptions::report_pairs (--report-pairs). The pairs are read
  // from the data files' recorded paths, TUM sequences paired with the
  // default stride.
  int report_pairs = 2;
  // Replace an evaluation already in --out (--force).
  bool force = false;
  // Formats, size and DPI of the charts (--format, --figure-size, --dpi).
  FigureOutputOptions output;

  void Check() const;
};

// Merges the directories into options.out, draws the charts, writes
// report.html and prints the brief summary, as EvalCommand does.
EvaluationReport EvalMergeCommand(const EvalMergeCommandOptions& options);

// `regnet eval` with the methods created by `factory` (empty = the registered
// methods, CreateRegistrationMethod). RunEval calls it with an empty factory;
// tests inject test-local methods.
int RunEvalWithFactory(int argc, char** argv, const MethodFactory& factory);

// Draws DIR/cdf_<file>.png and DIR/success_by_bin_<file>.png (and .pdf /
// .svg per `output`) through viz/chart.h for every data file of the report.
// Without DISPLAY they render on a private Xvfb (viz/display.h); returns
// false (and draws nothing) where there is no display even so, and `why`
// then says why.
bool WriteEvaluationCharts(const EvaluationReport& report,
                           const std::string& out_dir, std::string* why,
                           const FigureOutputOptions& output = {});

// Reads pair `pair` of the data file labelled `label`; throws regnet::Error
// when it cannot.
using ReportPairReader =
    std::function<ImagePair(const std::string& label, const std::string& pair)>;

// Draws the qualitative figure (tools/pair_figure.h: the method's identity
// start estimate beside the ground truth) of the first `pairs_per_file` pairs
// of every data file, one per method, to
// DIR/figures/<label>/<pair>/<method>.png, and returns them by label. Needs an
// X display; a pair that cannot be read is skipped, and `notes` says why.
std::map<std::string, std::vector<ReportImage>> WriteReportFigures(
    const EvaluationReport& report, const std::string& out_dir,
    int pairs_per_file, const ReportPairReader& read_pair,
    std::vector<std::string>* notes);

}  // namespace regnet
