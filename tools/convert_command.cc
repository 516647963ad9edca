#include "tools/convert_command.h"

#include <fnmatch.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "core/util/check.h"
#include "core/util/parallel.h"
#include "core/util/progress_bar.h"
#include "loaders/io/dataset.h"
#include "tools/command_util.h"
#include "tools/commands.h"

namespace regnet {
namespace {

bool ParseIndex(const std::string& text, size_t* value) {
  if (text.empty() ||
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

// Indices of the pairs `select` names: "" = all, "A:B" = indices [A, B) in
// dataset order (either side may be empty), anything else a glob on the names.
std::vector<size_t> SelectPairs(const std::vector<std::string>& names,
                                const std::string& select) {
  std::vector<size_t> indices;
  const size_t colon = select.find(':');
  if (!select.empty() && colon != std::string::npos &&
      select.find(':', colon + 1) == std::string::npos) {
    const std::string a = select.substr(0, colon), b = select.substr(colon + 1);
    size_t begin = 0, end = names.size();
    const bool ok = (a.empty() || ParseIndex(a, &begin)) &&
                    (b.empty() || ParseIndex(b, &end));
    if (ok) {
      REGNET_CHECK(begin <= end)
          << "--select " << select << ": empty range (A must be <= B)";
      for (size_t i = begin; i < std::min(end, names.size()); ++i) {
        indices.push_back(i);
      }
      return indices;
    }
  }
  for (size_t i = 0; i < names.size(); ++i) {
    if (select.empty() || fnmatch(select.c_str(), names[i].c_str(), 0) == 0) {
      indices.push_back(i);
    }
  }
  return indices;
}

}  // namespace

void ConvertCommandOptions::Check() const {
  REGNET_CHECK(!input.empty()) << "the input dataset is required";
  REGNET_CHECK(!output.empty()) << "--to is required";
  ParseShard(shard);
  CheckInRange("--jobs", jobs, kJobsRange);
  REGNET_CHECK(write.webp_quality >= 0 && write.webp_quality <= 100)
      << "--quality must be in [0, 100], got " << write.webp_quality;
  write.Check();
  CheckDatasetOptions(dataset);
  CheckOutputPath(output, "--to", write.overwrite);
}

void ConvertCommand(const ConvertCommandOptions& options) {
  options.Check();
  const Shard shard = ParseShard(options.shard);
  namespace fs = std::filesystem;
  std::error_code ec;
  REGNET_CHECK(!fs::exists(options.output, ec) ||
               !fs::equivalent(options.input, options.output, ec))
      << options.output << ": output is the input";
  auto dataset = OpenDataset(options.input, options.dataset);
  const std::vector<size_t> selected =
      SelectPairs(dataset->PairNames(), options.select);
  REGNET_CHECK(!selected.empty())
      << options.input << ": --select '" << options.select
      << "' matches none of the " << dataset->NumPairs() << " pairs";
  std::vector<size_t> todo;
  for (size_t i = 0; i < selected.size(); ++i) {
    if (shard.Contains(i)) todo.push_back(selected[i]);
  }

  auto writer = CreatePairWriter(options.output, options.write);
  {
    ProgressBar bar("convert", static_cast<int64_t>(todo.size()),
                    options.quiet);
    ParallelFor(static_cast<int>(todo.size()), options.jobs, [&](int i) {
      writer->Write(dataset->ReadPair(todo[i]));
      bar.Increment();
    });
  }
  writer->Commit();
  if (!options.quiet) {
    std::fprintf(stderr, "wrote %zu pairs to %s\n", todo.size(),
                 options.output.c_str());
  }
}

int RunConvert(int argc, char** argv) {
  CLI::App app{
      "Convert pairs between formats: a DeMoN .h5 file (OUT ending in .h5), "
      "a TUM RGB-D sequence (input only) and a plain directory "
      "(OUT/<pair>/v0.png, v1.png, v0_depth.exr, v1_depth.exr, v0_depth.png, "
      "v1_depth.png, cameras.json). The output is written under a temporary "
      "name and appears only when complete. --shard k/n converts every n-th "
      "selected pair starting at the k-th, so the n tasks of an array job "
      "(Slurm and the like) split one input without coordination; "
      "give each its own OUT.",
      "regnet convert"};
  ConvertCommandOptions options;
  app.add_option("input", options.input, "input .h5 file or directory")
      ->required();
  app.add_option("--to", options.output, "output: NAME.h5 or a directory")
      ->required();
  app.add_option("--select", options.select,
                 "pairs to convert: a glob on pair names (e.g. 'sun3d_*') or "
                 "an index range A:B = [A, B) in dataset order");
  AddIntOption(app, "--jobs", &options.jobs,
               "threads (decode / encode in parallel)", kJobsRange);
  app.add_option("--shard", options.shard, "k/n: convert only shard k of n")
      ->capture_default_str();
  app.add_flag("--lossless", options.write.lossless,
               "h5 output: lossless WebP (images round-trip bit-identically)");
  app.add_option("--quality", options.write.webp_quality,
                 "h5 output: WebP quality 0-100")
      ->capture_default_str();
  AddDatasetOptions(app, &options.dataset);
  app.add_flag("--quiet", options.quiet, "no progress bar");
  AddForceOption(app, &options.write.overwrite);
  return RunCommand(app, argc, argv, [&]() {
    ConvertCommand(options);
    return 0;
  });
}

}  // namespace regnet
