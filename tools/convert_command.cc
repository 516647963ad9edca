// `regnet convert IN --to OUT`: between DeMoN .h5, TUM RGB-D and plain
// directories, optionally a subset (--select) or one shard of an array job.
#include <fnmatch.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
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

int RunConvert(int argc, char** argv) {
  CLI::App app{
      "Convert pairs between formats: a DeMoN .h5 file (OUT ending in .h5), a "
      "TUM RGB-D sequence (input only) and a plain directory "
      "(OUT/<pair>/v0.png, "
      "v1.png, v0_depth.exr, v1_depth.exr, v0_depth.png, v1_depth.png, "
      "cameras.json). The output is written under a temporary name and appears "
      "only when complete. --shard k/n converts every n-th selected pair "
      "starting "
      "at the k-th, so the n tasks of an array job (Slurm and the like) split "
      "one "
      "input without coordination; give each its own OUT.",
      "regnet convert"};
  std::string in, out, select, shard_text = "1/1";
  int jobs = 1;
  bool quiet = false;
  WriteOptions write_options;
  DatasetOptions dataset_options;
  app.add_option("input", in, "input .h5 file or directory")->required();
  app.add_option("--to", out, "output: NAME.h5 or a directory")->required();
  app.add_option(
      "--select", select,
      "pairs to convert: a glob on pair names (e.g. 'sun3d_*') or an "
      "index range A:B = [A, B) in dataset order");
  app.add_option("--jobs", jobs, "threads (decode / encode in parallel)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.add_option("--shard", shard_text, "k/n: convert only shard k of n")
      ->capture_default_str();
  app.add_flag("--lossless", write_options.lossless,
               "h5 output: lossless WebP (images round-trip bit-identically)");
  app.add_option("--quality", write_options.webp_quality,
                 "h5 output: WebP quality 0-100")
      ->capture_default_str();
  app.add_option("--tum-stride", dataset_options.tum_stride,
                 "TUM input: pair frame i with frame i + stride")
      ->capture_default_str();
  app.add_option("--tum-pairs", dataset_options.tum_pairs,
                 "TUM input: explicit pairs \"t0:t1,t0:t1\" of rgb timestamps");
  app.add_option(
      "--tum-intrinsics", dataset_options.tum_intrinsics,
      "TUM input: \"fx,fy,cx,cy\" (default: fr1/fr2/fr3 from the path)");
  app.add_flag("--quiet", quiet, "no progress bar");

  return RunCommand(app, argc, argv, [&]() {
    const Shard shard = ParseShard(shard_text);
    write_options.Check();
    namespace fs = std::filesystem;
    std::error_code ec;
    REGNET_CHECK(!fs::exists(out, ec) || !fs::equivalent(in, out, ec))
        << out << ": output is the input";
    auto dataset = OpenDataset(in, dataset_options);
    const std::vector<size_t> selected =
        SelectPairs(dataset->PairNames(), select);
    REGNET_CHECK(!selected.empty())
        << in << ": --select '" << select << "' matches none of the "
        << dataset->NumPairs() << " pairs";
    std::vector<size_t> todo;
    for (size_t i = 0; i < selected.size(); ++i) {
      if (shard.Contains(i)) todo.push_back(selected[i]);
    }

    auto writer = CreatePairWriter(out, write_options);
    {
      ProgressBar bar("convert", static_cast<int64_t>(todo.size()), quiet);
      ParallelFor(static_cast<int>(todo.size()), jobs, [&](int i) {
        writer->Write(dataset->ReadPair(todo[i]));
        bar.Increment();
      });
    }
    writer->Commit();
    if (!quiet) {
      std::fprintf(stderr, "wrote %zu pairs to %s\n", todo.size(), out.c_str());
    }
    return 0;
  });
}

}  // namespace regnet
