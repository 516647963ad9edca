#include "viz/figure_output.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>

#include "core/util/check.h"
#include "core/util/string_util.h"

namespace regnet {
namespace {

constexpr double kPointsPerCm = 72.0 / 2.54;

// "17cm", "6.5in", "170mm" in centimetres; false for other text.
bool ParseLength(std::string text, double* cm) {
  text.erase(std::remove_if(text.begin(), text.end(),
                            [](unsigned char c) { return std::isspace(c); }),
             text.end());
  double per_unit = 0.0;
  for (const auto& [unit, factor] :
       {std::pair<const char*, double>{"cm", 1.0}, {"mm", 0.1}, {"in", 2.54}}) {
    const std::string u = unit;
    if (text.size() > u.size() &&
        text.compare(text.size() - u.size(), u.size(), u) == 0) {
      per_unit = factor;
      text.resize(text.size() - u.size());
      break;
    }
  }
  if (per_unit == 0.0 || text.empty()) return false;
  try {
    size_t used = 0;
    const double v = std::stod(text, &used);
    if (used != text.size() || !(v > 0.0)) return false;
    *cm = v * per_unit;
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

const char* FigureFormatName(FigureFormat format) {
  switch (format) {
    case FigureFormat::kPng:
      return "png";
    case FigureFormat::kPdf:
      return "pdf";
    case FigureFormat::kSvg:
      return "svg";
  }
  return "?";
}

std::vector<FigureFormat> ParseFigureFormats(const std::string& list) {
  std::vector<FigureFormat> formats;
  for (const std::string& name : SplitList(list)) {
    FigureFormat f;
    if (name == "png") {
      f = FigureFormat::kPng;
    } else if (name == "pdf") {
      f = FigureFormat::kPdf;
    } else if (name == "svg") {
      f = FigureFormat::kSvg;
    } else {
      REGNET_THROW() << "--format: unknown figure format '" << name
                     << "' (expected a comma list of png, pdf, svg)";
    }
    if (std::find(formats.begin(), formats.end(), f) == formats.end())
      formats.push_back(f);
  }
  REGNET_CHECK(!formats.empty())
      << "--format names no format (expected e.g. png,pdf,svg)";
  return formats;
}

FigureSize ParseFigureSize(const std::string& text) {
  FigureSize size;
  const size_t x = text.find('x');
  const bool ok = x == std::string::npos
                      ? ParseLength(text, &size.width_cm)
                      : ParseLength(text.substr(0, x), &size.width_cm) &&
                            ParseLength(text.substr(x + 1), &size.height_cm);
  REGNET_CHECK(ok) << "--figure-size must be WIDTH or WIDTH x HEIGHT with "
                      "units cm, mm or in (e.g. '17cm x 9cm', '6.5in'), got '"
                   << text << "'";
  return size;
}

void FigureOutputOptions::Check() const {
  REGNET_CHECK(!formats.empty()) << "a figure needs at least one format";
  REGNET_CHECK(size.width_cm >= 0.0 && size.height_cm >= 0.0 &&
               (size.height_cm == 0.0 || size.width_cm > 0.0))
      << "figure size must be positive, got " << size.width_cm << " x "
      << size.height_cm << " cm";
  REGNET_CHECK(size.width_cm <= 200.0 && size.height_cm <= 200.0)
      << "figure size must be at most 200 cm, got " << size.width_cm << " x "
      << size.height_cm << " cm";
  REGNET_CHECK(dpi == 0.0 || (dpi >= 30.0 && dpi <= 1200.0))
      << "--dpi must be in [30, 1200], got " << dpi;
}

bool FigureOutputOptions::Writes(FigureFormat format) const {
  return std::find(formats.begin(), formats.end(), format) != formats.end();
}

double FigureOutputOptions::PixelsPerPoint() const {
  const double d = dpi > 0.0 ? dpi : (size.width_cm > 0.0 ? 300.0 : 72.0);
  return d / 72.0;
}

std::string FigurePath(const std::string& path, FigureFormat format) {
  return std::filesystem::path(path)
      .replace_extension(FigureFormatName(format))
      .string();
}

FigureCanvas CanvasFor(const FigureOutputOptions& options, int own_width,
                       int own_height) {
  REGNET_CHECK(own_width > 0 && own_height > 0)
      << "a figure's own size must be positive, got " << own_width << "x"
      << own_height;
  FigureCanvas c;
  c.pixels_per_point = options.PixelsPerPoint();
  const double s = c.pixels_per_point;
  if (options.size.width_cm <= 0.0) {
    c.width = static_cast<int>(std::lround(own_width * s));
    c.height = static_cast<int>(std::lround(own_height * s));
    return c;
  }
  const double w = options.size.width_cm * kPointsPerCm * s;
  const double h = options.size.height_cm > 0.0
                       ? options.size.height_cm * kPointsPerCm * s
                       : w * own_height / own_width;
  c.width = std::max(1, static_cast<int>(std::lround(w)));
  c.height = std::max(1, static_cast<int>(std::lround(h)));
  return c;
}

}  // namespace regnet
