#pragma once

// The JSON of an evaluation directory (docs/DATA_FORMATS.md): trials and
// configurations as the pair files (eval_pair_file.h) hold them, the report's
// report.json and summary.json, and the directory read back into a report.
// JSON has no inf or NaN: they are stored as null.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/eval/eval_input.h"
#include "core/eval/eval_options.h"
#include "core/eval/eval_pair_file.h"
#include "core/eval/eval_report.h"
#include "core/eval/eval_summary.h"
#include "core/eval/eval_trial.h"

namespace regnet {

// A number, or null when it is not finite.
nlohmann::json JsonNumber(double v);
// j[key] as a number, `if_null` when null. Throws regnet::Error when absent or
// holding anything else.
double JsonNumberAt(const nlohmann::json& j, const char* key, double if_null);
// j[key]; throws regnet::Error naming the key when j is no object or lacks it.
const nlohmann::json& JsonMember(const nlohmann::json& j, const char* key);
// j[key] as a string; throws regnet::Error when absent or not a string.
std::string JsonString(const nlohmann::json& j, const char* key);

// A trial and back; null errors read back as +inf, null optional values
// (motion errors, time, depth errors) as NaN. TrialFromJson throws
// regnet::Error naming the first missing key or value of the wrong type.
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

// The report.json text: configuration, data files, model and every trial.
std::string ReportJson(const EvaluationReport& report);
// The summary.json text of a report (also what tests compare).
std::string SummaryJson(const EvaluationReport& report);

// Reads all pair files of out_dir/pairs into a report (sorted, summarised);
// each is checked (ReadPairFile), they must share one configuration and each
// data file one hash. Throws regnet::Error naming the first file that fails.
EvaluationReport LoadEvaluation(const std::string& out_dir);

}  // namespace regnet
