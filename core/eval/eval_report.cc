#include "core/eval/eval_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "core/eval/eval_json.h"
#include "core/eval/metrics.h"
#include "core/util/file_util.h"

namespace regnet {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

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

// The success threshold of the report's configuration (the protocol's 5 %
// when it names none).
double SuccessThreshold(const json& config) {
  return config.contains("success_threshold_pct")
             ? config["success_threshold_pct"].get<double>()
             : kSuccessReprojectionPercent;
}

// The summary of method `m` on `file`, or null when it has none.
const MethodFileSummary* FindSummary(const EvaluationSummary& s,
                                     const std::string& m,
                                     const std::string& file) {
  const auto mit = s.summaries.find(m);
  if (mit == s.summaries.end() || !mit->second.count(file)) return nullptr;
  return &mit->second.at(file);
}

// summary.md's "Run" table: data files, model and the configuration.
void RunMarkdown(const EvaluationReport& report, const json& config,
                 std::ostringstream& md) {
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
       << " distorted starts per pair + identity, "
       << config["iterations_per_level"].dump()
       << " LM iterations per pyramid level |\n";
    md << "| distortion | " << config["preset"].get<std::string>()
       << ": each rotation axis uniform in +-"
       << config["max_rotation_deg"].dump()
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
}

// The methods' motion errors, success, recall, verdict and time on one data
// file.
void MethodsMarkdown(const EvaluationSummary& s, const std::string& file,
                     std::ostringstream& md) {
  md << "| method | pairs | rot. err. mean (deg) | rot. err. median | transl. "
        "err. mean (deg) | transl. err. median | trials | success | recall 1 "
        "% | recall 2 % | recall 5 % | trusted | verdict precision | verdict "
        "recall | time / trial (ms, mean) |\n";
  md << "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
        "| ---: | ---: | ---: | ---: | ---: |\n";
  for (const auto& m : s.methods) {
    const MethodFileSummary* e = FindSummary(s, m, file);
    if (!e) continue;
    md << "| " << m << " | " << e->num_pairs << " | "
       << Fixed(e->rotation_error_deg.mean, 3) << " | "
       << Fixed(e->rotation_error_deg.median, 3) << " | "
       << Fixed(e->translation_error_deg.mean, 3) << " | "
       << Fixed(e->translation_error_deg.median, 3) << " | " << e->num_trials
       << " | " << Fixed(e->success_ratio, 3) << " | " << Fixed(e->recall_1, 3)
       << " | " << Fixed(e->recall_2, 3) << " | " << Fixed(e->recall_5, 3)
       << " | " << e->num_trusted << " | " << Fixed(e->verdict_precision, 3)
       << " | " << Fixed(e->verdict_recall, 3) << " | "
       << Fixed(e->time_ms.mean, 1) << " |\n";
  }
}

// The methods' success ratio per initial-error bin on one data file.
void BinsMarkdown(const EvaluationSummary& s, const std::string& file,
                  std::ostringstream& md) {
  md << "\nSuccess ratio per initial reprojection error bin (% of the width); "
        "each cell: ratio (trials in the bin). The last bin also holds initial "
        "errors above 100 %.\n\n";
  md << "| method |";
  const std::vector<ErrorBin> bins = EmptyErrorBins();
  for (const auto& b : bins) {
    md << " [" << Fixed(b.lo, 0) << ", " << Fixed(b.hi, 0)
       << (b.hi == 100 ? "]" : ")") << " |";
  }
  md << "\n| --- |";
  for (size_t b = 0; b < bins.size(); ++b) md << " ---: |";
  md << "\n";
  for (const auto& m : s.methods) {
    const MethodFileSummary* e = FindSummary(s, m, file);
    if (!e) continue;
    md << "| " << m << " |";
    for (const auto& b : e->bins) {
      md << " " << Fixed(b.success_ratio, 2) << " (" << b.count << ") |";
    }
    md << "\n";
  }
}

// DeMoN depth errors of the methods that returned depth on one data file
// (nothing when none did).
void DepthMarkdown(const EvaluationSummary& s, const std::string& file,
                   std::ostringstream& md) {
  bool any_depth = false;
  for (const auto& m : s.methods) {
    const MethodFileSummary* e = FindSummary(s, m, file);
    if (e && e->depth_pairs > 0) any_depth = true;
  }
  if (!any_depth) return;
  md << "\nDeMoN depth errors (identity start, methods that return depth)\n\n"
        "| method | pairs | L1-inv | sc-inv | L1-rel |\n"
        "| --- | ---: | ---: | ---: | ---: |\n";
  for (const auto& m : s.methods) {
    const MethodFileSummary* e = FindSummary(s, m, file);
    if (!e || e->depth_pairs == 0) continue;
    md << "| " << m << " | " << e->depth_pairs << " | "
       << Fixed(e->depth_l1_inv, 4) << " | " << Fixed(e->depth_sc_inv, 4)
       << " | " << Fixed(e->depth_l1_rel, 4) << " |\n";
  }
}

// One file's cumulative distributions: the distorted trials' initial errors
// (identical for every method, taken from the first) as "initial", then each
// method's final errors. fraction = rank / trials, so non-finite errors
// (omitted) keep the curve < 1.
void FileCdfCsv(const EvaluationReport& report, const std::string& file,
                std::ostringstream& cdf) {
  const std::string kInitial = "\x01initial";
  std::map<std::string, std::vector<double>> curves;
  std::vector<std::string> order;
  std::string initial_from;
  for (const auto& r : report.records) {
    if (r.file != file || r.trial == kIdentityTrial) continue;
    if (initial_from.empty()) initial_from = r.method;
    if (r.method == initial_from)
      curves[kInitial].push_back(r.initial_error_pct);
    if (!curves.count(r.method)) order.push_back(r.method);
    curves[r.method].push_back(r.final_error_pct);
  }
  if (order.empty()) return;
  order.insert(order.begin(), kInitial);
  for (const auto& name : order) {
    std::vector<double> v = curves[name];
    std::sort(v.begin(), v.end());
    const std::string label = name == kInitial ? "initial" : name;
    for (size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) break;
      cdf << CsvField(file) << "," << CsvField(label) << "," << CsvNum(v[i])
          << "," << CsvNum(static_cast<double>(i + 1) / v.size()) << "\n";
    }
  }
}

}  // namespace

std::string SummaryMarkdown(const EvaluationReport& report) {
  const json config = json::parse(report.config_json);
  std::ostringstream md;
  md << "# Evaluation summary\n\n";
  md << "Protocol: the suite's docs/PROTOCOL.md. Motion errors (DeMoN) "
        "from the identity start; convergence study from distorted starts, "
        "success = final reprojection error < "
     << Fixed(SuccessThreshold(config), 1) << " % of the width.\n\n";
  RunMarkdown(report, config, md);
  for (const auto& file : report.summary.files) {
    md << "## " << file << "\n\n";
    MethodsMarkdown(report.summary, file, md);
    BinsMarkdown(report.summary, file, md);
    DepthMarkdown(report.summary, file, md);
    md << "\n";
  }
  return md.str();
}

std::string TrialsCsv(const EvaluationReport& report) {
  const double threshold = SuccessThreshold(json::parse(report.config_json));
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
  return trials.str();
}

std::string CdfCsv(const EvaluationReport& report) {
  std::ostringstream cdf;
  cdf << "file,curve,error_pct,fraction\n";
  for (const auto& file : report.summary.files) FileCdfCsv(report, file, cdf);
  return cdf.str();
}

std::string SuccessByBinCsv(const EvaluationReport& report) {
  std::ostringstream bins;
  bins << "file,method,lo,hi,count,success_ratio\n";
  for (const auto& file : report.summary.files) {
    for (const auto& m : report.summary.methods) {
      const MethodFileSummary* e = FindSummary(report.summary, m, file);
      if (!e) continue;
      for (const auto& b : e->bins) {
        bins << CsvField(file) << "," << CsvField(m) << "," << CsvNum(b.lo)
             << "," << CsvNum(b.hi) << "," << b.count << ","
             << CsvNum(b.success_ratio) << "\n";
      }
    }
  }
  return bins.str();
}

void WriteEvaluationReport(const EvaluationReport& report,
                           const std::string& out_dir) {
  fs::create_directories(out_dir);
  const fs::path dir(out_dir);
  WriteFileAtomic((dir / "report.json").string(), ReportJson(report));
  WriteFileAtomic((dir / "summary.json").string(), SummaryJson(report));
  WriteFileAtomic((dir / "summary.md").string(), SummaryMarkdown(report));
  WriteFileAtomic((dir / "trials.csv").string(), TrialsCsv(report));
  WriteFileAtomic((dir / "cdf.csv").string(), CdfCsv(report));
  WriteFileAtomic((dir / "success_by_bin.csv").string(),
                  SuccessByBinCsv(report));
}

}  // namespace regnet
