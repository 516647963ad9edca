#pragma once

// The JSON files of an evaluation directory (docs/DATA_FORMATS.md): one pair
// file per evaluated pair, DIR/pairs/<label>/<pair>.json, holding the run's
// configuration, the data file, the model and the pair's trials; and the
// report's report.json and summary.json. JSON has no inf or NaN: they are
// stored as null.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/eval/eval_input.h"
#include "core/eval/eval_options.h"
#include "core/eval/eval_report.h"
#include "core/eval/eval_summary.h"
#include "core/eval/eval_trial.h"

namespace regnet {

// A number, or null when it is not finite.
nlohmann::json JsonNumber(double v);
// j[key] as a number; `missing` when absent or null.
double JsonNumberOr(const nlohmann::json& j, const char* key, double missing);

// A trial and back; null errors read back as +inf, null optional values
// (motion errors, time, depth errors) as NaN.
nlohmann::json TrialToJson(const TrialRecord& r);
TrialRecord TrialFromJson(const nlohmann::json& j);
// One method's summary on one file, as in summary.json (without wall times).
nlohmann::json SummaryToJson(const MethodFileSummary& s);

// What must agree between runs whose pair files are combined.
nlohmann::json ConfigJson(const EvaluationOptions& options,
                          const std::string& model_hash);
// One line naming the first differing field of two configurations ("" when
// they agree).
std::string ConfigDifference(const nlohmann::json& a, const nlohmann::json& b);

// The file name under DIR/pairs/<label>/ of a pair: characters outside
// [A-Za-z0-9._-] become %XX, so "group/0" -> "group%2F0".
std::string EvaluationFileName(const std::string& name);
// DIR/pairs/<label>/<pair>.json.
std::string PairFilePath(const std::string& dir, const std::string& label,
                         const std::string& pair);
// Every pairs/<label>/<pair>.json under dir (hidden temporaries skipped),
// sorted.
std::vector<std::string> ListPairFiles(const std::string& dir);
// Parses a file; throws regnet::Error naming it when it is no JSON.
nlohmann::json ParseJsonFile(const std::string& path);

// The content of one pair file.
struct PairFile {
  nlohmann::json config;
  // The data file's label, path and hash.
  EvaluationInput file;
  std::string model_path;
  std::string model_hash;
  std::string pair;
  std::vector<TrialRecord> records;
};
// Reads a pair file; throws regnet::Error naming it when it is malformed.
PairFile ReadPairFile(const std::string& path);
// Writes a pair file atomically.
void WritePairFile(const PairFile& pair_file, const std::string& path);

// The report.json text: configuration, data files, model and every trial.
std::string ReportJson(const EvaluationReport& report);
// The summary.json text of a report (also what tests compare).
std::string SummaryJson(const EvaluationReport& report);

// Reads all pair files of out_dir/pairs into a report (sorted, summarised);
// they must share one configuration and each data file one hash.
EvaluationReport LoadEvaluation(const std::string& out_dir);

}  // namespace regnet
