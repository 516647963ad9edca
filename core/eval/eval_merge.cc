#include "core/eval/eval_merge.h"

#include <filesystem>
#include <map>

#include "core/eval/eval_json.h"
#include "core/util/check.h"
#include "core/util/file_util.h"

namespace regnet {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Trials of a pair file without the wall times (which differ between runs).
json TrialsWithoutTime(const json& pair_file) {
  json trials = pair_file.at("trials");
  for (auto& t : trials) t.erase("time_ms");
  return trials;
}

// A pair file and where it was read.
struct Source {
  std::string path;
  json content;
};

// The pair files of `dirs` by their path relative to their directory
// (pairs/<label>/<pair>.json). Reads everything first, so a conflict leaves
// the output untouched.
std::map<std::string, Source> CollectPairFiles(
    const std::vector<std::string>& dirs) {
  std::map<std::string, Source> by_target;
  json config;
  bool first = true;
  for (const auto& dir : dirs) {
    const std::vector<std::string> files = ListPairFiles(dir);
    REGNET_CHECK(!files.empty())
        << "eval-merge: " << dir << " holds no pair results (pairs/*/*.json)";
    for (const auto& path : files) {
      json j = ParseJsonFile(path);
      REGNET_CHECK(j.contains("config") && j.contains("file") &&
                   j.contains("trials") && j.contains("pair"))
          << path << ": not an evaluation pair file";
      if (first) {
        config = j["config"];
        first = false;
      } else {
        REGNET_CHECK(j["config"] == config)
            << "eval-merge: " << path << " has another configuration than "
            << dirs.front() << " (" << ConfigDifference(config, j["config"])
            << ")";
      }
      const std::string rel =
          fs::relative(fs::path(path), fs::path(dir)).generic_string();
      auto it = by_target.find(rel);
      if (it == by_target.end()) {
        by_target[rel] = {path, std::move(j)};
      } else {
        REGNET_CHECK(TrialsWithoutTime(it->second.content) ==
                     TrialsWithoutTime(j))
            << "eval-merge: " << path << " and " << it->second.path
            << " hold different results for the same pair";
      }
    }
  }
  return by_target;
}

}  // namespace

EvaluationReport MergeEvaluations(const std::vector<std::string>& dirs,
                                  const std::string& out_dir) {
  REGNET_CHECK(!dirs.empty()) << "eval-merge: no input directories";
  for (const auto& kv : CollectPairFiles(dirs)) {
    const fs::path target = fs::path(out_dir) / kv.first;
    fs::create_directories(target.parent_path());
    WriteFileAtomic(target.string(), kv.second.content.dump(1));
  }
  EvaluationReport report = LoadEvaluation(out_dir);
  WriteEvaluationReport(report, out_dir);
  return report;
}

}  // namespace regnet
