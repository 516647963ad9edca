#include "tools/command_util.h"

#include <cstdio>
#include <exception>

#include "core/util/check.h"

namespace regnet {

int RunCommand(CLI::App& app, int argc, char** argv,
               const std::function<int()>& body) {
  try {
    // argv[0] is the subcommand's name.
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", app.get_name().c_str(), e.what());
    return 1;
  }
}

void ParseSize(const std::string& text, int* width, int* height) {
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
