#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/geometry/image.h"
#include "viz/display.h"
#include "viz/png.h"

// Rendering tests skip without an X display (scripts/test.sh starts an Xvfb).
#define REGNET_REQUIRE_DISPLAY() \
  if (!::regnet::HasDisplay()) GTEST_SKIP() << "no X display (DISPLAY unset)"

namespace regnet {
namespace test {

// Mean over a rectangle of an RGB8 image of (r + g + b) / 3.
inline double MeanBrightness(const ImageRgb8& image, int x, int y, int w,
                             int h) {
  double sum = 0.0;
  for (int yy = y; yy < y + h; ++yy) {
    for (int xx = x; xx < x + w; ++xx) {
      sum += (image.at(xx, yy, 0) + image.at(xx, yy, 1) + image.at(xx, yy, 2)) /
             3.0;
    }
  }
  return sum / (static_cast<double>(w) * h);
}

// Number of distinct colours in an image (a blank render has one or two).
inline size_t CountColors(const ImageRgb8& image) {
  std::vector<uint32_t> colors;
  colors.reserve(image.width() * image.height());
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      colors.push_back((image.at(x, y, 0) << 16) | (image.at(x, y, 1) << 8) |
                       image.at(x, y, 2));
    }
  }
  std::sort(colors.begin(), colors.end());
  return std::unique(colors.begin(), colors.end()) - colors.begin();
}

// Writes a rendered image to $REGNET_VIZ_KEEP/<name>.png when that variable is
// set, so a person can look at what the tests rendered.
inline void KeepForInspection(const ImageRgb8& image, const std::string& name) {
  const char* dir = std::getenv("REGNET_VIZ_KEEP");
  if (dir != nullptr && dir[0] != '\0')
    WritePng(image, std::string(dir) + "/" + name + ".png");
}

// Runs a shell command; returns its stdout, sets *status to its exit status.
inline std::string RunShell(const std::string& command, int* status) {
  std::string out;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) {
    *status = -1;
    return out;
  }
  char buffer[4096];
  size_t n;
  while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0)
    out.append(buffer, n);
  *status = pclose(pipe);
  return out;
}

// The first page of a PDF rendered by poppler's pdftoppm at `dpi` (fails the
// test when pdftoppm cannot render it; scripts/install_deps.sh installs
// poppler-utils).
inline ImageRgb8 RenderPdfPage(const std::string& pdf, int dpi = 50) {
  const std::string prefix = pdf + ".page";
  int status = 0;
  const std::string log =
      RunShell("pdftoppm -r " + std::to_string(dpi) + " -png -singlefile '" +
                   pdf + "' '" + prefix + "' 2>&1",
               &status);
  EXPECT_EQ(status, 0) << "pdftoppm cannot render " << pdf;
  EXPECT_EQ(log.find("Error"), std::string::npos) << pdf << ": " << log;
  if (status != 0 || !std::filesystem::exists(prefix + ".png"))
    return ImageRgb8();
  return ReadPng(prefix + ".png");
}

// The page size of a PDF in points, from poppler's pdfinfo ("Page size: W x H
// pts"); {0, 0} when it cannot be read.
inline std::array<double, 2> PdfPageSize(const std::string& pdf) {
  int status = 0;
  const std::string info = RunShell("pdfinfo '" + pdf + "' 2>&1", &status);
  std::array<double, 2> size = {0.0, 0.0};
  const size_t at = info.find("Page size:");
  if (status == 0 && at != std::string::npos) {
    std::sscanf(info.c_str() + at, "Page size: %lf x %lf", &size[0], &size[1]);
  }
  return size;
}

// The <text> elements of an SVG serialised one after another, as libxml2's
// xmllint selects them (fails the test when the file is not well-formed
// XML).
inline std::string SvgTexts(const std::string& svg) {
  int status = 0;
  RunShell("xmllint --noout '" + svg + "' 2>&1", &status);
  EXPECT_EQ(status, 0) << svg << " is not well-formed XML";
  return RunShell(
      "xmllint --xpath \"//*[local-name()='text']\" '" + svg + "' 2>/dev/null",
      &status);
}

// The number of elements named `name` in an SVG (xmllint's count()).
inline int SvgCount(const std::string& svg, const std::string& name) {
  int status = 0;
  const std::string out =
      RunShell("xmllint --xpath \"count(//*[local-name()='" + name + "'])\" '" +
                   svg + "' 2>/dev/null",
               &status);
  return status == 0 ? std::atoi(out.c_str()) : -1;
}

}  // namespace test
}  // namespace regnet
