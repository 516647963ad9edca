// Throughput of the synthetic pair generator (`regnet synth` without the
// writer): pairs rendered per second at 256x192, DeMoN motion, photometric
// changes on. Run: build/bench/synth_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "core/util/malloc_tuning.h"
#include "loaders/io/demon_codec.h"
#include "loaders/synth/synth_generator.h"

namespace regnet {
namespace {

const SynthGenerator& Generator(int width, int height, const char* motion) {
  static std::map<std::string, std::unique_ptr<SynthGenerator>> generators;
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  const std::string key =
      std::to_string(width) + "x" + std::to_string(height) + motion;
  auto& g = generators[key];
  if (!g) {
    TuneMalloc();  // as `regnet synth` does
    SynthOptions options;
    options.width = width;
    options.height = height;
    options.motion = SynthMotionPreset::ByName(motion);
    g = std::make_unique<SynthGenerator>(1, options);
    // Build the whole texture bank first: steady-state throughput, not
    // start-up.
    for (int k = 0; k < g->bank().size(); ++k) g->bank().Get(k);
  }
  return *g;
}

std::atomic<int64_t> next_index{0};

void BM_SynthGenerate(benchmark::State& state, const char* motion) {
  const SynthGenerator& generator =
      Generator(static_cast<int>(state.range(0)),
                static_cast<int>(state.range(1)), motion);
  for (auto _ : state) {
    ImagePair pair = generator.Generate(next_index++);
    benchmark::DoNotOptimize(pair.v0.image.data());
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK_CAPTURE(BM_SynthGenerate, demon, "demon")
    ->Args({256, 192})
    ->Threads(1)
    ->Threads(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SynthGenerate, small, "small")
    ->Args({256, 192})
    ->Threads(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SynthGenerate, demon, "demon")
    ->Args({640, 480})
    ->Threads(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// What the writer adds per view: WebP encoding of rendered 256x192 views at
// quality 90 with libwebp's effort `method` (state.range(0); `regnet synth`
// uses 0, libwebp's default is 4) and LZ4 float16 depth. Reports the mean
// PSNR of the decoded images and the bytes per image.
void BM_EncodeView(benchmark::State& state) {
  static const std::vector<Frame> views = [] {
    std::vector<Frame> out;
    const SynthGenerator& g = Generator(256, 192, "demon");
    for (int i = 0; i < 20; ++i) {
      ImagePair p = g.Generate(100000 + i);
      out.push_back(std::move(p.v0));
      out.push_back(std::move(p.v1));
    }
    return out;
  }();
  const int method = static_cast<int>(state.range(0));
  double psnr = 0.0, bytes = 0.0;
  int64_t count = 0;
  size_t k = 0;
  for (auto _ : state) {
    const Frame& view = views[k++ % views.size()];
    const std::vector<uint8_t> webp = EncodeWebp(view.image, 90, false, method);
    benchmark::DoNotOptimize(EncodeLz4HalfDepth(view.depth).data());
    state.PauseTiming();
    const ImageRgb8 decoded = DecodeWebp(webp.data(), webp.size(), "bench");
    double se = 0.0;
    for (size_t i = 0; i < decoded.size(); ++i) {
      const double e = static_cast<double>(decoded.data()[i]) -
                       static_cast<double>(view.image.data()[i]);
      se += e * e;
    }
    psnr += 10.0 * std::log10(255.0 * 255.0 / (se / decoded.size()));
    bytes += static_cast<double>(webp.size());
    ++count;
    state.ResumeTiming();
  }
  state.counters["psnr"] =
      psnr / static_cast<double>(std::max<int64_t>(count, 1));
  state.counters["bytes"] =
      bytes / static_cast<double>(std::max<int64_t>(count, 1));
}
BENCHMARK(BM_EncodeView)->Arg(4)->Arg(0)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace regnet

BENCHMARK_MAIN();
