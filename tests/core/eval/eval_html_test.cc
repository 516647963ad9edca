#include "core/eval/eval_html.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <regex>
#include <string>

#include "core/eval/eval_run.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "core/util/string_util.h"
#include "tests/core/eval/eval_test_util.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

// A run over the fake methods, its report rebuilt from the directory.
EvaluationReport RunFakes(const std::string& dir) {
  return RunEvaluation(test::FakeOptions({"half", "keep"}, 3), test::TwoFiles(),
                       dir);
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos;
       at = text.find(what, at + 1))
    ++n;
  return n;
}

TEST(ReportHtml, ShowsEveryCellOfTheSummaryTables) {
  const std::string dir = test::MakeTempDir("eval_html");
  const EvaluationReport report = RunFakes(dir);
  const std::string html = ReportHtml(report, {});
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);
  // The same tables as summary.md, cell for cell and row for row.
  const std::string md = ReadFile(dir + "/summary.md");
  for (const auto& file : report.summary.files) {
    EXPECT_NE(html.find("<h2>" + file + "</h2>"), std::string::npos);
    for (const SummaryTable& t : FileTables(report, file)) {
      EXPECT_NE(md.find(MarkdownTable(t)), std::string::npos);
      for (const auto& row : t.rows) {
        std::string cells;
        for (size_t c = 0; c < row.size(); ++c) {
          cells += (t.numeric[c] ? "<td class=\"num\">" : "<td>") +
                   EscapeHtml(row[c]) + "</td>";
        }
        EXPECT_NE(html.find("<tr>" + cells + "</tr>"), std::string::npos)
            << cells;
      }
    }
  }
  // Code spans of the run table become <code>.
  EXPECT_NE(html.find("<td>data <code>alpha</code></td>"), std::string::npos);
}

TEST(ReportHtml, EscapesEveryTextFromTheReport) {
  EvaluationReport report;
  report.config_json = "{}";
  TrialRecord r;
  r.method = "<script>alert(1)</script>";
  r.file = "a&b\"c";
  r.pair = "p";
  r.termination = "max_iterations";
  report.records = {r};
  report.files = {{"/data/<x>.h5", "a&b\"c", "fnv1a64:'q'", {}, {}}};
  report.summary = Summarize(report.records, {r.method});
  HtmlReportContent content;
  content.notes = {"note <i>"};
  const std::string html = ReportHtml(report, content);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(1)&lt;/script&gt;"),
            std::string::npos);
  EXPECT_NE(html.find("<h2>a&amp;b&quot;c</h2>"), std::string::npos);
  EXPECT_NE(html.find("/data/&lt;x&gt;.h5"), std::string::npos);
  EXPECT_NE(html.find("note &lt;i&gt;"), std::string::npos);
}

TEST(ReportHtml, EmbedsImagesAndLoadsNothingFromOutside) {
  const std::string dir = test::MakeTempDir("eval_html_images");
  const EvaluationReport report = RunFakes(dir);
  const std::string png = std::string("\x89PNG\r\n\x1a\n", 8) + "chart-bytes";
  WriteFileAtomic(dir + "/chart.png", png);
  HtmlReportContent content;
  content.charts["alpha"] = {{"alpha: cdf <1>", dir + "/chart.png"}};
  content.figures["beta"] = {{"b0: half", dir + "/chart.png"},
                             {"b0: keep", dir + "/chart.png"}};
  const std::string path = WriteReportHtml(report, content, dir);
  EXPECT_EQ(path, dir + "/report.html");
  const std::string html = ReadFile(path);
  EXPECT_EQ(
      Count(html, "src=\"data:image/png;base64," + Base64Encode(png) + "\""),
      3u);
  EXPECT_NE(html.find("<figcaption>alpha: cdf &lt;1&gt;</figcaption>"),
            std::string::npos);
  // Self-contained: every src and href is a data: URI or a file beside the
  // page, and there are no scripts or external style sheets.
  const std::regex reference(R"re((src|href)="([^"]*)")re");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), reference);
       it != std::sregex_iterator(); ++it) {
    const std::string target = (*it)[2];
    if (target.rfind("data:image/png;base64,", 0) == 0) continue;
    EXPECT_EQ(target.find(':'), std::string::npos) << target;
    EXPECT_EQ(target.find("//"), std::string::npos) << target;
  }
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
  EXPECT_THROW(
      ReportHtml(report, {{{"alpha", {{"x", dir + "/missing.png"}}}}, {}, {}}),
      Error);
}

}  // namespace
}  // namespace regnet
