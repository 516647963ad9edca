#pragma once

// report.html: one self-contained page of an evaluation directory (no network
// access, no scripts): the run's configuration and the summary tables of
// summary.md (the same SummaryTable cells, core/eval/eval_report.h), and the
// charts and qualitative figures the tools drew, embedded as PNG data: URIs.

#include <map>
#include <string>
#include <vector>

#include "core/eval/eval_report.h"

namespace regnet {

// A PNG file shown in the page, with its caption.
struct ReportImage {
  std::string caption;
  // Read and embedded when the page is made.
  std::string png_path;
};

// What the page shows besides the report's tables.
struct HtmlReportContent {
  // Per data file label: the charts (cumulative distribution, success per
  // bin) and the qualitative figures of a few pairs, in order.
  std::map<std::string, std::vector<ReportImage>> charts;
  std::map<std::string, std::vector<ReportImage>> figures;
  // Sentences shown under the title, e.g. why charts are missing.
  std::vector<std::string> notes;
};

// The page's HTML. Every text from the report (labels, paths, method and pair
// names) is escaped. Throws regnet::Error when an image cannot be read.
std::string ReportHtml(const EvaluationReport& report,
                       const HtmlReportContent& content);

// Writes out_dir/report.html atomically and returns its path.
std::string WriteReportHtml(const EvaluationReport& report,
                            const HtmlReportContent& content,
                            const std::string& out_dir);

}  // namespace regnet
