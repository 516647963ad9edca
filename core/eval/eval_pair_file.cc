#include "core/eval/eval_pair_file.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <set>
#include <utility>

#include "core/eval/eval_json.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "core/util/fnv1a.h"

namespace regnet {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kDigestPrefix = "fnv1a64:";
// The largest trial count a configuration may hold: num_trials is an int and
// the identity adds one start.
constexpr int64_t kMaxTrials = std::numeric_limits<int>::max() - 1;

// The part of the configuration the checks use.
struct ConfigFacts {
  std::vector<std::string> methods;
  int64_t trials = 0;
  std::string model_hash;
  bool has_model_hash = false;
};

ConfigFacts CheckConfig(const json& config) {
  REGNET_CHECK(config.is_object())
      << "\"config\" must be an object, got " << config.type_name();
  ConfigFacts facts;
  const json& methods = JsonMember(config, "methods");
  REGNET_CHECK(methods.is_array() && !methods.empty())
      << "config \"methods\" must be a non-empty list of names";
  std::set<std::string> seen;
  for (const json& m : methods) {
    REGNET_CHECK(m.is_string() && !m.get<std::string>().empty())
        << "config \"methods\" must hold non-empty names, got " << m.dump();
    REGNET_CHECK(seen.insert(m.get<std::string>()).second)
        << "config \"methods\" lists " << m.dump() << " twice";
    facts.methods.push_back(m.get<std::string>());
  }
  const json& trials = JsonMember(config, "trials");
  REGNET_CHECK(trials.is_number_integer() && trials.get<int64_t>() >= 0 &&
               trials.get<int64_t>() <= kMaxTrials)
      << "config \"trials\" must be an integer in [0, " << kMaxTrials
      << "], got " << trials.dump();
  facts.trials = trials.get<int64_t>();
  const json& threshold = JsonMember(config, "success_threshold_pct");
  REGNET_CHECK(threshold.is_number() &&
               std::isfinite(threshold.get<double>()) &&
               threshold.get<double>() > 0)
      << "config \"success_threshold_pct\" must be a positive number, got "
      << threshold.dump();
  if (config.contains("model_hash")) {
    facts.model_hash = JsonString(config, "model_hash");
    facts.has_model_hash = true;
  }
  return facts;
}

// The trials must be every (method, start) of the configuration exactly once:
// a missing, duplicated or foreign trial would change the summary.
void CheckTrialSet(const std::vector<TrialRecord>& records,
                   const ConfigFacts& config) {
  const uint64_t expected =
      static_cast<uint64_t>(config.methods.size()) * (config.trials + 1);
  std::set<std::pair<std::string, int>> seen;
  for (size_t i = 0; i < records.size(); ++i) {
    const TrialRecord& r = records[i];
    REGNET_CHECK(std::find(config.methods.begin(), config.methods.end(),
                           r.method) != config.methods.end())
        << "trial entry " << i << " has method '" << r.method
        << "', which the configuration does not run";
    REGNET_CHECK(r.trial == kIdentityTrial ||
                 (r.trial >= 0 && r.trial < config.trials))
        << "trial entry " << i << " has start " << r.trial
        << ", outside the configuration's 0.." << config.trials - 1;
    REGNET_CHECK(seen.insert({r.method, r.trial}).second)
        << "trial entry " << i << " repeats method '" << r.method
        << "' from start "
        << (r.trial == kIdentityTrial ? std::string("identity")
                                      : std::to_string(r.trial));
  }
  REGNET_CHECK(records.size() == expected)
      << "holds " << records.size() << " trials, expected " << expected << " ("
      << config.methods.size() << " methods x " << config.trials + 1
      << " starts)";
}

// The names inside the file must be those its path was made from.
void CheckNames(const PairFile& d, const ConfigFacts& config,
                const std::string& path) {
  const fs::path p(path);
  REGNET_CHECK(p.filename().string() == EvaluationFileName(d.pair) + ".json")
      << "holds pair '" << d.pair << "', whose file would be "
      << EvaluationFileName(d.pair) << ".json";
  REGNET_CHECK(p.parent_path().filename().string() ==
               EvaluationFileName(d.file.label))
      << "holds data file '" << d.file.label << "', whose folder would be "
      << EvaluationFileName(d.file.label);
  for (size_t i = 0; i < d.records.size(); ++i) {
    REGNET_CHECK(d.records[i].file == d.file.label &&
                 d.records[i].pair == d.pair)
        << "trial entry " << i << " is of pair '" << d.records[i].pair
        << "' of '" << d.records[i].file << "', not of '" << d.pair << "' of '"
        << d.file.label << "'";
  }
  REGNET_CHECK(!config.has_model_hash || config.model_hash == d.model_hash)
      << "model hash '" << d.model_hash
      << "' differs from the configuration's '" << config.model_hash << "'";
}

void CheckDigest(const json& j) {
  const std::string digest = JsonString(j, "digest");
  REGNET_CHECK(digest == PairFileDigest(j))
      << "content does not match its digest " << digest
      << " (the file was changed after it was written)";
}

PairFile CheckedPairFile(const json& j, const std::string& path) {
  REGNET_CHECK(j.is_object()) << "not a JSON object";
  PairFile d;
  d.config = JsonMember(j, "config");
  const ConfigFacts config = CheckConfig(d.config);
  const json& file = JsonMember(j, "file");
  d.file.label = JsonString(file, "label");
  d.file.path = JsonString(file, "path");
  d.file.hash = JsonString(file, "hash");
  const json& model = JsonMember(j, "model");
  d.model_path = JsonString(model, "path");
  d.model_hash = JsonString(model, "hash");
  d.pair = JsonString(j, "pair");
  const json& trials = JsonMember(j, "trials");
  REGNET_CHECK(trials.is_array())
      << "\"trials\" must be a list, got " << trials.type_name();
  for (size_t i = 0; i < trials.size(); ++i) {
    try {
      d.records.push_back(TrialFromJson(trials[i]));
    } catch (const Error& e) {
      REGNET_THROW() << "trial entry " << i << ": " << e.what();
    }
  }
  REGNET_CHECK(j.contains("digest"))
      << "has no \"digest\" (written by a regnet that did not sign pair "
         "files, or edited)";
  CheckNames(d, config, path);
  CheckTrialSet(d.records, config);
  CheckDigest(j);
  return d;
}

}  // namespace

std::string EvaluationFileName(const std::string& name) {
  std::string out;
  for (unsigned char c : name) {
    if (std::isalnum(c) || c == '.' || c == '_' || c == '-') {
      out += static_cast<char>(c);
    } else {
      char hex[4];
      std::snprintf(hex, sizeof(hex), "%%%02X", c);
      out += hex;
    }
  }
  // "." and ".." are not file names; a leading '.' would hide the file.
  if (!out.empty() && out[0] == '.') out = "%2E" + out.substr(1);
  return out.empty() ? "%" : out;
}

std::string PairFilePath(const std::string& dir, const std::string& label,
                         const std::string& pair) {
  return (fs::path(dir) / "pairs" / EvaluationFileName(label) /
          (EvaluationFileName(pair) + ".json"))
      .string();
}

std::vector<std::string> ListPairFiles(const std::string& dir) {
  std::vector<std::string> files;
  const fs::path root = fs::path(dir) / "pairs";
  if (!fs::is_directory(root)) return files;
  for (const auto& label_dir : fs::directory_iterator(root)) {
    if (!label_dir.is_directory()) continue;
    if (label_dir.path().filename().string().rfind('.', 0) == 0) continue;
    for (const auto& f : fs::directory_iterator(label_dir.path())) {
      const std::string name = f.path().filename().string();
      if (!f.is_regular_file() || name.rfind('.', 0) == 0 ||
          f.path().extension() != ".json") {
        continue;
      }
      files.push_back(f.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

json ParseJsonFile(const std::string& path) {
  try {
    return json::parse(ReadFile(path));
  } catch (const json::exception& e) {
    REGNET_THROW() << path << ": not a valid evaluation file: " << e.what();
  }
}

std::string PairFileDigest(const json& j) {
  json content = j;
  if (content.is_object()) content.erase("digest");
  return kDigestPrefix + Fnv1a64Hex(content.dump());
}

json PairFileJson(const PairFile& pair_file) {
  json j;
  j["config"] = pair_file.config;
  j["file"] = {{"label", pair_file.file.label},
               {"path", pair_file.file.path},
               {"hash", pair_file.file.hash}};
  j["model"] = {{"path", pair_file.model_path}, {"hash", pair_file.model_hash}};
  j["pair"] = pair_file.pair;
  j["trials"] = json::array();
  for (const auto& r : pair_file.records) j["trials"].push_back(TrialToJson(r));
  j["digest"] = PairFileDigest(j);
  return j;
}

PairFile PairFileFromJson(const json& j, const std::string& path) {
  try {
    return CheckedPairFile(j, path);
  } catch (const Error& e) {
    REGNET_THROW() << path << ": " << e.what();
  } catch (const json::exception& e) {
    REGNET_THROW() << path
                   << ": not a valid evaluation pair file: " << e.what();
  }
}

PairFile ReadPairFile(const std::string& path) {
  return PairFileFromJson(ParseJsonFile(path), path);
}

void WritePairFile(const PairFile& pair_file, const std::string& path) {
  WriteFileAtomic(path, PairFileJson(pair_file).dump(1));
}

}  // namespace regnet
