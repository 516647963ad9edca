#include "core/eval/evaluation.h"

#include <fnmatch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/eval/metrics.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "core/util/fnv1a.h"
#include "core/util/parallel.h"
#include "core/util/progress_bar.h"

namespace regnet {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Bin edges of docs/PROTOCOL.md section 3, in % of the width.
constexpr double kBinEdges[] = {0, 5, 10, 15, 20, 25, 30, 100};
constexpr int kNumBins = 7;
// Recall thresholds, % of the width.
constexpr double kRecallPct[] = {1.0, 2.0, 5.0};

bool IsFinitePose(const Rigid3d& t) {
  return t.rotation.allFinite() && t.translation.allFinite();
}

// JSON has no inf / NaN: they are stored as null.
json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
// null reads back as `missing` (+inf for errors, NaN for optional values).
double GetNum(const json& j, const char* key, double missing) {
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return missing;
  return it->get<double>();
}

double Ratio(int num, int den) {
  return den == 0 ? kNaN : static_cast<double>(num) / den;
}

json TrialToJson(const TrialRecord& r) {
  json j;
  j["method"] = r.method;
  j["file"] = r.file;
  j["pair"] = r.pair;
  j["trial"] = r.trial == kIdentityTrial ? json("identity") : json(r.trial);
  j["initial_error_pct"] = Num(r.initial_error_pct);
  j["final_error_pct"] = Num(r.final_error_pct);
  j["rotation_error_deg"] = Num(r.rotation_error_deg);
  j["translation_error_deg"] = Num(r.translation_error_deg);
  j["time_ms"] = Num(r.time_ms);
  j["termination"] = r.termination;
  if (std::isfinite(r.depth_l1_inv) || std::isfinite(r.depth_sc_inv) ||
      std::isfinite(r.depth_l1_rel)) {
    j["depth_errors"] = {{"l1_inv", Num(r.depth_l1_inv)},
                         {"sc_inv", Num(r.depth_sc_inv)},
                         {"l1_rel", Num(r.depth_l1_rel)}};
  }
  json rot = json::array();
  for (int i = 0; i < 3; ++i) {
    rot.push_back({r.cam1_from_cam0.rotation(i, 0),
                   r.cam1_from_cam0.rotation(i, 1),
                   r.cam1_from_cam0.rotation(i, 2)});
  }
  j["R"] = rot;
  j["t"] = {r.cam1_from_cam0.translation.x(), r.cam1_from_cam0.translation.y(),
            r.cam1_from_cam0.translation.z()};
  return j;
}

TrialRecord TrialFromJson(const json& j) {
  TrialRecord r;
  r.method = j.at("method").get<std::string>();
  r.file = j.at("file").get<std::string>();
  r.pair = j.at("pair").get<std::string>();
  const json& trial = j.at("trial");
  if (trial.is_string()) {
    REGNET_CHECK(trial.get<std::string>() == "identity")
        << "trial must be \"identity\" or an index, got " << trial.dump();
    r.trial = kIdentityTrial;
  } else {
    r.trial = trial.get<int>();
  }
  r.initial_error_pct = GetNum(j, "initial_error_pct", kInf);
  r.final_error_pct = GetNum(j, "final_error_pct", kInf);
  r.rotation_error_deg = GetNum(j, "rotation_error_deg", kNaN);
  r.translation_error_deg = GetNum(j, "translation_error_deg", kNaN);
  r.time_ms = GetNum(j, "time_ms", kNaN);
  r.termination = j.at("termination").get<std::string>();
  if (j.contains("depth_errors")) {
    const json& d = j["depth_errors"];
    r.depth_l1_inv = GetNum(d, "l1_inv", kNaN);
    r.depth_sc_inv = GetNum(d, "sc_inv", kNaN);
    r.depth_l1_rel = GetNum(d, "l1_rel", kNaN);
  }
  const json& rot = j.at("R");
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k)
      r.cam1_from_cam0.rotation(i, k) = rot.at(i).at(k);
  }
  const json& t = j.at("t");
  for (int i = 0; i < 3; ++i) r.cam1_from_cam0.translation[i] = t.at(i);
  return r;
}

// What must agree between runs whose pair files are combined.
json ConfigJson(const EvaluationOptions& o, const std::string& model_hash) {
  json j;
  j["methods"] = o.methods;
  j["mode"] = DepthModeName(o.mode);
  j["trials"] = o.num_trials;
  j["preset"] = DistortionPresetName(o.preset);
  const DistortionOptions d = o.Distortion();
  j["max_rotation_deg"] = d.max_rotation_deg;
  j["max_translation_ratio"] = d.max_translation_ratio;
  j["iterations_per_level"] = o.iterations_per_level;
  // Only where it changes results, so runs without conventional still merge
  // with those made before the budget existed.
  if (std::find(o.methods.begin(), o.methods.end(), "conventional") !=
      o.methods.end())
    j["conventional_max_points"] = o.conventional_max_points;
  j["seed"] = o.seed;
  j["success_threshold_pct"] = o.success_threshold_pct;
  j["size"] = {o.width, o.height};
  j["model_hash"] = model_hash;
  return j;
}

// One line naming the first differing field of two configurations.
std::string ConfigDifference(const json& a, const json& b) {
  for (auto it = a.begin(); it != a.end(); ++it) {
    if (!b.contains(it.key())) return it.key() + " missing";
    if (b[it.key()] != it.value()) {
      return it.key() + " " + it.value().dump() + " vs " + b[it.key()].dump();
    }
  }
  for (auto it = b.begin(); it != b.end(); ++it) {
    if (!a.contains(it.key())) return it.key() + " missing";
  }
  return "";
}

std::string PairFilePath(const std::string& dir, const std::string& label,
                         const std::string& pair) {
  return (fs::path(dir) / "pairs" / EvaluationFileName(label) /
          (EvaluationFileName(pair) + ".json"))
      .string();
}

json ParseJsonFile(const std::string& path) {
  try {
    return json::parse(ReadFile(path));
  } catch (const json::exception& e) {
    REGNET_THROW() << path << ": not a valid evaluation file: " << e.what();
  }
}

// Every pairs/<label>/<pair>.json under dir (hidden temporaries skipped),
// sorted.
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

// Trials of a pair file without the wall times (which differ between runs).
json TrialsWithoutTime(const json& pair_file) {
  json trials = pair_file.at("trials");
  for (auto& t : trials) t.erase("time_ms");
  return trials;
}

std::string Fixed(double v, int digits = 2) {
  if (std::isnan(v)) return "-";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", digits, v);
  return buffer;
}

// CSV numbers: full precision, "" for NaN, "inf" for infinity.
std::string CsvNum(double v) {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.9g", v);
  return buffer;
}

// Quotes a CSV field when it holds a separator or quote.
std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string TrialName(int trial) {
  return trial == kIdentityTrial ? "identity" : std::to_string(trial);
}

// Report data: config, files and model from the pair files.
struct PairFileData {
  json config;
  EvaluationInput file;
  std::string model_path;
  std::string model_hash;
  std::vector<TrialRecord> records;
};

PairFileData ReadPairFile(const std::string& path) {
  const json j = ParseJsonFile(path);
  PairFileData d;
  try {
    d.config = j.at("config");
    d.file.label = j.at("file").at("label").get<std::string>();
    d.file.path = j.at("file").at("path").get<std::string>();
    d.file.hash = j.at("file").at("hash").get<std::string>();
    d.model_path = j.at("model").at("path").get<std::string>();
    d.model_hash = j.at("model").at("hash").get<std::string>();
    for (const auto& t : j.at("trials")) d.records.push_back(TrialFromJson(t));
  } catch (const json::exception& e) {
    REGNET_THROW() << path
                   << ": not a valid evaluation pair file: " << e.what();
  }
  return d;
}

}  // namespace

const char* DistortionPresetName(DistortionPreset preset) {
  return preset == DistortionPreset::kPaper ? "paper" : "wide";
}

DistortionPreset ParseDistortionPreset(const std::string& name) {
  if (name == "paper") return DistortionPreset::kPaper;
  if (name == "wide") return DistortionPreset::kWide;
  REGNET_THROW() << "distortion preset must be paper or wide, got '" << name
                 << "'";
}

const char* DepthModeName(DepthMode mode) {
  return mode == DepthMode::kRgbd ? "rgbd" : "mono";
}

DepthMode ParseDepthMode(const std::string& name) {
  if (name == "rgbd") return DepthMode::kRgbd;
  if (name == "mono") return DepthMode::kMono;
  REGNET_THROW() << "mode must be rgbd or mono, got '" << name << "'";
}

void EvaluationOptions::Check() const {
  REGNET_CHECK(!methods.empty()) << "evaluation: no methods given";
  std::set<std::string> unique(methods.begin(), methods.end());
  REGNET_CHECK(unique.size() == methods.size())
      << "evaluation: a method is listed twice";
  for (const auto& m : methods) {
    REGNET_CHECK(!m.empty()) << "evaluation: empty method name";
  }
  REGNET_CHECK(num_trials >= 0)
      << "evaluation: trials must be >= 0, got " << num_trials;
  REGNET_CHECK(iterations_per_level >= 0)
      << "evaluation: iterations per level must be >= 0, got "
      << iterations_per_level;
  REGNET_CHECK(conventional_max_points >= 0)
      << "evaluation: conventional's point budget must be >= 0, got "
      << conventional_max_points;
  REGNET_CHECK(std::isfinite(success_threshold_pct) &&
               success_threshold_pct > 0)
      << "evaluation: success threshold must be > 0, got "
      << success_threshold_pct;
  REGNET_CHECK(width >= 0 && height >= 0 && (width == 0) == (height == 0))
      << "evaluation: size must be both 0 or both positive, got " << width
      << "x" << height;
  REGNET_CHECK(num_jobs >= 1)
      << "evaluation: jobs must be >= 1, got " << num_jobs;
  REGNET_CHECK(threads_per_method >= 1)
      << "evaluation: threads per method must be >= 1";
  REGNET_CHECK(shard_count >= 1 && shard_index >= 1 &&
               shard_index <= shard_count)
      << "evaluation: shard must be k/n with 1 <= k <= n, got " << shard_index
      << "/" << shard_count;
}

DistortionOptions EvaluationOptions::Distortion() const {
  return preset == DistortionPreset::kPaper ? DistortionOptions::Paper(seed)
                                            : DistortionOptions::Wide(seed);
}

MethodOptions EvaluationOptions::MethodOptionsForRun() const {
  MethodOptions m;
  m.mode = mode;
  m.iterations_per_level = iterations_per_level;
  m.conventional_max_points = conventional_max_points;
  m.width = width;
  m.height = height;
  m.model_path = model_path;
  m.num_threads = threads_per_method;
  return m;
}

Rigid3d TrialStart(const ImagePair& pair, const EvaluationOptions& options,
                   int trial) {
  REGNET_CHECK(trial >= 0) << "trial index must be >= 0, got " << trial;
  return DistortedPose(pair.cam1_from_cam0(), MeanValidDepth(pair.v0.depth),
                       options.Distortion(), pair.name, trial);
}

std::vector<TrialRecord> EvaluatePair(
    const ImagePair& pair, const std::string& file_label,
    const EvaluationOptions& options,
    const std::vector<RegistrationMethod*>& methods) {
  REGNET_CHECK(methods.size() == options.methods.size())
      << "evaluation of pair '" << pair.name << "': " << methods.size()
      << " method instances for " << options.methods.size() << " methods";
  REGNET_CHECK(!pair.v0.depth.empty())
      << "evaluation of pair '" << pair.name << "' of " << file_label
      << ": v0 has no depth (the reprojection error needs D0)";
  const Rigid3d gt = pair.cam1_from_cam0();

  // The same starts and initial errors for every method.
  std::vector<int> trials = {kIdentityTrial};
  std::vector<Rigid3d> starts = {Rigid3d::Identity()};
  for (int k = 0; k < options.num_trials; ++k) {
    trials.push_back(k);
    starts.push_back(TrialStart(pair, options, k));
  }
  std::vector<double> initial(starts.size());
  for (size_t i = 0; i < starts.size(); ++i) {
    initial[i] = ReprojectionErrorPercent(pair, starts[i]);
  }

  // Mono: the methods see no depth at all.
  ImagePair stripped;
  const ImagePair* input = &pair;
  if (options.mode == DepthMode::kMono) {
    stripped = pair;
    stripped.v0.depth = ImageF();
    stripped.v1.depth = ImageF();
    input = &stripped;
  }

  std::vector<TrialRecord> records;
  records.reserve(methods.size() * starts.size());
  for (size_t m = 0; m < methods.size(); ++m) {
    for (size_t i = 0; i < starts.size(); ++i) {
      TrialRecord r;
      r.method = options.methods[m];
      r.file = file_label;
      r.pair = pair.name;
      r.trial = trials[i];
      r.initial_error_pct = initial[i];
      RegistrationResult result;
      const auto t0 = std::chrono::steady_clock::now();
      try {
        result = methods[m]->Register(*input, starts[i]);
        r.termination = TerminationTypeName(result.summary.termination);
      } catch (const std::exception&) {
        // The contract says methods never throw for a pair; record it as a
        // failure.
        result = RegistrationResult();
        result.cam1_from_cam0 = starts[i];
        r.termination = "exception";
      }
      const auto t1 = std::chrono::steady_clock::now();
      r.time_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
      if (!IsFinitePose(result.cam1_from_cam0)) {
        result.cam1_from_cam0 = starts[i];
        result.depth0 = ImageF();
        r.termination = "non_finite_pose";
      }
      r.cam1_from_cam0 = result.cam1_from_cam0;
      const MotionErrors motion =
          ComputeMotionErrors(gt, result.cam1_from_cam0);
      r.rotation_error_deg = motion.rotation_deg;
      r.translation_error_deg = motion.translation_deg;
      const bool own_depth =
          options.mode == DepthMode::kMono && !result.depth0.empty();
      if (own_depth) {
        REGNET_CHECK(result.depth0.width() == pair.v0.depth.width() &&
                     result.depth0.height() == pair.v0.depth.height())
            << "method " << r.method << " returned a " << result.depth0.width()
            << "x" << result.depth0.height() << " depth for pair '" << pair.name
            << "', expected v0's " << pair.v0.depth.width() << "x"
            << pair.v0.depth.height();
      }
      r.final_error_pct = ReprojectionErrorPercent(
          pair, result.cam1_from_cam0, own_depth ? result.depth0 : ImageF());
      // DeMoN depth errors where the method predicted depth (docs/PROTOCOL.md
      // section 2; identity start only). In RGB-D mode the depth a method
      // returns is the given D0, and its "errors" would only measure the
      // translation scale.
      if (r.trial == kIdentityTrial && own_depth) {
        const double tn_gt = gt.translation.norm();
        const double tn_pred = result.cam1_from_cam0.translation.norm();
        if (tn_gt > 0 && tn_pred > 0) {
          const DepthErrors d =
              ComputeDepthErrors(pair.v0.depth, result.depth0, tn_gt, tn_pred);
          r.depth_l1_inv = d.l1_inv;
          r.depth_sc_inv = d.sc_inv;
          r.depth_l1_rel = d.l1_rel;
        }
      }
      records.push_back(std::move(r));
    }
  }
  return records;
}

int InitialErrorBin(double e) {
  // NaN (no valid pixel), +inf (a point behind v1) and > 100 go to the last
  // bin.
  if (std::isnan(e)) return kNumBins - 1;
  for (int b = 0; b < kNumBins - 1; ++b) {
    if (e < kBinEdges[b + 1]) return b;
  }
  return kNumBins - 1;
}

std::vector<ErrorBin> EmptyErrorBins() {
  std::vector<ErrorBin> bins(kNumBins);
  for (int b = 0; b < kNumBins; ++b) {
    bins[b].lo = kBinEdges[b];
    bins[b].hi = kBinEdges[b + 1];
    bins[b].count = 0;
    bins[b].success_ratio = kNaN;
  }
  return bins;
}

MeanMedian ComputeMeanMedian(std::vector<double> values) {
  MeanMedian mm{kNaN, kNaN};
  if (values.empty()) return mm;
  double sum = 0.0;
  for (double v : values) sum += v;
  mm.mean = sum / values.size();
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  mm.median =
      n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  return mm;
}

EvaluationSummary Summarize(const std::vector<TrialRecord>& records,
                            const std::vector<std::string>& methods,
                            double success_threshold_pct) {
  EvaluationSummary s;
  s.methods = methods;
  std::set<std::string> known(methods.begin(), methods.end());
  std::set<std::string> extra, files;
  for (const auto& r : records) {
    if (!known.count(r.method)) extra.insert(r.method);
    files.insert(r.file);
  }
  s.methods.insert(s.methods.end(), extra.begin(), extra.end());
  s.files.assign(files.begin(), files.end());

  struct Acc {
    std::vector<double> rot, trans, time, l1_inv, sc_inv, l1_rel;
    int trials = 0, success = 0, above_100 = 0;
    int recall[3] = {0, 0, 0};
    int bin_count[kNumBins] = {0};
    int bin_success[kNumBins] = {0};
  };
  std::map<std::string, std::map<std::string, Acc>> acc;
  for (const auto& r : records) {
    Acc& a = acc[r.method][r.file];
    a.time.push_back(r.time_ms);
    if (r.trial == kIdentityTrial) {
      a.rot.push_back(r.rotation_error_deg);
      a.trans.push_back(r.translation_error_deg);
      if (std::isfinite(r.depth_l1_inv) || std::isfinite(r.depth_sc_inv) ||
          std::isfinite(r.depth_l1_rel)) {
        a.l1_inv.push_back(r.depth_l1_inv);
        a.sc_inv.push_back(r.depth_sc_inv);
        a.l1_rel.push_back(r.depth_l1_rel);
      }
      continue;
    }
    ++a.trials;
    // NaN and inf compare false: never a success.
    const bool success = r.final_error_pct < success_threshold_pct;
    a.success += success;
    for (int k = 0; k < 3; ++k)
      a.recall[k] += r.final_error_pct < kRecallPct[k];
    const int b = InitialErrorBin(r.initial_error_pct);
    ++a.bin_count[b];
    a.bin_success[b] += success;
    if (!(r.initial_error_pct <= 100.0)) ++a.above_100;
  }
  for (const auto& m : s.methods) {
    for (const auto& f : s.files) {
      const auto mit = acc.find(m);
      if (mit == acc.end() || !mit->second.count(f)) continue;
      const Acc& a = mit->second.at(f);
      MethodFileSummary& out = s.summaries[m][f];
      out.rotation_error_deg = ComputeMeanMedian(a.rot);
      out.translation_error_deg = ComputeMeanMedian(a.trans);
      out.num_pairs = static_cast<int>(a.rot.size());
      out.num_trials = a.trials;
      out.success_ratio = Ratio(a.success, a.trials);
      out.recall_1 = Ratio(a.recall[0], a.trials);
      out.recall_2 = Ratio(a.recall[1], a.trials);
      out.recall_5 = Ratio(a.recall[2], a.trials);
      out.bins = EmptyErrorBins();
      for (int b = 0; b < kNumBins; ++b) {
        out.bins[b].count = a.bin_count[b];
        out.bins[b].success_ratio = Ratio(a.bin_success[b], a.bin_count[b]);
      }
      out.initial_above_100 = a.above_100;
      out.depth_pairs = static_cast<int>(a.l1_inv.size());
      out.depth_l1_inv = ComputeMeanMedian(a.l1_inv).mean;
      out.depth_sc_inv = ComputeMeanMedian(a.sc_inv).mean;
      out.depth_l1_rel = ComputeMeanMedian(a.l1_rel).mean;
      out.time_ms = ComputeMeanMedian(a.time);
    }
  }
  return s;
}

std::string DataFileLabel(const std::string& path) {
  fs::path p(path);
  while (!p.empty() && p.filename().empty()) p = p.parent_path();  // "dir/"
  return p.stem().string();
}

std::string HashFile(const std::string& path) {
  return "fnv1a64:" + HashFileHex(path);
}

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

EvaluationReport LoadEvaluation(const std::string& out_dir) {
  EvaluationReport report;
  json config;
  std::map<std::string, EvaluationInput> files;
  bool first = true;
  for (const auto& path : ListPairFiles(out_dir)) {
    PairFileData d = ReadPairFile(path);
    if (first) {
      config = d.config;
      report.model_path = d.model_path;
      report.model_hash = d.model_hash;
      first = false;
    } else {
      REGNET_CHECK(d.config == config)
          << path << " was written with another configuration than the other "
          << "pair files in " << out_dir << " ("
          << ConfigDifference(config, d.config) << ")";
    }
    auto it = files.find(d.file.label);
    if (it == files.end()) {
      files[d.file.label] = d.file;
    } else {
      REGNET_CHECK(it->second.hash == d.file.hash)
          << path << ": data file '" << d.file.label << "' has hash "
          << d.file.hash << " but other pairs of " << out_dir << " came from "
          << it->second.path << " with hash " << it->second.hash;
    }
    for (auto& r : d.records) report.records.push_back(std::move(r));
  }
  report.config_json = first ? "{}" : config.dump();
  for (auto& kv : files) report.files.push_back(kv.second);

  std::vector<std::string> methods;
  double threshold = kSuccessReprojectionPercent;
  if (!first) {
    methods = config.at("methods").get<std::vector<std::string>>();
    threshold = config.at("success_threshold_pct").get<double>();
  }
  std::map<std::string, size_t> method_index;
  for (size_t i = 0; i < methods.size(); ++i) method_index[methods[i]] = i;
  auto key = [&](const TrialRecord& r) {
    const auto it = method_index.find(r.method);
    return std::make_tuple(
        r.file, r.pair, it == method_index.end() ? methods.size() : it->second,
        r.method, r.trial);
  };
  std::stable_sort(report.records.begin(), report.records.end(),
                   [&](const TrialRecord& a, const TrialRecord& b) {
                     return key(a) < key(b);
                   });
  report.summary = Summarize(report.records, methods, threshold);
  return report;
}

EvaluationReport RunEvaluation(const EvaluationOptions& options,
                               const std::vector<EvaluationInput>& inputs,
                               const std::string& out_dir) {
  options.Check();
  REGNET_CHECK(!inputs.empty()) << "evaluation: no data files given";
  std::set<std::string> labels;
  for (const auto& in : inputs) {
    REGNET_CHECK(labels.insert(in.label).second)
        << "evaluation: two data files have the label '" << in.label
        << "' (file name without extension); rename one";
    REGNET_CHECK(static_cast<bool>(in.read_pair))
        << "evaluation: data file " << in.path << " has no reader";
  }
  const std::string model_hash =
      options.model_path.empty() ? "" : HashFile(options.model_path);
  const json config = ConfigJson(options, model_hash);
  const MethodFactory factory = options.method_factory
                                    ? options.method_factory
                                    : MethodFactory(CreateRegistrationMethod);
  const MethodOptions method_options = options.MethodOptionsForRun();

  // Selected (file, pair) items, then this shard's share of them.
  struct Item {
    size_t input;
    size_t pair;
  };
  std::vector<Item> items;
  size_t selected = 0;
  for (size_t f = 0; f < inputs.size(); ++f) {
    for (size_t p = 0; p < inputs[f].pair_names.size(); ++p) {
      const std::string& name = inputs[f].pair_names[p];
      if (!options.pair_glob.empty() &&
          fnmatch(options.pair_glob.c_str(), name.c_str(), 0) != 0) {
        continue;
      }
      if (static_cast<int>(selected++ % options.shard_count) ==
          options.shard_index - 1) {
        items.push_back({f, p});
      }
    }
  }

  // Resume: pairs with a file from the same configuration are skipped.
  std::vector<Item> todo;
  int skipped = 0;
  for (const Item& it : items) {
    const EvaluationInput& in = inputs[it.input];
    const std::string path =
        PairFilePath(out_dir, in.label, in.pair_names[it.pair]);
    if (!fs::exists(path)) {
      todo.push_back(it);
      continue;
    }
    const PairFileData d = ReadPairFile(path);
    REGNET_CHECK(d.config == config)
        << path << " was written by a run with another configuration (this run "
        << "vs the file: " << ConfigDifference(config, d.config)
        << "); use another output directory or remove it";
    REGNET_CHECK(d.file.hash == in.hash)
        << path << " was computed from " << d.file.path << " (" << d.file.hash
        << ") but " << in.path << " has hash " << in.hash;
    ++skipped;
  }

  // One set of method instances per thread, created on demand (at most
  // num_jobs).
  using MethodSet = std::vector<std::unique_ptr<RegistrationMethod>>;
  auto make_set = [&]() {
    MethodSet set;
    for (const auto& name : options.methods) {
      set.push_back(factory(name, method_options));
      REGNET_CHECK(set.back() != nullptr)
          << "evaluation: no method instance for '" << name << "'";
    }
    return set;
  };
  std::mutex pool_mutex;
  std::vector<MethodSet> pool;
  // Fail before any work when a method cannot be created (unknown, no model,
  // ...).
  pool.push_back(make_set());

  fs::create_directories(fs::path(out_dir) / "pairs");
  for (const auto& in : inputs) {
    fs::create_directories(fs::path(out_dir) / "pairs" /
                           EvaluationFileName(in.label));
  }
  {
    ProgressBar bar("eval", static_cast<int64_t>(todo.size()), options.quiet);
    ParallelFor(static_cast<int>(todo.size()), options.num_jobs, [&](int i) {
      const Item& it = todo[i];
      const EvaluationInput& in = inputs[it.input];
      MethodSet set;
      {
        std::lock_guard<std::mutex> lock(pool_mutex);
        if (!pool.empty()) {
          set = std::move(pool.back());
          pool.pop_back();
        }
      }
      if (set.empty()) set = make_set();
      const ImagePair pair = in.read_pair(it.pair);
      REGNET_CHECK(pair.name == in.pair_names[it.pair])
          << in.path << ": pair " << it.pair << " reads as '" << pair.name
          << "', expected '" << in.pair_names[it.pair] << "'";
      std::vector<RegistrationMethod*> methods;
      for (auto& m : set) methods.push_back(m.get());
      const std::vector<TrialRecord> records =
          EvaluatePair(pair, in.label, options, methods);
      {
        std::lock_guard<std::mutex> lock(pool_mutex);
        pool.push_back(std::move(set));
      }
      json j;
      j["config"] = config;
      j["file"] = {{"label", in.label}, {"path", in.path}, {"hash", in.hash}};
      j["model"] = {{"path", options.model_path}, {"hash", model_hash}};
      j["pair"] = pair.name;
      j["trials"] = json::array();
      for (const auto& r : records) j["trials"].push_back(TrialToJson(r));
      WriteFileAtomic(PairFilePath(out_dir, in.label, pair.name), j.dump(1));
      bar.SetMessage(pair.name);
      bar.Increment();
    });
  }

  EvaluationReport report = LoadEvaluation(out_dir);
  report.pairs_evaluated = static_cast<int>(todo.size());
  report.pairs_skipped = skipped;
  WriteEvaluationReport(report, out_dir);
  return report;
}

EvaluationReport MergeEvaluations(const std::vector<std::string>& dirs,
                                  const std::string& out_dir) {
  REGNET_CHECK(!dirs.empty()) << "eval-merge: no input directories";
  // Read everything first so a conflict leaves out_dir untouched.
  struct Source {
    std::string path;
    json content;
  };
  std::map<std::string, Source>
      by_target;  // relative pairs/<label>/<pair>.json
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
  for (const auto& kv : by_target) {
    const fs::path target = fs::path(out_dir) / kv.first;
    fs::create_directories(target.parent_path());
    WriteFileAtomic(target.string(), kv.second.content.dump(1));
  }
  EvaluationReport report = LoadEvaluation(out_dir);
  WriteEvaluationReport(report, out_dir);
  return report;
}

std::string SummaryJson(const EvaluationReport& report) {
  json j;
  j["config"] = json::parse(report.config_json);
  j["data"] = json::array();
  for (const auto& f : report.files) {
    j["data"].push_back(
        {{"label", f.label}, {"path", f.path}, {"hash", f.hash}});
  }
  j["model"] = {{"path", report.model_path}, {"hash", report.model_hash}};
  json results = json::object();
  for (const auto& m : report.summary.methods) {
    const auto mit = report.summary.summaries.find(m);
    if (mit == report.summary.summaries.end()) continue;
    for (const auto& kv : mit->second) {
      const MethodFileSummary& s = kv.second;
      json e;
      e["rotation_error_deg"] = {{"mean", Num(s.rotation_error_deg.mean)},
                                 {"median", Num(s.rotation_error_deg.median)}};
      e["translation_error_deg"] = {
          {"mean", Num(s.translation_error_deg.mean)},
          {"median", Num(s.translation_error_deg.median)}};
      e["success_ratio"] = Num(s.success_ratio);
      e["recall"] = {{"1", Num(s.recall_1)},
                     {"2", Num(s.recall_2)},
                     {"5", Num(s.recall_5)}};
      e["bins"] = json::array();
      for (const auto& b : s.bins) {
        e["bins"].push_back({{"lo", b.lo},
                             {"hi", b.hi},
                             {"count", b.count},
                             {"success_ratio", Num(b.success_ratio)}});
      }
      e["num_pairs"] = s.num_pairs;
      e["num_trials"] = s.num_trials;
      e["initial_above_100"] = s.initial_above_100;
      if (s.depth_pairs > 0) {
        e["depth_errors"] = {{"l1_inv", Num(s.depth_l1_inv)},
                             {"sc_inv", Num(s.depth_sc_inv)},
                             {"l1_rel", Num(s.depth_l1_rel)},
                             {"num_pairs", s.depth_pairs}};
      }
      results[m][kv.first] = e;
    }
  }
  j["results"] = results;
  return j.dump(2);
}

namespace {

std::string SummaryMarkdown(const EvaluationReport& report) {
  const json config = json::parse(report.config_json);
  std::ostringstream md;
  md << "# Evaluation summary\n\n";
  md << "Protocol: the suite's docs/PROTOCOL.md. Motion errors (DeMoN) from "
        "the "
        "identity start; convergence study from distorted starts, success = "
        "final "
        "reprojection error < "
     << (config.contains("success_threshold_pct")
             ? Fixed(config["success_threshold_pct"].get<double>(), 1)
             : std::string("5.0"))
     << " % of the width.\n\n";
  md << "## Run\n\n";
  md << "| field | value |\n| --- | --- |\n";
  for (const auto& f : report.files) {
    md << "| data `" << f.label << "` | `" << f.path << "` " << f.hash
       << " |\n";
  }
  md << "| model | "
     << (report.model_path.empty()
             ? std::string("(none)")
             : "`" + report.model_path + "` " + report.model_hash)
     << " |\n";
  if (config.contains("seed")) {
    md << "| seed | " << config["seed"].dump() << " |\n";
    md << "| budget | " << config["trials"].dump()
       << " distorted starts per pair "
       << "+ identity, " << config["iterations_per_level"].dump()
       << " LM iterations per pyramid level |\n";
    md << "| distortion | " << config["preset"].get<std::string>() << ": each "
       << "rotation axis uniform in +-" << config["max_rotation_deg"].dump()
       << " deg, translation norm uniform in [0, "
       << config["max_translation_ratio"].dump() << " mean(D0)] |\n";
    md << "| mode | " << config["mode"].get<std::string>() << " |\n";
    if (config.contains("conventional_max_points")) {
      const int points = config["conventional_max_points"].get<int>();
      md << "| conventional points | "
         << (points == 0 ? std::string("every pixel with depth")
                         : "at most about " + std::to_string(points) +
                               " per pyramid level")
         << " |\n";
    }
    const auto size = config["size"];
    md << "| working size | "
       << (size[0].get<int>() == 0 ? std::string("stored")
                                   : size[0].dump() + "x" + size[1].dump())
       << " |\n";
  }
  md << "| trials recorded | " << report.records.size() << " |\n\n";

  const EvaluationSummary& s = report.summary;
  for (const auto& file : s.files) {
    md << "## " << file << "\n\n";
    md << "| method | pairs | rot. err. mean (deg) | rot. err. median | "
          "transl. err. "
          "mean (deg) | transl. err. median | trials | success | recall 1 % | "
          "recall 2 % | recall 5 % | time / trial (ms, mean) |\n";
    md << "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | "
          "---: | "
          "---: | ---: |\n";
    for (const auto& m : s.methods) {
      const auto mit = s.summaries.find(m);
      if (mit == s.summaries.end() || !mit->second.count(file)) continue;
      const MethodFileSummary& e = mit->second.at(file);
      md << "| " << m << " | " << e.num_pairs << " | "
         << Fixed(e.rotation_error_deg.mean, 3) << " | "
         << Fixed(e.rotation_error_deg.median, 3) << " | "
         << Fixed(e.translation_error_deg.mean, 3) << " | "
         << Fixed(e.translation_error_deg.median, 3) << " | " << e.num_trials
         << " | " << Fixed(e.success_ratio, 3) << " | " << Fixed(e.recall_1, 3)
         << " | " << Fixed(e.recall_2, 3) << " | " << Fixed(e.recall_5, 3)
         << " | " << Fixed(e.time_ms.mean, 1) << " |\n";
    }
    md << "\nSuccess ratio per initial reprojection error bin (% of the "
          "width); "
          "each cell: ratio (trials in the bin). The last bin also holds "
          "initial "
          "errors above 100 %.\n\n";
    md << "| method |";
    for (const auto& b : EmptyErrorBins()) {
      md << " [" << Fixed(b.lo, 0) << ", " << Fixed(b.hi, 0)
         << (b.hi == 100 ? "]" : ")") << " |";
    }
    md << "\n| --- |";
    for (int b = 0; b < kNumBins; ++b) md << " ---: |";
    md << "\n";
    for (const auto& m : s.methods) {
      const auto mit = s.summaries.find(m);
      if (mit == s.summaries.end() || !mit->second.count(file)) continue;
      const MethodFileSummary& e = mit->second.at(file);
      md << "| " << m << " |";
      for (const auto& b : e.bins) {
        md << " " << Fixed(b.success_ratio, 2) << " (" << b.count << ") |";
      }
      md << "\n";
    }
    bool any_depth = false;
    for (const auto& m : s.methods) {
      const auto mit = s.summaries.find(m);
      if (mit != s.summaries.end() && mit->second.count(file) &&
          mit->second.at(file).depth_pairs > 0) {
        any_depth = true;
      }
    }
    if (any_depth) {
      md << "\nDeMoN depth errors (identity start, methods that return "
            "depth)\n\n"
            "| method | pairs | L1-inv | sc-inv | L1-rel |\n| --- | ---: | "
            "---: | "
            "---: | ---: |\n";
      for (const auto& m : s.methods) {
        const auto mit = s.summaries.find(m);
        if (mit == s.summaries.end() || !mit->second.count(file)) continue;
        const MethodFileSummary& e = mit->second.at(file);
        if (e.depth_pairs == 0) continue;
        md << "| " << m << " | " << e.depth_pairs << " | "
           << Fixed(e.depth_l1_inv, 4) << " | " << Fixed(e.depth_sc_inv, 4)
           << " | " << Fixed(e.depth_l1_rel, 4) << " |\n";
      }
    }
    md << "\n";
  }
  return md.str();
}

}  // namespace

void WriteEvaluationReport(const EvaluationReport& report,
                           const std::string& out_dir) {
  fs::create_directories(out_dir);
  const fs::path dir(out_dir);

  json rj;
  rj["config"] = json::parse(report.config_json);
  rj["data"] = json::array();
  for (const auto& f : report.files) {
    rj["data"].push_back(
        {{"label", f.label}, {"path", f.path}, {"hash", f.hash}});
  }
  rj["model"] = {{"path", report.model_path}, {"hash", report.model_hash}};
  rj["trials"] = json::array();
  for (const auto& r : report.records) rj["trials"].push_back(TrialToJson(r));
  WriteFileAtomic((dir / "report.json").string(), rj.dump(1));
  WriteFileAtomic((dir / "summary.json").string(), SummaryJson(report));
  WriteFileAtomic((dir / "summary.md").string(), SummaryMarkdown(report));

  double threshold = kSuccessReprojectionPercent;
  {
    const json config = json::parse(report.config_json);
    if (config.contains("success_threshold_pct")) {
      threshold = config["success_threshold_pct"].get<double>();
    }
  }
  std::ostringstream trials;
  trials << "file,pair,method,trial,initial_error_pct,final_error_pct,"
            "rotation_error_deg,translation_error_deg,time_ms,termination,"
            "success\n";
  for (const auto& r : report.records) {
    trials << CsvField(r.file) << "," << CsvField(r.pair) << ","
           << CsvField(r.method) << "," << TrialName(r.trial) << ","
           << CsvNum(r.initial_error_pct) << "," << CsvNum(r.final_error_pct)
           << "," << CsvNum(r.rotation_error_deg) << ","
           << CsvNum(r.translation_error_deg) << "," << CsvNum(r.time_ms) << ","
           << r.termination << ","
           << (r.trial == kIdentityTrial
                   ? ""
                   : (r.final_error_pct < threshold ? "1" : "0"))
           << "\n";
  }
  WriteFileAtomic((dir / "trials.csv").string(), trials.str());

  // Cumulative distributions of the distorted trials' final errors per file and
  // method, and of their initial errors (identical for every method) as
  // "initial". fraction = rank / trials, so non-finite errors (omitted) keep
  // the curve < 1.
  std::ostringstream cdf;
  cdf << "file,curve,error_pct,fraction\n";
  for (const auto& file : report.summary.files) {
    std::map<std::string, std::vector<double>> curves;
    std::vector<std::string> order;
    std::string initial_from;
    for (const auto& r : report.records) {
      if (r.file != file || r.trial == kIdentityTrial) continue;
      if (initial_from.empty()) initial_from = r.method;
      if (r.method == initial_from)
        curves["\x01initial"].push_back(r.initial_error_pct);
      if (!curves.count(r.method)) order.push_back(r.method);
      curves[r.method].push_back(r.final_error_pct);
    }
    if (order.empty()) continue;
    order.insert(order.begin(), "\x01initial");
    for (const auto& name : order) {
      std::vector<double> v = curves[name];
      std::sort(v.begin(), v.end());
      const std::string label = name == "\x01initial" ? "initial" : name;
      for (size_t i = 0; i < v.size(); ++i) {
        if (!std::isfinite(v[i])) break;
        cdf << CsvField(file) << "," << CsvField(label) << "," << CsvNum(v[i])
            << "," << CsvNum(static_cast<double>(i + 1) / v.size()) << "\n";
      }
    }
  }
  WriteFileAtomic((dir / "cdf.csv").string(), cdf.str());

  std::ostringstream bins;
  bins << "file,method,lo,hi,count,success_ratio\n";
  for (const auto& file : report.summary.files) {
    for (const auto& m : report.summary.methods) {
      const auto mit = report.summary.summaries.find(m);
      if (mit == report.summary.summaries.end() || !mit->second.count(file)) {
        continue;
      }
      for (const auto& b : mit->second.at(file).bins) {
        bins << CsvField(file) << "," << CsvField(m) << "," << CsvNum(b.lo)
             << "," << CsvNum(b.hi) << "," << b.count << ","
             << CsvNum(b.success_ratio) << "\n";
      }
    }
  }
  WriteFileAtomic((dir / "success_by_bin.csv").string(), bins.str());
}

}  // namespace regnet
