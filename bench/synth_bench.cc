// Throughput of the synthetic pair generator (`regnet synth` without the
// writer): pairs rendered per second at 256x192, DeMoN motion, photometric
// changes on. Run: build/bench/synth_bench --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <atomic>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "loaders/synth_generator.h"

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

}  // namespace
}  // namespace regnet

BENCHMARK_MAIN();
