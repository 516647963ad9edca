#pragma once

// The pair files of an evaluation directory (docs/DATA_FORMATS.md): one per
// evaluated pair, DIR/pairs/<label>/<pair>.json, holding the run's
// configuration, the data file, the model, every trial of the pair and a
// digest of all of it. A resumed run and a merge combine pair files into one
// summary, so every read checks a file completely before anything uses it.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/eval/eval_input.h"
#include "core/eval/eval_trial.h"

namespace regnet {

// The content of one pair file.
struct PairFile {
  // The run's configuration (ConfigJson).
  nlohmann::json config;
  // The data file's label, path and hash.
  EvaluationInput file;
  std::string model_path;
  std::string model_hash;
  std::string pair;
  // Every method of config["methods"] from the identity and from each start
  // 0..config["trials"]-1, exactly once.
  std::vector<TrialRecord> records;
};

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

// "fnv1a64:<16 hex digits>": FNV-1a 64 of the compact dump of `j` without its
// "digest" member. Parsing and dumping again gives the same text (object keys
// sorted, doubles in their shortest exact form), so the digest of a file read
// back equals the one written unless its content was changed.
std::string PairFileDigest(const nlohmann::json& j);

// The JSON of a pair file, its digest included.
nlohmann::json PairFileJson(const PairFile& pair_file);

// Checks the JSON of the pair file at `path` and returns its content. Throws
// regnet::Error "PATH: what is wrong" unless all of these hold:
//   schema: "config" is an object whose "methods" are distinct non-empty
//     names, "trials" an integer in [0, 2^31 - 2] and "success_threshold_pct"
//     a positive number; "file" holds the strings "label", "path" and "hash",
//     "model" the strings "path" and "hash", "pair" is a string, "trials" an
//     array of trials (TrialFromJson's types) and "digest" a string;
//   names: `path` is .../<EvaluationFileName(label)>/<EvaluationFileName(pair)>
//     .json, every trial names that label and pair, and the model hash is the
//     configuration's;
//   counts: every method of the configuration appears exactly once from the
//     identity and from each start 0..trials-1, and nothing else appears;
//   digest: "digest" equals PairFileDigest, so an edited value is refused.
// What it must agree with outside itself (this run's configuration, the data
// file's hash, the other pair files) is checked by the callers.
PairFile PairFileFromJson(const nlohmann::json& j, const std::string& path);
// ParseJsonFile, then PairFileFromJson.
PairFile ReadPairFile(const std::string& path);
// Writes a pair file atomically, with its digest.
void WritePairFile(const PairFile& pair_file, const std::string& path);

}  // namespace regnet
