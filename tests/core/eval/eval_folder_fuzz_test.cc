// Fuzz-style robustness of an evaluation folder: the pair files of a small
// folder are mutated at least 1000 times in their bytes (flips, truncations,
// deletions, insertions) and 1000 times in their JSON (keys deleted, values of
// another type, trials repeated), half of the latter with a digest that
// matches the change. Reading the folder back must either refuse it with
// regnet::Error or give exactly the summary of the unmutated folder: never a
// crash, another exception or a silently different summary. Links no method
// (labelled "fuzz"; scripts/test.sh runs it under AddressSanitizer and
// UndefinedBehaviorSanitizer).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "core/eval/eval_json.h"
#include "core/eval/eval_merge.h"
#include "core/eval/eval_pair_file.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kMutations = 1000;
constexpr int kTrials = 3;

// The records of one pair as a run of two methods with kTrials starts could
// have written them: errors, some of them infinite, poses and terminations
// drawn from `rng`.
std::vector<TrialRecord> SomeRecords(const std::string& label,
                                     const std::string& pair,
                                     const std::vector<std::string>& methods,
                                     std::mt19937* rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const char* terminations[] = {"converged", "max_iterations", "failure"};
  std::vector<TrialRecord> records;
  for (const auto& m : methods) {
    for (int trial = kIdentityTrial; trial < kTrials; ++trial) {
      TrialRecord r;
      r.method = m;
      r.file = label;
      r.pair = pair;
      r.trial = trial;
      r.initial_error_pct = 40.0 * u(*rng);
      r.final_error_pct = u(*rng) < 0.2
                              ? std::numeric_limits<double>::infinity()
                              : 10.0 * u(*rng);
      r.rotation_error_deg = 5.0 * u(*rng);
      r.translation_error_deg = 30.0 * u(*rng);
      r.time_ms = 100.0 * u(*rng);
      r.termination = terminations[(*rng)() % 3];
      r.cam1_from_cam0 = Rigid3d(
          Eigen::AngleAxisd(u(*rng), Eigen::Vector3d(1, 2, 3).normalized())
              .toRotationMatrix(),
          Eigen::Vector3d(u(*rng), -u(*rng), u(*rng)));
      records.push_back(r);
    }
  }
  return records;
}

// An evaluation folder of two data files and three pairs.
std::string MakeFolder() {
  const std::string dir = test::MakeTempDir("eval_fuzz") + "/eval";
  EvaluationOptions o;
  o.methods = {"keep", "half"};
  o.num_trials = kTrials;
  o.seed = 5;
  const json config = ConfigJson(o, "");
  std::mt19937 rng(29);
  const std::vector<std::pair<std::string, std::string>> pairs = {
      {"alpha", "a/0"}, {"alpha", "a/1"}, {"beta", "b0"}};
  for (const auto& [label, pair] : pairs) {
    PairFile f;
    f.config = config;
    f.file.label = label;
    f.file.path = "/data/" + label + ".h5";
    f.file.hash = "fnv1a64:" + label;
    f.pair = pair;
    f.records = SomeRecords(label, pair, o.methods, &rng);
    fs::create_directories(dir + "/pairs/" + label);
    WritePairFile(f, PairFilePath(dir, label, pair));
  }
  return dir;
}

// The folder's summary.json text; "" for a clean refusal; "defect: ..." for
// any other exception.
std::string SummaryOrRefusal(const std::string& dir) {
  try {
    return SummaryJson(LoadEvaluation(dir));
  } catch (const Error&) {
    return "";
  } catch (const std::exception& e) {
    return std::string("defect: ") + e.what();
  }
}

// One byte-level mutation of `text`: flips, overwrites, insertions,
// deletions, truncation.
std::string MutateBytes(const std::string& text, std::mt19937* rng) {
  static const std::string kChars = "0123456789.-+eE \n,:[]{}\"nulltruefalse";
  std::string s = text;
  auto pos = [&](size_t n) {
    return std::uniform_int_distribution<size_t>(0, n == 0 ? 0 : n - 1)(*rng);
  };
  const int edits = 1 + static_cast<int>(pos(3));
  for (int e = 0; e < edits && !s.empty(); ++e) {
    const size_t at = pos(s.size());
    switch (pos(5)) {
      case 0:
        s[at] = static_cast<char>(s[at] ^ (1 << pos(8)));
        break;
      case 1:
        s[at] = kChars[pos(kChars.size())];
        break;
      case 2:
        s.insert(at, 1, kChars[pos(kChars.size())]);
        break;
      case 3:
        s.erase(at, 1 + pos(16));
        break;
      default:
        s.resize(at);
        break;
    }
  }
  return s;
}

// JSON pointers to every value below the root of `j`.
void CollectPointers(const json& j, const json::json_pointer& at,
                     std::vector<json::json_pointer>* out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) {
      const json::json_pointer child = at / it.key();
      out->push_back(child);
      CollectPointers(it.value(), child, out);
    }
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) {
      const json::json_pointer child = at / i;
      out->push_back(child);
      CollectPointers(j[i], child, out);
    }
  }
}

// A value of another kind than `v`. Numbers and null stay apart from each
// other's replacements: null is how a number field stores inf and NaN, so
// swapping them is an edit of a value, which only the digest can see.
json OtherKind(const json& v, std::mt19937* rng) {
  std::vector<json> options = {json("x"), json(true), json::array(),
                               json::object()};
  if (!v.is_number() && !v.is_null()) {
    options.push_back(json(7));
    options.push_back(json(nullptr));
  }
  for (;;) {
    const json& o = options[(*rng)() % options.size()];
    if (o.type() != v.type()) return o;
  }
}

// One structural mutation of a pair file's JSON: a value deleted, replaced by
// one of another kind, or an array element repeated. With `resign` the digest
// is made to match, so the other checks must catch it.
std::string MutateJson(const std::string& text, bool resign,
                       std::mt19937* rng) {
  json j = json::parse(text);
  std::vector<json::json_pointer> pointers;
  CollectPointers(j, json::json_pointer(), &pointers);
  const json::json_pointer at = pointers[(*rng)() % pointers.size()];
  json& parent = j[at.parent_pointer()];
  switch ((*rng)() % 3) {
    case 0:
      if (parent.is_object()) {
        parent.erase(at.back());
      } else {
        parent.erase(std::stoul(at.back()));
      }
      break;
    case 1:
      j[at] = OtherKind(j[at], rng);
      break;
    default:
      if (parent.is_array()) {
        const json element = j[at];  // a copy: push_back may move j[at]
        parent.push_back(element);
      } else {
        j[at] = OtherKind(j[at], rng);
      }
      break;
  }
  if (resign) j["digest"] = PairFileDigest(j);
  return j.dump(1);
}

// Mutates each pair file of `dir` in turn with `mutate`, `n` times in all,
// and checks every outcome. Every 25th mutation is also merged: it must be
// refused exactly when reading refuses it, leaving no --out. Returns
// {accepted, refused}.
template <typename Mutate>
std::pair<int, int> FuzzFolder(const std::string& dir, int n, Mutate mutate) {
  const std::string reference = SummaryOrRefusal(dir);
  EXPECT_FALSE(reference.empty());
  const std::vector<std::string> files = ListPairFiles(dir);
  std::vector<std::string> originals;
  for (const auto& f : files) originals.push_back(ReadFile(f));
  int accepted = 0, refused = 0;
  const std::string merged = dir + "_merged";
  for (int i = 0; i < n; ++i) {
    const size_t k = i % files.size();
    const std::string mutated = mutate(originals[k]);
    WriteFileAtomic(files[k], mutated);
    const std::string summary = SummaryOrRefusal(dir);
    if (summary.empty()) {
      ++refused;
    } else {
      ++accepted;
      EXPECT_EQ(summary, reference) << files[k] << " mutated to:\n" << mutated;
    }
    EXPECT_EQ(summary.rfind("defect", 0), std::string::npos)
        << summary << "\n"
        << files[k] << " mutated to:\n"
        << mutated;
    if (i % 25 == 0) {
      bool merge_refused = false;
      try {
        MergeEvaluations({dir}, merged);
      } catch (const Error&) {
        merge_refused = true;
      }
      EXPECT_EQ(merge_refused, summary.empty()) << mutated;
      EXPECT_EQ(fs::exists(merged), !summary.empty());
      fs::remove_all(merged);
    }
    if (testing::Test::HasFailure()) break;
    WriteFileAtomic(files[k], originals[k]);
  }
  return {accepted, refused};
}

TEST(EvalFolderFuzz, MutatedBytesAreRefusedOrChangeNothing) {
  const std::string dir = MakeFolder();
  std::mt19937 rng(31);
  const auto [accepted, refused] = FuzzFolder(
      dir, kMutations,
      [&](const std::string& text) { return MutateBytes(text, &rng); });
  RecordProperty("accepted", accepted);
  RecordProperty("refused", refused);
  // Both outcomes occur: layout-only changes are accepted.
  EXPECT_GT(refused, kMutations / 2);
  EXPECT_GT(accepted, 0);
}

TEST(EvalFolderFuzz, MutatedJsonIsRefusedOrChangesNothing) {
  const std::string dir = MakeFolder();
  std::mt19937 rng(37);
  int i = 0;
  const int refused = FuzzFolder(dir, kMutations, [&](const std::string& text) {
                        return MutateJson(text, ++i % 2 == 0, &rng);
                      }).second;
  RecordProperty("refused", refused);
  // Structural changes, signed or not, are refused.
  EXPECT_GT(refused, kMutations * 9 / 10);
}

}  // namespace
}  // namespace regnet
