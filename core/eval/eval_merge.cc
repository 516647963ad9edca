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

// Whether two pair files hold the same trials, wall times aside (they differ
// between runs).
bool SameTrials(const PairFile& a, const PairFile& b) {
  if (a.records.size() != b.records.size()) return false;
  for (size_t i = 0; i < a.records.size(); ++i) {
    json ja = TrialToJson(a.records[i]), jb = TrialToJson(b.records[i]);
    ja.erase("time_ms");
    jb.erase("time_ms");
    if (ja != jb) return false;
  }
  return true;
}

// A checked pair file and where it was read.
struct Source {
  std::string path;
  PairFile content;
};

// The pair files of `dirs` by their path relative to their directory
// (pairs/<label>/<pair>.json), each checked (ReadPairFile) and agreeing with
// the others: one configuration, one hash per data file, the same trials for
// a pair present twice. Reads everything first, so a bad file writes nothing.
std::map<std::string, Source> CollectPairFiles(
    const std::vector<std::string>& dirs) {
  std::map<std::string, Source> by_target;
  std::map<std::string, Source> by_label;
  for (const auto& dir : dirs) {
    const std::vector<std::string> files = ListPairFiles(dir);
    REGNET_CHECK(!files.empty())
        << "eval-merge: " << dir << " holds no pair results (pairs/*/*.json)";
    for (const auto& path : files) {
      Source source{path, ReadPairFile(path)};
      const PairFile& d = source.content;
      if (!by_target.empty()) {
        const Source& first = by_target.begin()->second;
        REGNET_CHECK(d.config == first.content.config)
            << "eval-merge: " << path << " has another configuration than "
            << first.path << " ("
            << ConfigDifference(first.content.config, d.config) << ")";
      }
      const auto label = by_label.find(d.file.label);
      if (label == by_label.end()) {
        by_label[d.file.label] = source;
      } else {
        REGNET_CHECK(label->second.content.file.hash == d.file.hash)
            << "eval-merge: " << path << " was computed from data file '"
            << d.file.label << "' with hash " << d.file.hash << ", "
            << label->second.path << " from one with hash "
            << label->second.content.file.hash;
      }
      const std::string rel =
          fs::relative(fs::path(path), fs::path(dir)).generic_string();
      const auto it = by_target.find(rel);
      if (it == by_target.end()) {
        by_target[rel] = std::move(source);
      } else {
        REGNET_CHECK(SameTrials(it->second.content, d))
            << "eval-merge: " << path << " and " << it->second.path
            << " hold different results for the same pair";
      }
    }
  }
  return by_target;
}

// "out/" and "out" name the same directory (and the temporary goes beside it).
std::string WithoutTrailingSlash(const std::string& dir) {
  fs::path p = fs::path(dir).lexically_normal();
  if (p.filename().empty() && p.has_parent_path()) p = p.parent_path();
  return p.string();
}

// --out may be new or an empty directory (the finished merge replaces it).
void CheckMergeTarget(const std::string& out_dir) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(out_dir, ec);
  if (!fs::exists(status)) return;
  REGNET_CHECK(fs::is_directory(status) && fs::is_empty(out_dir, ec) && !ec)
      << "eval-merge: " << out_dir
      << " exists and is not an empty directory; give a new --out";
}

}  // namespace

EvaluationReport MergeEvaluations(const std::vector<std::string>& dirs,
                                  const std::string& out) {
  REGNET_CHECK(!dirs.empty()) << "eval-merge: no input directories";
  const std::string out_dir = WithoutTrailingSlash(out);
  CheckMergeTarget(out_dir);
  const std::map<std::string, Source> sources = CollectPairFiles(dirs);
  // Everything is written into a temporary directory beside out_dir and
  // renamed into place when complete; on any failure it is removed.
  const fs::path parent = fs::path(out_dir).parent_path();
  if (!parent.empty()) fs::create_directories(parent);
  AtomicOutput merged(out_dir);
  for (const auto& kv : sources) {
    const fs::path target = fs::path(merged.tmp_path()) / kv.first;
    fs::create_directories(target.parent_path());
    WriteFileAtomic(target.string(), ReadFile(kv.second.path));
  }
  EvaluationReport report = LoadEvaluation(merged.tmp_path());
  WriteEvaluationReport(report, merged.tmp_path());
  merged.Commit();
  return report;
}

}  // namespace regnet
