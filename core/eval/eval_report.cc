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

// The methods' summaries on `file` that exist, in method order.
std::vector<std::pair<std::string, const MethodFileSummary*>> FileSummaries(
    const EvaluationSummary& s, const std::string& file) {
  std::vector<std::pair<std::string, const MethodFileSummary*>> out;
  for (const auto& m : s.methods) {
    const MethodFileSummary* e = FindSummary(s, m, file);
    if (e) out.emplace_back(m, e);
  }
  return out;
}

// The header and alignment of a table whose first `text_columns` columns are
// text and the others numbers.
SummaryTable TableWithHeader(std::vector<std::string> header,
                             size_t text_columns) {
  SummaryTable t;
  t.numeric.assign(header.size(), true);
  for (size_t c = 0; c < text_columns && c < header.size(); ++c)
    t.numeric[c] = false;
  t.header = std::move(header);
  return t;
}

// The methods' motion errors, success, recall, verdict and time on one data
// file.
SummaryTable MethodsTable(const EvaluationSummary& s, const std::string& file) {
  SummaryTable t = TableWithHeader(
      {"method", "pairs", "rot. err. mean (deg)", "rot. err. median",
       "transl. err. mean (deg)", "transl. err. median", "trials", "success",
       "recall 1 %", "recall 2 %", "recall 5 %", "trusted", "verdict precision",
       "verdict recall", "time / trial (ms, mean)"},
      1);
  for (const auto& [m, e] : FileSummaries(s, file)) {
    t.rows.push_back(
        {m, std::to_string(e->num_pairs), Fixed(e->rotation_error_deg.mean, 3),
         Fixed(e->rotation_error_deg.median, 3),
         Fixed(e->translation_error_deg.mean, 3),
         Fixed(e->translation_error_deg.median, 3),
         std::to_string(e->num_trials), Fixed(e->success_ratio, 3),
         Fixed(e->recall_1, 3), Fixed(e->recall_2, 3), Fixed(e->recall_5, 3),
         std::to_string(e->num_trusted), Fixed(e->verdict_precision, 3),
         Fixed(e->verdict_recall, 3), Fixed(e->time_ms.mean, 1)});
  }
  return t;
}

// The methods' success ratio per initial-error bin on one data file.
SummaryTable BinsTable(const EvaluationSummary& s, const std::string& file) {
  std::vector<std::string> header = {"method"};
  for (const auto& b : EmptyErrorBins()) {
    header.push_back("[" + Fixed(b.lo, 0) + ", " + Fixed(b.hi, 0) +
                     (b.hi == 100 ? "]" : ")"));
  }
  SummaryTable t = TableWithHeader(std::move(header), 1);
  t.caption =
      "Success ratio per initial reprojection error bin (% of the width); "
      "each cell: ratio (trials in the bin). The last bin also holds initial "
      "errors above 100 %.";
  for (const auto& [m, e] : FileSummaries(s, file)) {
    std::vector<std::string> row = {m};
    for (const auto& b : e->bins) {
      row.push_back(Fixed(b.success_ratio, 2) + " (" + std::to_string(b.count) +
                    ")");
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

// DeMoN depth errors of the methods that returned depth, one row per
// (method, summary) in `rows` (methods without depth are left out): the
// refined depth and the depth that entered the refinement.
SummaryTable DepthErrorTable(
    const std::vector<std::pair<std::string, const MethodFileSummary*>>& rows,
    const std::string& caption) {
  SummaryTable t =
      TableWithHeader({"method", "pairs", "L1-inv", "sc-inv", "L1-rel",
                       "initial L1-inv", "initial sc-inv", "initial L1-rel"},
                      1);
  t.caption = caption;
  for (const auto& [m, e] : rows) {
    if (e->depth_pairs == 0) continue;
    t.rows.push_back(
        {m, std::to_string(e->depth_pairs), Fixed(e->depth_l1_inv, 4),
         Fixed(e->depth_sc_inv, 4), Fixed(e->depth_l1_rel, 4),
         Fixed(e->initial_depth_l1_inv, 4), Fixed(e->initial_depth_sc_inv, 4),
         Fixed(e->initial_depth_l1_rel, 4)});
  }
  return t;
}

constexpr char kDepthCaption[] =
    "DeMoN depth errors (identity start, methods that return depth) of the "
    "refined depth and of the depth that entered the refinement (initial; "
    "both at the scale of the final translation)";

// The depth errors on one data file (no rows when no method returned depth).
SummaryTable DepthTable(const EvaluationSummary& s, const std::string& file) {
  return DepthErrorTable(FileSummaries(s, file), kDepthCaption);
}

// The relative pose error of the methods' chained trajectories on one data
// file (no rows when it is no sequence).
SummaryTable TrajectoryTable(const EvaluationSummary& s,
                             const std::string& file) {
  SummaryTable t = TableWithHeader(
      {"method", "frames", "RPE transl. RMSE (m)", "RPE rot. RMSE (deg)"}, 1);
  t.caption =
      "Relative pose error (TUM RGB-D benchmark, docs/PROTOCOL.md section 6) "
      "of the trajectory chained from the identity starts' pair motions, "
      "against the ground truth, at a delta of 1 frame";
  for (const auto& [m, e] : FileSummaries(s, file)) {
    if (e->trajectory_frames == 0) continue;
    t.rows.push_back({m, std::to_string(e->trajectory_frames),
                      Fixed(e->trajectory_rpe.translation_rmse, 4),
                      Fixed(e->trajectory_rpe.rotation_rmse_deg, 3)});
  }
  return t;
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

SummaryTable RunTable(const EvaluationReport& report) {
  const json config = json::parse(report.config_json);
  SummaryTable t = TableWithHeader({"field", "value"}, 2);
  auto row = [&](std::string field, std::string value) {
    t.rows.push_back({std::move(field), std::move(value)});
  };
  for (const auto& f : report.files) {
    row("data `" + f.label + "`", "`" + f.path + "` " + f.hash);
  }
  row("model", report.model_path.empty()
                   ? std::string("(none)")
                   : "`" + report.model_path + "` " + report.model_hash);
  if (config.contains("seed")) {
    row("seed", config["seed"].dump());
    row("budget", config["trials"].dump() +
                      " distorted starts per pair + identity, " +
                      config["iterations_per_level"].dump() +
                      " LM iterations per pyramid level");
    row("distortion", config["preset"].get<std::string>() +
                          ": each rotation axis uniform in +-" +
                          config["max_rotation_deg"].dump() +
                          " deg, translation norm uniform in [0, " +
                          config["max_translation_ratio"].dump() +
                          " mean(D0)]");
    row("mode", config["mode"].get<std::string>());
    if (config.contains("conventional_max_points")) {
      const int points = config["conventional_max_points"].get<int>();
      row("conventional points",
          points == 0 ? std::string("every pixel with depth")
                      : "at most about " + std::to_string(points) +
                            " per pyramid level");
    }
    const auto size = config["size"];
    row("working size", size[0].get<int>() == 0
                            ? std::string("stored")
                            : size[0].dump() + "x" + size[1].dump());
  }
  row("trials recorded", std::to_string(report.records.size()));
  return t;
}

std::vector<SummaryTable> FileTables(const EvaluationReport& report,
                                     const std::string& file) {
  std::vector<SummaryTable> tables = {MethodsTable(report.summary, file),
                                      BinsTable(report.summary, file)};
  for (SummaryTable t : {DepthTable(report.summary, file),
                         TrajectoryTable(report.summary, file)}) {
    if (!t.rows.empty()) tables.push_back(std::move(t));
  }
  return tables;
}

SummaryTable PooledDepthTable(const EvaluationReport& report) {
  std::vector<std::pair<std::string, const MethodFileSummary*>> rows;
  for (const auto& m : report.summary.methods) {
    const auto it = report.summary.pooled.find(m);
    if (it != report.summary.pooled.end()) rows.emplace_back(m, &it->second);
  }
  return DepthErrorTable(
      rows, std::string(kDepthCaption) +
                ", pooled over the pairs of every data file (each pair "
                "weighs the same)");
}

std::string SummaryProtocolText(const EvaluationReport& report) {
  return "Protocol: the suite's docs/PROTOCOL.md. Motion errors (DeMoN) from "
         "the identity start; convergence study from distorted starts, "
         "success = final reprojection error < " +
         Fixed(SuccessThreshold(json::parse(report.config_json)), 1) +
         " % of the width.";
}

std::string MarkdownTable(const SummaryTable& table) {
  std::ostringstream md;
  if (!table.caption.empty()) md << "\n" << table.caption << "\n\n";
  auto line = [&](const std::vector<std::string>& cells) {
    md << "|";
    for (const auto& c : cells) md << " " << c << " |";
    md << "\n";
  };
  line(table.header);
  std::vector<std::string> rule;
  for (bool numeric : table.numeric) rule.push_back(numeric ? "---:" : "---");
  line(rule);
  for (const auto& row : table.rows) line(row);
  return md.str();
}

std::string SummaryMarkdown(const EvaluationReport& report) {
  std::ostringstream md;
  md << "# Evaluation summary\n\n" << SummaryProtocolText(report) << "\n\n";
  md << "## Run\n\n" << MarkdownTable(RunTable(report)) << "\n";
  for (const auto& file : report.summary.files) {
    md << "## " << file << "\n\n";
    for (const SummaryTable& t : FileTables(report, file))
      md << MarkdownTable(t);
    md << "\n";
  }
  const SummaryTable pooled = PooledDepthTable(report);
  if (!pooled.rows.empty()) {
    md << "## " << kPooledSection << "\n" << MarkdownTable(pooled) << "\n";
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
