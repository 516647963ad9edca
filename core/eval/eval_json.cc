#include "core/eval/eval_json.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <tuple>

#include "core/eval/metrics.h"
#include "core/util/check.h"

namespace regnet {
using nlohmann::json;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A pose as the fields "R" (rows) and "t" of `j`.
void AddPoseJson(const Rigid3d& t, json* j) {
  json rot = json::array();
  for (int i = 0; i < 3; ++i) {
    rot.push_back({t.rotation(i, 0), t.rotation(i, 1), t.rotation(i, 2)});
  }
  (*j)["R"] = rot;
  (*j)["t"] = {t.translation.x(), t.translation.y(), t.translation.z()};
}

// n numbers of a JSON list.
void NumbersFromJson(const json& list, int n, const char* what, double* out) {
  REGNET_CHECK(list.is_array() && list.size() == static_cast<size_t>(n))
      << "\"" << what << "\" must be a list of " << n << " numbers, got "
      << list.dump();
  for (int i = 0; i < n; ++i) {
    REGNET_CHECK(list[i].is_number())
        << "\"" << what << "\" holds " << list[i].dump() << ", not a number";
    out[i] = list[i].get<double>();
  }
}

Rigid3d PoseFromJson(const json& j) {
  Rigid3d t;
  const json& rot = JsonMember(j, "R");
  REGNET_CHECK(rot.is_array() && rot.size() == 3)
      << "\"R\" must be a list of 3 rows, got " << rot.dump();
  for (int i = 0; i < 3; ++i) {
    double row[3];
    NumbersFromJson(rot[i], 3, "R", row);
    for (int k = 0; k < 3; ++k) t.rotation(i, k) = row[k];
  }
  double tr[3];
  NumbersFromJson(JsonMember(j, "t"), 3, "t", tr);
  t.translation = Eigen::Vector3d(tr[0], tr[1], tr[2]);
  return t;
}

// "identity" or a start index 0..2^31-2.
int TrialIndexFromJson(const json& trial) {
  if (trial.is_string()) {
    REGNET_CHECK(trial.get<std::string>() == "identity")
        << "trial must be \"identity\" or an index, got " << trial.dump();
    return kIdentityTrial;
  }
  REGNET_CHECK(trial.is_number_integer() && trial.get<int64_t>() >= 0 &&
               trial.get<int64_t>() < std::numeric_limits<int>::max())
      << "trial must be \"identity\" or an index, got " << trial.dump();
  return static_cast<int>(trial.get<int64_t>());
}

json DataFileJson(const EvaluationInput& f) {
  return {{"label", f.label}, {"path", f.path}, {"hash", f.hash}};
}

// The parts report.json and summary.json share: configuration, data files
// and model.
json ReportHeaderJson(const EvaluationReport& report) {
  json j;
  j["config"] = json::parse(report.config_json);
  j["data"] = json::array();
  for (const auto& f : report.files) j["data"].push_back(DataFileJson(f));
  j["model"] = {{"path", report.model_path}, {"hash", report.model_hash}};
  return j;
}

// Sorts records by file, pair, method (in `methods` order, unknown methods
// last by name) and trial.
void SortRecords(const std::vector<std::string>& methods,
                 std::vector<TrialRecord>* records) {
  std::map<std::string, size_t> method_index;
  for (size_t i = 0; i < methods.size(); ++i) method_index[methods[i]] = i;
  auto key = [&](const TrialRecord& r) {
    const auto it = method_index.find(r.method);
    return std::make_tuple(
        r.file, r.pair, it == method_index.end() ? methods.size() : it->second,
        r.method, r.trial);
  };
  std::stable_sort(records->begin(), records->end(),
                   [&](const TrialRecord& a, const TrialRecord& b) {
                     return key(a) < key(b);
                   });
}

}  // namespace

json JsonNumber(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

double JsonNumberAt(const json& j, const char* key, double if_null) {
  const json& v = JsonMember(j, key);
  if (v.is_null()) return if_null;
  REGNET_CHECK(v.is_number())
      << "\"" << key << "\" must be a number or null, got " << v.dump();
  return v.get<double>();
}

const json& JsonMember(const json& j, const char* key) {
  REGNET_CHECK(j.is_object())
      << "expected an object holding \"" << key << "\", got " << j.type_name();
  const auto it = j.find(key);
  REGNET_CHECK(it != j.end()) << "\"" << key << "\" missing";
  return *it;
}

std::string JsonString(const json& j, const char* key) {
  const json& v = JsonMember(j, key);
  REGNET_CHECK(v.is_string())
      << "\"" << key << "\" must be a string, got " << v.dump();
  return v.get<std::string>();
}

namespace {

// A trial's DeMoN depth errors under `key`, unless all three are undefined.
void AddTrialDepthJson(const char* key, double l1_inv, double sc_inv,
                       double l1_rel, json* j) {
  if (!std::isfinite(l1_inv) && !std::isfinite(sc_inv) &&
      !std::isfinite(l1_rel))
    return;
  (*j)[key] = {{"l1_inv", JsonNumber(l1_inv)},
               {"sc_inv", JsonNumber(sc_inv)},
               {"l1_rel", JsonNumber(l1_rel)}};
}

// Reads AddTrialDepthJson's errors back when `key` is present.
void ReadTrialDepthJson(const json& j, const char* key, double* l1_inv,
                        double* sc_inv, double* l1_rel) {
  if (!j.contains(key)) return;
  const json& d = j.at(key);
  *l1_inv = JsonNumberAt(d, "l1_inv", kNaN);
  *sc_inv = JsonNumberAt(d, "sc_inv", kNaN);
  *l1_rel = JsonNumberAt(d, "l1_rel", kNaN);
}

// A summary's mean depth errors over `num_pairs` pairs under `key` (none
// without pairs).
void AddSummaryDepthJson(const char* key, int num_pairs, double l1_inv,
                         double sc_inv, double l1_rel, json* e) {
  if (num_pairs <= 0) return;
  (*e)[key] = {{"l1_inv", JsonNumber(l1_inv)},
               {"sc_inv", JsonNumber(sc_inv)},
               {"l1_rel", JsonNumber(l1_rel)},
               {"num_pairs", num_pairs}};
}

// The refined and the initial depth errors of a summary.
void AddSummaryDepthErrors(const MethodFileSummary& s, json* e) {
  AddSummaryDepthJson("depth_errors", s.depth_pairs, s.depth_l1_inv,
                      s.depth_sc_inv, s.depth_l1_rel, e);
  AddSummaryDepthJson("initial_depth_errors", s.initial_depth_pairs,
                      s.initial_depth_l1_inv, s.initial_depth_sc_inv,
                      s.initial_depth_l1_rel, e);
}

}  // namespace

json TrialToJson(const TrialRecord& r) {
  json j;
  j["method"] = r.method;
  j["file"] = r.file;
  j["pair"] = r.pair;
  j["trial"] = r.trial == kIdentityTrial ? json("identity") : json(r.trial);
  j["initial_error_pct"] = JsonNumber(r.initial_error_pct);
  j["final_error_pct"] = JsonNumber(r.final_error_pct);
  j["rotation_error_deg"] = JsonNumber(r.rotation_error_deg);
  j["translation_error_deg"] = JsonNumber(r.translation_error_deg);
  j["time_ms"] = JsonNumber(r.time_ms);
  j["termination"] = r.termination;
  if (!r.kept_stage.empty()) j["kept_stage"] = r.kept_stage;
  AddTrialDepthJson("depth_errors", r.depth_l1_inv, r.depth_sc_inv,
                    r.depth_l1_rel, &j);
  AddTrialDepthJson("initial_depth_errors", r.initial_depth_l1_inv,
                    r.initial_depth_sc_inv, r.initial_depth_l1_rel, &j);
  AddPoseJson(r.cam1_from_cam0, &j);
  if (r.gt_cam1_from_cam0) {
    json gt;
    AddPoseJson(*r.gt_cam1_from_cam0, &gt);
    j["gt"] = gt;
  }
  return j;
}

TrialRecord TrialFromJson(const json& j) {
  TrialRecord r;
  r.method = JsonString(j, "method");
  r.file = JsonString(j, "file");
  r.pair = JsonString(j, "pair");
  r.trial = TrialIndexFromJson(JsonMember(j, "trial"));
  r.initial_error_pct = JsonNumberAt(j, "initial_error_pct", kInf);
  r.final_error_pct = JsonNumberAt(j, "final_error_pct", kInf);
  r.rotation_error_deg = JsonNumberAt(j, "rotation_error_deg", kNaN);
  r.translation_error_deg = JsonNumberAt(j, "translation_error_deg", kNaN);
  r.time_ms = JsonNumberAt(j, "time_ms", kNaN);
  r.termination = JsonString(j, "termination");
  if (j.contains("kept_stage")) r.kept_stage = JsonString(j, "kept_stage");
  ReadTrialDepthJson(j, "depth_errors", &r.depth_l1_inv, &r.depth_sc_inv,
                     &r.depth_l1_rel);
  ReadTrialDepthJson(j, "initial_depth_errors", &r.initial_depth_l1_inv,
                     &r.initial_depth_sc_inv, &r.initial_depth_l1_rel);
  r.cam1_from_cam0 = PoseFromJson(j);
  if (j.contains("gt")) r.gt_cam1_from_cam0 = PoseFromJson(j["gt"]);
  return r;
}

json SummaryToJson(const MethodFileSummary& s) {
  json e;
  e["rotation_error_deg"] = {
      {"mean", JsonNumber(s.rotation_error_deg.mean)},
      {"median", JsonNumber(s.rotation_error_deg.median)}};
  e["translation_error_deg"] = {
      {"mean", JsonNumber(s.translation_error_deg.mean)},
      {"median", JsonNumber(s.translation_error_deg.median)}};
  e["success_ratio"] = JsonNumber(s.success_ratio);
  e["recall"] = {{"1", JsonNumber(s.recall_1)},
                 {"2", JsonNumber(s.recall_2)},
                 {"5", JsonNumber(s.recall_5)}};
  e["verdict"] = {{"trusted", s.num_trusted},
                  {"precision", JsonNumber(s.verdict_precision)},
                  {"recall", JsonNumber(s.verdict_recall)}};
  e["bins"] = json::array();
  for (const auto& b : s.bins) {
    e["bins"].push_back({{"lo", b.lo},
                         {"hi", b.hi},
                         {"count", b.count},
                         {"success_ratio", JsonNumber(b.success_ratio)}});
  }
  e["num_pairs"] = s.num_pairs;
  e["num_trials"] = s.num_trials;
  e["initial_above_100"] = s.initial_above_100;
  AddSummaryDepthErrors(s, &e);
  if (s.trajectory_frames > 0) {
    const RelativePoseError& rpe = s.trajectory_rpe;
    e["trajectory"] = {
        {"frames", s.trajectory_frames},
        {"rpe",
         {{"delta_frames", rpe.delta},
          {"num_pairs", rpe.num_pairs},
          {"translation_rmse_m", JsonNumber(rpe.translation_rmse)},
          {"rotation_rmse_deg", JsonNumber(rpe.rotation_rmse_deg)}}}};
  }
  return e;
}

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

std::string ReportJson(const EvaluationReport& report) {
  json j = ReportHeaderJson(report);
  j["trials"] = json::array();
  for (const auto& r : report.records) j["trials"].push_back(TrialToJson(r));
  return j.dump(1);
}

std::string SummaryJson(const EvaluationReport& report) {
  json j = ReportHeaderJson(report);
  json results = json::object();
  for (const auto& m : report.summary.methods) {
    const auto mit = report.summary.summaries.find(m);
    if (mit == report.summary.summaries.end()) continue;
    for (const auto& kv : mit->second) {
      results[m][kv.first] = SummaryToJson(kv.second);
    }
  }
  j["results"] = results;
  // The depth errors over every file's pairs together, for the methods that
  // returned depth.
  json pooled = json::object();
  for (const auto& [m, p] : report.summary.pooled) {
    json e = json::object();
    AddSummaryDepthErrors(p, &e);
    if (!e.empty()) pooled[m] = e;
  }
  if (!pooled.empty()) j["pooled_depth_errors"] = pooled;
  return j.dump(2);
}

EvaluationReport LoadEvaluation(const std::string& out_dir) {
  EvaluationReport report;
  json config;
  std::map<std::string, EvaluationInput> files;
  bool first = true;
  for (const auto& path : ListPairFiles(out_dir)) {
    PairFile d = ReadPairFile(path);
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
  SortRecords(methods, &report.records);
  report.summary = Summarize(report.records, methods, threshold);
  return report;
}

}  // namespace regnet
