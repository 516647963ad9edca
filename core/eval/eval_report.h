#pragma once

// The report of an evaluation directory: everything built from its pair
// files, and the files written from it (report.json, summary.json, summary.md,
// trials.csv, cdf.csv, success_by_bin.csv).

#include <string>
#include <vector>

#include "core/eval/eval_input.h"
#include "core/eval/eval_summary.h"
#include "core/eval/eval_trial.h"

namespace regnet {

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

// Writes report.json, summary.json, summary.md, trials.csv, cdf.csv and
// success_by_bin.csv into out_dir (each atomically).
void WriteEvaluationReport(const EvaluationReport& report,
                           const std::string& out_dir);

// A table of the summary as summary.md and report.html show it, its numbers
// formatted once here so that both show the same. Cells are text that may hold
// `code` spans (between backticks).
struct SummaryTable {
  // A sentence shown above the table ("" = none).
  std::string caption;
  std::vector<std::string> header;
  // Per column: numbers, aligned right.
  std::vector<bool> numeric;
  // Rows of header.size() cells.
  std::vector<std::vector<std::string>> rows;
};

// The protocol sentence summary.md opens with (the success threshold).
std::string SummaryProtocolText(const EvaluationReport& report);
// The run: data files, model and configuration, one (field, value) row each.
SummaryTable RunTable(const EvaluationReport& report);
// Per data file: the methods' motion errors, success, recall, verdict and
// time; their success per initial-error bin; the depth errors of the methods
// that return depth and, on a sequence, the relative pose error of the chained
// trajectories (these two only when they have rows).
std::vector<SummaryTable> FileTables(const EvaluationReport& report,
                                     const std::string& file);
// The depth errors of the methods that return depth pooled over every data
// file's pairs (EvaluationSummary::pooled; no rows when none did), under the
// heading kPooledSection in summary.md and report.html.
SummaryTable PooledDepthTable(const EvaluationReport& report);
inline constexpr char kPooledSection[] = "All files";
// A table as Markdown, its caption in a paragraph before it.
std::string MarkdownTable(const SummaryTable& table);

// summary.md: the run's configuration, then per data file the FileTables,
// then the PooledDepthTable when it has rows.
std::string SummaryMarkdown(const EvaluationReport& report);
// trials.csv: one line per trial.
std::string TrialsCsv(const EvaluationReport& report);
// cdf.csv: per data file the cumulative distributions of the distorted
// trials' final errors per method, and of their initial errors ("initial").
std::string CdfCsv(const EvaluationReport& report);
// success_by_bin.csv: per data file and method the success ratio per
// initial-error bin.
std::string SuccessByBinCsv(const EvaluationReport& report);

}  // namespace regnet
