#include "core/eval/eval_html.h"

#include <filesystem>
#include <sstream>

#include "core/util/file_util.h"
#include "core/util/string_util.h"

namespace regnet {
namespace fs = std::filesystem;

namespace {

// Light, print-friendly styling; the page loads nothing else.
constexpr char kStyle[] = R"(
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1400px;
       padding: 0 1em; color: #222; background: #fff; }
h1 { font-size: 1.6em; } h2 { margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; }
th { background: #f0f0f0; } td.num { text-align: right;
  font-variant-numeric: tabular-nums; }
tr:nth-child(even) td { background: #fafafa; }
code { font-size: 0.95em; background: #f4f4f4; padding: 0 0.2em; }
p.note { color: #8a4b00; } p.caption { margin-bottom: 0.2em; }
figure { display: inline-block; margin: 0.5em 1em 1em 0; vertical-align: top; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #444; }
footer { margin-top: 3em; font-size: 0.85em; color: #666; }
)";

// Escaped text in which `code` spans become <code> elements.
std::string InlineHtml(const std::string& text) {
  std::string out;
  bool in_code = false;
  size_t begin = 0;
  while (begin <= text.size()) {
    size_t end = text.find('`', begin);
    if (end == std::string::npos) end = text.size();
    const std::string part = EscapeHtml(text.substr(begin, end - begin));
    out += in_code ? "<code>" + part + "</code>" : part;
    if (end < text.size()) in_code = !in_code;
    begin = end + 1;
  }
  return out;
}

void TableHtml(const SummaryTable& table, std::ostringstream& html) {
  if (!table.caption.empty()) {
    html << "<p class=\"caption\">" << InlineHtml(table.caption) << "</p>\n";
  }
  html << "<table>\n<tr>";
  for (const auto& h : table.header) html << "<th>" << InlineHtml(h) << "</th>";
  html << "</tr>\n";
  for (const auto& row : table.rows) {
    html << "<tr>";
    for (size_t c = 0; c < row.size(); ++c) {
      const bool numeric = c < table.numeric.size() && table.numeric[c];
      html << (numeric ? "<td class=\"num\">" : "<td>") << InlineHtml(row[c])
           << "</td>";
    }
    html << "</tr>\n";
  }
  html << "</table>\n";
}

void ImagesHtml(const std::vector<ReportImage>& images,
                std::ostringstream& html) {
  for (const ReportImage& image : images) {
    const std::string caption = EscapeHtml(image.caption);
    html << "<figure><img alt=\"" << caption
         << "\" src=\"data:image/png;base64,"
         << Base64Encode(ReadFile(image.png_path)) << "\"><figcaption>"
         << caption << "</figcaption></figure>\n";
  }
}

// The images of `file` under a heading, when there are any.
void SectionImages(const std::map<std::string, std::vector<ReportImage>>& all,
                   const std::string& file, const std::string& heading,
                   std::ostringstream& html) {
  const auto it = all.find(file);
  if (it == all.end() || it->second.empty()) return;
  html << "<h3>" << EscapeHtml(heading) << "</h3>\n<div>\n";
  ImagesHtml(it->second, html);
  html << "</div>\n";
}

}  // namespace

std::string ReportHtml(const EvaluationReport& report,
                       const HtmlReportContent& content) {
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta "
          "charset=\"utf-8\">\n<meta name=\"viewport\" "
          "content=\"width=device-width, initial-scale=1\">\n"
          "<title>RegNet evaluation report</title>\n<style>"
       << kStyle << "</style>\n</head>\n<body>\n";
  html << "<h1>Evaluation report</h1>\n<p>"
       << InlineHtml(SummaryProtocolText(report)) << "</p>\n";
  for (const auto& note : content.notes) {
    html << "<p class=\"note\">" << InlineHtml(note) << "</p>\n";
  }
  html << "<h2>Run</h2>\n";
  TableHtml(RunTable(report), html);
  for (const auto& file : report.summary.files) {
    html << "<h2>" << EscapeHtml(file) << "</h2>\n";
    for (const SummaryTable& t : FileTables(report, file)) TableHtml(t, html);
    SectionImages(content.charts, file, "Charts", html);
    SectionImages(content.figures, file,
                  "Qualitative figures (identity start, warped with D0)", html);
  }
  const SummaryTable pooled = PooledDepthTable(report);
  if (!pooled.rows.empty()) {
    html << "<h2>" << kPooledSection << "</h2>\n";
    TableHtml(pooled, html);
  }
  html << "<footer>The same numbers as summary.md; every trial is in "
          "<a href=\"trials.csv\">trials.csv</a> and "
          "<a href=\"report.json\">report.json</a>.</footer>\n";
  html << "</body>\n</html>\n";
  return html.str();
}

std::string WriteReportHtml(const EvaluationReport& report,
                            const HtmlReportContent& content,
                            const std::string& out_dir) {
  fs::create_directories(out_dir);
  const std::string path = (fs::path(out_dir) / "report.html").string();
  WriteFileAtomic(path, ReportHtml(report, content));
  return path;
}

}  // namespace regnet
