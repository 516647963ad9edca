// Milliseconds per pair of the direct RGB-D methods on the same DeMoN pairs, at
// the same resolution and iteration budget: `conventional`,
// `opencv-rgbd` and `open3d` at 320x240 and 640x480, 4 pyramid levels x 5
// iterations, one thread each, every pair starting from trial 0 of the `paper`
// distortion (seed 0). Reading and decoding the pairs is not timed; resizing to
// the working resolution is (every method does it inside Register).
//
// Run: build/bench/registration_bench --benchmark_counters_tabular=true
// Data: $REGNET_BENCH_DATA (a dataset path) or
// ../shared/data/demon/sun3d_dev.h5; $REGNET_BENCH_PAIRS pairs (default 8) from
// its start, each registered twice.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "core/eval/metrics.h"
#include "core/geometry/pose_distortion.h"
#include "core/methods/registration_method.h"
#include "loaders/io/dataset.h"

namespace regnet {
namespace {

struct BenchPair {
  ImagePair pair;
  Rigid3d init;
};

const std::vector<BenchPair>& Pairs() {
  static const std::vector<BenchPair> pairs = [] {
    const char* env = std::getenv("REGNET_BENCH_DATA");
    const std::string path =
        env ? env : std::string(REGNET_SHARED_DIR) + "/data/demon/sun3d_dev.h5";
    const char* count_env = std::getenv("REGNET_BENCH_PAIRS");
    const size_t count = count_env ? std::strtoul(count_env, nullptr, 10) : 8;
    auto dataset = OpenDataset(path);
    std::vector<BenchPair> out;
    const DistortionOptions distortion = DistortionOptions::Paper(0);
    for (size_t i = 0; i < dataset->NumPairs() && out.size() < count; ++i) {
      BenchPair p;
      p.pair = dataset->ReadPair(i);
      p.init = DistortedPose(p.pair.cam1_from_cam0(),
                             MeanValidDepth(p.pair.v0.depth), distortion,
                             p.pair.name, 0);
      out.push_back(std::move(p));
    }
    std::fprintf(stderr, "registration_bench: %zu pairs of %s\n", out.size(),
                 path.c_str());
    return out;
  }();
  return pairs;
}

void BM_Register(benchmark::State& state, const std::string& method_name) {
  const std::vector<BenchPair>& pairs = Pairs();
  if (pairs.empty()) {
    state.SkipWithError("no pairs (set REGNET_BENCH_DATA)");
    return;
  }
  MethodOptions options;
  options.width = static_cast<int>(state.range(0));
  options.height = static_cast<int>(state.range(1));
  options.iterations_per_level = 5;
  options.num_threads = 1;
  auto method = CreateRegistrationMethod(method_name, options);
  // Warm-up outside the timing (first-call allocations, thread pools).
  method->Register(pairs[0].pair, pairs[0].init);
  size_t next = 0;
  double sum_initial = 0.0, sum_final = 0.0;
  int failures = 0, successes = 0, counted = 0;
  for (auto _ : state) {
    const BenchPair& p = pairs[next++ % pairs.size()];
    const RegistrationResult r = method->Register(p.pair, p.init);
    state.PauseTiming();
    if (!r.summary.usable()) ++failures;
    const double before = ReprojectionErrorPercent(p.pair, p.init);
    const double after =
        ReprojectionErrorPercent(p.pair, r.cam1_from_cam0, r.depth0);
    if (std::isfinite(before) && std::isfinite(after)) {
      sum_initial += before;
      sum_final += after;
      ++counted;
    }
    if (after < kSuccessReprojectionPercent) ++successes;
    state.ResumeTiming();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["reproj0_%"] = counted ? sum_initial / counted : NAN;
  state.counters["reproj_%"] = counted ? sum_final / counted : NAN;
  state.counters["success"] = successes / n;
  state.counters["failures"] = failures;
}

void RegisterAll() {
  // Every pair twice per benchmark.
  const int64_t iterations =
      std::max<int64_t>(1, 2 * static_cast<int64_t>(Pairs().size()));
  for (const char* method : {"conventional", "opencv-rgbd", "open3d"}) {
    benchmark::RegisterBenchmark((std::string("BM_Register/") + method).c_str(),
                                 BM_Register, std::string(method))
        ->Args({320, 240})
        ->Args({640, 480})
        ->Iterations(iterations)
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  }
}

}  // namespace
}  // namespace regnet

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  regnet::RegisterAll();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
