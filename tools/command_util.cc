#include "tools/command_util.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <new>
#include <set>

#include "core/methods/learned_methods.h"
#include "core/util/check.h"
#include "core/util/file_util.h"
#include "core/util/temporary_files.h"

namespace regnet {
namespace {

// Digits only (no sign, no spaces), fitting in uint64_t.
bool ParseUnsigned(const std::string& text, uint64_t* value) {
  if (text.empty() || text.size() > 20 ||
      text.find_first_not_of("0123456789") != std::string::npos) {
    return false;
  }
  try {
    *value = std::stoull(text);
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

// An optional '-' and digits, fitting in int64_t.
bool ParseSigned(const std::string& text, int64_t* value) {
  const size_t digits = !text.empty() && text[0] == '-' ? 1 : 0;
  if (text.size() == digits || text.size() > 19 + digits ||
      text.find_first_not_of("0123456789", digits) != std::string::npos) {
    return false;
  }
  try {
    *value = std::stoll(text);
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

std::string RangeText(IntRange range) {
  return "an integer in [" + std::to_string(range.min) + ", " +
         std::to_string(range.max) + "]";
}

CLI::Validator RangeValidator(IntRange range) {
  return CLI::Validator(
      [range](std::string& text) -> std::string {
        int64_t value = 0;
        if (!ParseSigned(text, &value))
          return "'" + text + "' is not an integer";
        if (value < range.min || value > range.max) {
          return "must be in [" + std::to_string(range.min) + ", " +
                 std::to_string(range.max) + "], got " + text;
        }
        return "";
      },
      "");
}

// "WxH" with positive integers, without the upper bounds.
void ParseSizeOnly(const std::string& text, int* width, int* height) {
  const size_t x = text.find('x');
  bool ok = x != std::string::npos && x > 0 && x + 1 < text.size();
  if (ok) {
    try {
      size_t used = 0;
      *width = std::stoi(text.substr(0, x), &used);
      ok = used == x;
      const std::string h = text.substr(x + 1);
      *height = std::stoi(h, &used);
      ok = ok && used == h.size() && *width > 0 && *height > 0;
    } catch (const std::exception&) {
      ok = false;
    }
  }
  REGNET_CHECK(ok)
      << "--size must be WxH with positive integers, e.g. 320x240, "
      << "got '" << text << "'";
}

// What std::bad_alloc means for the user: the flags given that set how much is
// allocated.
std::string OutOfMemoryMessage(const CLI::App& app) {
  static const std::set<std::string> kSizeFlags = {
      "--size",        "--jobs",       "--threads",    "--batch",
      "--pairs",       "--trials",     "--grid",       "--synth",
      "--panel-width", "--view-width", "--view-height"};
  std::string given;
  for (const CLI::Option* option : app.get_options()) {
    const std::string name = option->get_name();
    if (!kSizeFlags.count(name) || option->count() == 0) continue;
    for (const std::string& value : option->results())
      given += (given.empty() ? "" : ", ") + name + " " + value;
  }
  if (given.empty()) {
    return "out of memory: the input is too large for the memory available";
  }
  return "out of memory with " + given +
         ": the working set these ask for does not fit in the memory "
         "available; lower them";
}

}  // namespace

int RunCommand(CLI::App& app, int argc, char** argv,
               const std::function<int()>& body) {
  try {
    // argv[0] is the subcommand's name.
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  InstallTemporaryCleanupHandlers();
  try {
    return body();
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: error: %s\n", app.get_name().c_str(),
                 OutOfMemoryMessage(app).c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", app.get_name().c_str(), e.what());
    return 1;
  }
}

void CheckInRange(const std::string& flag, int64_t value, IntRange range) {
  REGNET_CHECK(value >= range.min && value <= range.max)
      << flag << " must be in [" << range.min << ", " << range.max << "], got "
      << value;
}

CLI::Option* AddIntOption(CLI::App& app, const std::string& flag, int* value,
                          const std::string& help, IntRange range) {
  return app.add_option(flag, *value, help + ", " + RangeText(range))
      ->capture_default_str()
      ->check(RangeValidator(range));
}

CLI::Option* AddIntOption(CLI::App& app, const std::string& flag,
                          int64_t* value, const std::string& help,
                          IntRange range) {
  return app.add_option(flag, *value, help + ", " + RangeText(range))
      ->capture_default_str()
      ->check(RangeValidator(range));
}

CLI::Option* AddSeedOption(CLI::App& app, uint64_t* seed,
                           const std::string& help) {
  const CLI::Validator digits(
      [](std::string& text) -> std::string {
        uint64_t value = 0;
        return ParseUnsigned(text, &value)
                   ? std::string()
                   : "must be an integer in [0, 18446744073709551615], got '" +
                         text + "'";
      },
      "");
  return app
      .add_option("--seed", *seed,
                  help + ", an integer in [0, 18446744073709551615]")
      ->capture_default_str()
      ->check(digits);
}

CLI::Option* AddSizeOption(CLI::App& app, std::string* size,
                           const std::string& help) {
  // Checked by the command's Check() (ParseSize), before any work.
  return app.add_option("--size", *size,
                        help + "; at most " + std::to_string(kMaxSizeSide) +
                            " pixels per side and " +
                            std::to_string(kMaxSizePixels) + " pixels in all");
}

void CheckGrid(int grid) {
  CheckInRange("--grid", grid, kGridRange);
  REGNET_CHECK(grid % 2 == 1)
      << "--grid must be odd (the ground truth is the centre cell), got "
      << grid;
}

CLI::Option* AddGridOption(CLI::App& app, int* grid, const std::string& help) {
  const CLI::Validator odd(
      [](std::string& text) -> std::string {
        int64_t value = 0;
        if (!ParseSigned(text, &value))
          return "'" + text + "' is not an integer";
        if (value < kGridRange.min || value > kGridRange.max) {
          return "must be in [" + std::to_string(kGridRange.min) + ", " +
                 std::to_string(kGridRange.max) + "], got " + text;
        }
        if (value % 2 == 0)
          return "must be odd (the ground truth is the centre cell), got " +
                 text;
        return "";
      },
      "");
  return app
      .add_option("--grid", *grid, help + ", an odd " + RangeText(kGridRange))
      ->capture_default_str()
      ->check(odd);
}

void AddForceOption(CLI::App& app, bool* force) {
  app.add_flag("--force", *force,
               "replace existing outputs; without it, a command refuses to "
               "overwrite a file or a non-empty directory");
}

void CheckOutputPath(const std::string& path, const std::string& flag,
                     bool force) {
  namespace fs = std::filesystem;
  if (path.empty() || force) return;
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(path, ec);
  if (ec || !fs::exists(status)) return;
  if (fs::is_directory(status) && fs::is_empty(path, ec) && !ec) return;
  REGNET_THROW() << flag << " " << path
                 << ": already exists (pass --force to replace it)";
}

void CheckInputFile(const std::string& path, const std::string& flag) {
  if (path.empty()) return;
  try {
    CheckRegularFile(path);
  } catch (const Error& e) {
    REGNET_THROW() << flag << " " << e.what();
  }
}

void ParseSize(const std::string& text, int* width, int* height) {
  ParseSizeOnly(text, width, height);
  REGNET_CHECK(*width <= kMaxSizeSide && *height <= kMaxSizeSide &&
               int64_t{*width} * *height <= kMaxSizePixels)
      << "--size " << text << " is too large: at most " << kMaxSizeSide
      << " pixels per side and " << kMaxSizePixels << " pixels in all";
}

Shard ParseShard(const std::string& text) {
  Shard shard;
  const size_t slash = text.find('/');
  try {
    REGNET_CHECK(slash != std::string::npos) << "";
    size_t used = 0;
    shard.index = std::stoi(text.substr(0, slash), &used);
    REGNET_CHECK(used == slash) << "";
    const std::string count = text.substr(slash + 1);
    shard.count = std::stoi(count, &used);
    REGNET_CHECK(used == count.size()) << "";
  } catch (const std::exception&) {
    REGNET_THROW() << "--shard must be k/n with 1 <= k <= n, got '" << text
                   << "'";
  }
  REGNET_CHECK(shard.count >= 1 && shard.index >= 1 &&
               shard.index <= shard.count)
      << "--shard must be k/n with 1 <= k <= n, got '" << text << "'";
  return shard;
}

void AddDatasetOptions(CLI::App& app, DatasetOptions* options) {
  app.add_option("--tum-stride", options->tum_stride,
                 "TUM input: pair frame i with frame i + stride")
      ->capture_default_str();
  app.add_option("--tum-pairs", options->tum_pairs,
                 "TUM input: explicit pairs \"t0:t1,t0:t1\" of rgb timestamps");
  app.add_option(
      "--tum-intrinsics", options->tum_intrinsics,
      "TUM input: \"fx,fy,cx,cy\" (default: fr1/fr2/fr3 from the path)");
}

void CheckDatasetOptions(const DatasetOptions& options) {
  REGNET_CHECK(options.tum_stride >= 1)
      << "--tum-stride must be >= 1, got " << options.tum_stride;
  options.Check();
}

bool UsesModelInputSize(const std::string& method) {
  size_t begin = 0;
  while (begin <= method.size()) {
    const size_t plus = std::min(method.find('+', begin), method.size());
    if (IsLearnedMethodName(method.substr(begin, plus - begin))) return true;
    begin = plus + 1;
  }
  return false;
}

FigureOutputOptions FigureOutputFlags::Parse() const {
  FigureOutputOptions o;
  o.formats = ParseFigureFormats(formats);
  if (!size.empty()) o.size = ParseFigureSize(size);
  o.dpi = dpi;
  o.Check();
  return o;
}

void AddFigureOutputOptions(CLI::App& app, FigureOutputFlags* flags) {
  app.add_option("--format", flags->formats,
                 "figure files to write, a comma list of png, pdf, svg (PDF "
                 "and SVG keep the text as text)")
      ->capture_default_str();
  app.add_option("--figure-size", flags->size,
                 "physical figure size, e.g. '17cm x 9cm' or '6.5in' (the "
                 "height then follows); text stays in points (default: each "
                 "figure's own size in pixels, one pixel per point)");
  app.add_option("--dpi", flags->dpi,
                 "resolution of PNGs and of the raster parts of vector pages "
                 "(default 72 without --figure-size, 300 with it)");
}

std::vector<size_t> PairIndices(const PairDataset& dataset,
                                const std::vector<std::string>& names) {
  std::vector<size_t> indices;
  if (names.empty()) {
    for (size_t i = 0; i < dataset.NumPairs(); ++i) indices.push_back(i);
  }
  for (const std::string& name : names)
    indices.push_back(dataset.IndexOf(name));
  return indices;
}

}  // namespace regnet
