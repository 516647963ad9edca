// `regnet synth`: renders synthetic DeMoN-format pairs
// (loaders/synth_generator.h) and writes them with the project's pair writer.
// Pairs are rendered and compressed (PairWriter::Encode) in parallel and
// inserted strictly in index order, so a seed gives the same file at any
// --jobs.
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

int RunSynth(int argc, char** argv) {
  CLI::App app{
      "Render synthetic DeMoN-format pairs: a textured room with random boxes, "
      "planes "
      "and spheres, exact camera-z depth, per-view photometric changes; pairs "
      "with "
      "less than 40 % co-visible pixels are redrawn. Pair i depends only on "
      "(seed, i): "
      "the same seed gives the same file at any --jobs.",
      "regnet synth"};
  std::string out, size = "256x192", motion = "demon", textures;
  int64_t pairs = 0;
  uint64_t seed = 0;
  int jobs =
      static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  bool no_photometric = false, lossless = false, quiet = false;
  // At 256x192, method 0 encodes about 2.5x faster than libwebp's default 4 at
  // the same PSNR (within 0.1 dB) and about 7 % more bytes (docs/BENCHMARKS.md,
  // "Synthetic pairs").
  int webp_method = 0;
  app.add_option("--out", out,
                 "output file (.h5: DeMoN HDF5; else a directory)")
      ->required();
  app.add_option("--pairs", pairs, "number of pairs")
      ->required()
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "random seed")->capture_default_str();
  app.add_option("--size", size, "image size WxH")->capture_default_str();
  app.add_option(
         "--motion", motion,
         "motion preset: demon (up to ~30 deg, 0.5 x median depth) or small")
      ->capture_default_str();
  app.add_option(
      "--textures", textures,
      "directory of texture images used besides the procedural ones");
  app.add_flag(
      "--no-photometric", no_photometric,
      "no gain / bias / vignetting / response / noise changes per view");
  app.add_option("--jobs", jobs, "rendering threads")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  app.add_flag("--lossless", lossless, "lossless WebP images (larger, slower)");
  app.add_option("--webp-method", webp_method,
                 "libwebp effort for the lossy images, 0 (fastest) .. 6 "
                 "(smallest); quality stays 90")
      ->capture_default_str()
      ->check(CLI::Range(0, 6));
  app.add_flag("--quiet", quiet, "no progress bar");

  return RunCommand(app, argc, argv, [&]() {
    TuneMalloc();  // every view allocates images of a few hundred kB
    SynthOptions options;
    ParseSize(size, &options.width, &options.height);
    options.motion = SynthMotionPreset::ByName(motion);
    options.textures.image_dir = textures;
    options.photometric.enabled = !no_photometric;
    options.Check();
    REGNET_CHECK(pairs <= 100000000)
        << "--pairs must be at most 1e8, got " << pairs;
    const SynthGenerator generator(seed, options);

    WriteOptions write_options;
    write_options.lossless = lossless;
    write_options.webp_method = webp_method;
    std::unique_ptr<PairWriter> writer = CreatePairWriter(out, write_options);

    // Rendered pairs are compressed by the worker that made them and wait in
    // `ready` until every earlier pair is written; whoever completes the next
    // pair in order drains the queue (only the HDF5 insertion is serial).
    // Workers stay at most `window` pairs ahead of the writer so memory stays
    // bounded.
    std::mutex mutex;
    std::condition_variable cv;
    std::map<int, std::unique_ptr<PairWriter::Encoded>> ready;
    int next = 0;
    bool writing = false;
    bool failed = false;
    const int window = 4 * jobs + 4;
    double covisible_sum = 0.0;
    int64_t rejected = 0;
    ProgressBar progress("synth", pairs, quiet);
    const auto start = std::chrono::steady_clock::now();

    // A long run uses every texture of the bank, so build them all first,
    // one per worker at a time; built lazily inside the pairs, a worker can
    // wait for a texture that the other is building. (Each scene draws about
    // ten of the bank's textures; a short run builds only those it needs.)
    if (pairs >= 64) {
      ParallelFor(generator.bank().size(), jobs,
                  [&](int k) { generator.bank().Get(k); });
    }
    ParallelFor(static_cast<int>(pairs), jobs, [&](int i) {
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
        covisible_sum += info.covisible;
        rejected += info.rejected_poses;
        ready.emplace(i, std::move(encoded));
        if (writing) return;  // the thread that is writing will take it
        writing = true;
        while (!failed && !ready.empty() && ready.begin()->first == next) {
          auto node = ready.extract(ready.begin());
          lock.unlock();
          writer->WriteEncoded(std::move(node.mapped()));
          progress.Increment();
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
    REGNET_CHECK(next == pairs)
        << "synth: wrote " << next << " of " << pairs << " pairs";
    writer->Commit();
    progress.Finish();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    std::printf(
        "wrote %lld pairs (%dx%d, motion %s, seed %llu) to %s in %.2f s (%.1f "
        "pairs/s); "
        "mean co-visible %.1f %%, %lld poses redrawn\n",
        static_cast<long long>(pairs), options.width, options.height,
        options.motion.name.c_str(), static_cast<unsigned long long>(seed),
        out.c_str(), seconds, pairs / seconds, 100.0 * covisible_sum / pairs,
        static_cast<long long>(rejected));
    return 0;
  });
}

}  // namespace regnet
