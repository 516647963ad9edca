// Pairs are rendered by loaders/synth/synth_generator.h and compressed
// (PairWriter::Encode) in parallel, and inserted strictly in index order, so a
// seed gives the same file at any --jobs.
#include "tools/synth_command.h"

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "core/util/check.h"
#include "core/util/malloc_tuning.h"
#include "core/util/parallel.h"
#include "core/util/progress_bar.h"
#include "loaders/io/dataset.h"
#include "loaders/synth/synth_generator.h"
#include "tools/command_util.h"
#include "tools/commands.h"

namespace regnet {
namespace {

SynthOptions GeneratorOptions(const SynthCommandOptions& command) {
  SynthOptions options;
  ParseSize(command.size, &options.width, &options.height);
  options.motion = SynthMotionPreset::ByName(command.motion);
  options.textures.image_dir = command.textures;
  options.photometric.enabled = !command.no_photometric;
  return options;
}

// What the generator reported over the pairs written.
struct SynthTotals {
  double covisible_sum = 0.0;
  int64_t rejected_poses = 0;
};

// Renders pairs 0 .. num_pairs - 1 on `jobs` threads and writes them to
// `writer` in index order. Rendered pairs are compressed by the worker that
// made them and wait in `ready` until every earlier pair is written; whoever
// completes the next pair in order drains the queue (only the HDF5 insertion
// is serial). Workers stay at most `window` pairs ahead of the writer so
// memory stays bounded.
SynthTotals WriteInOrder(const SynthGenerator& generator, int64_t num_pairs,
                         int jobs, ProgressBar* progress, PairWriter* writer) {
  std::mutex mutex;
  std::condition_variable cv;
  std::map<int, std::unique_ptr<PairWriter::Encoded>> ready;
  int next = 0;
  bool writing = false;
  bool failed = false;
  const int window = 4 * jobs + 4;
  SynthTotals totals;
  ParallelFor(static_cast<int>(num_pairs), jobs, [&](int i) {
    {
      std::unique_lock<std::mutex> lock(mutex);
      cv.wait(lock, [&]() { return failed || i < next + window; });
      if (failed) return;
    }
    try {
      SynthPairInfo info;
      std::unique_ptr<PairWriter::Encoded> encoded =
          writer->Encode(generator.Generate(i, &info));
      std::unique_lock<std::mutex> lock(mutex);
      totals.covisible_sum += info.covisible;
      totals.rejected_poses += info.rejected_poses;
      ready.emplace(i, std::move(encoded));
      if (writing) return;  // the thread that is writing will take it
      writing = true;
      while (!failed && !ready.empty() && ready.begin()->first == next) {
        auto node = ready.extract(ready.begin());
        lock.unlock();
        writer->WriteEncoded(std::move(node.mapped()));
        progress->Increment();
        lock.lock();
        ++next;
        cv.notify_all();
      }
      writing = false;
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex);
      failed = true;
      writing = false;
      cv.notify_all();
      throw;
    }
  });
  REGNET_CHECK(next == num_pairs)
      << "synth: wrote " << next << " of " << num_pairs << " pairs";
  return totals;
}

}  // namespace

void SynthCommandOptions::Check() const {
  REGNET_CHECK(!out.empty()) << "--out is required";
  CheckInRange("--pairs", pairs, kPairCountRange);
  CheckInRange("--jobs", jobs, kJobsRange);
  REGNET_CHECK(webp_method >= 0 && webp_method <= 6)
      << "--webp-method must be in [0, 6], got " << webp_method;
  GeneratorOptions(*this).Check();
  CheckOutputPath(out, "--out", force);
}

void SynthCommand(const SynthCommandOptions& command) {
  command.Check();
  TuneMalloc();  // every view allocates images of a few hundred kB
  const SynthOptions options = GeneratorOptions(command);
  const int64_t pairs = command.pairs;
  const SynthGenerator generator(command.seed, options);
  WriteOptions write_options;
  write_options.lossless = command.lossless;
  write_options.webp_method = command.webp_method;
  write_options.overwrite = command.force;
  std::unique_ptr<PairWriter> writer =
      CreatePairWriter(command.out, write_options);
  ProgressBar progress("synth", pairs, command.quiet);
  const auto start = std::chrono::steady_clock::now();

  // A long run uses every texture of the bank, so build them all first,
  // one per worker at a time; built lazily inside the pairs, a worker can
  // wait for a texture that the other is building. (Each scene draws about
  // ten of the bank's textures; a short run builds only those it needs.)
  if (pairs >= 64) {
    ParallelFor(generator.bank().size(), command.jobs,
                [&](int k) { generator.bank().Get(k); });
  }
  const SynthTotals totals =
      WriteInOrder(generator, pairs, command.jobs, &progress, writer.get());
  writer->Commit();
  progress.Finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  std::printf(
      "wrote %lld pairs (%dx%d, motion %s, seed %llu) to %s in %.2f s "
      "(%.1f pairs/s); mean co-visible %.1f %%, %lld poses redrawn\n",
      static_cast<long long>(pairs), options.width, options.height,
      options.motion.name.c_str(),
      static_cast<unsigned long long>(command.seed), command.out.c_str(),
      seconds, pairs / seconds, 100.0 * totals.covisible_sum / pairs,
      static_cast<long long>(totals.rejected_poses));
}

int RunSynth(int argc, char** argv) {
  CLI::App app{
      "Render synthetic DeMoN-format pairs: a textured room with random "
      "boxes, planes and spheres, exact camera-z depth, per-view photometric "
      "changes; pairs with less than 40 % co-visible pixels are redrawn. "
      "Pair i depends only on (seed, i): "
      "the same seed gives the same file at any --jobs.",
      "regnet synth"};
  SynthCommandOptions options;
  options.jobs =
      static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  app.add_option("--out", options.out,
                 "output file (.h5: DeMoN HDF5; else a directory)")
      ->required();
  AddIntOption(app, "--pairs", &options.pairs, "number of pairs",
               kPairCountRange)
      ->required();
  AddSeedOption(app, &options.seed, "random seed");
  AddSizeOption(app, &options.size, "image size WxH")->capture_default_str();
  app.add_option(
         "--motion", options.motion,
         "motion preset: demon (up to ~30 deg, 0.5 x median depth) or small")
      ->capture_default_str();
  app.add_option(
      "--textures", options.textures,
      "directory of texture images used besides the procedural ones");
  app.add_flag(
      "--no-photometric", options.no_photometric,
      "no gain / bias / vignetting / response / noise changes per view");
  AddIntOption(app, "--jobs", &options.jobs, "rendering threads", kJobsRange);
  app.add_flag("--lossless", options.lossless,
               "lossless WebP images (larger, slower)");
  app.add_option("--webp-method", options.webp_method,
                 "libwebp effort for the lossy images, 0 (fastest) .. 6 "
                 "(smallest); quality stays 90")
      ->capture_default_str()
      ->check(CLI::Range(0, 6));
  app.add_flag("--quiet", options.quiet, "no progress bar");
  AddForceOption(app, &options.force);
  return RunCommand(app, argc, argv, [&]() {
    SynthCommand(options);
    return 0;
  });
}

}  // namespace regnet
