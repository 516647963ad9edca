// Accuracy and time of the conventional method against its point budget
// (RegistrationOptions::max_points_per_level), with opencv-rgbd on the same
// starts: every variant registers a start before the next start is drawn, so
// the machine's drift affects all alike. Prints a Markdown table.
//
// Run: build/bench/point_budget_bench [--size 320x240] [--pairs 10]
//        [--trials 10] [--budgets 0,20000]
// Data: the four DeMoN dev files in $REGNET_SHARED_DIR/data/demon, the first
// --pairs pairs of each, --trials `paper` starts per pair (seed 0).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/eval/metrics.h"
#include "core/geometry/pose_distortion.h"
#include "core/methods/conventional_method.h"
#include "core/methods/registration_method.h"
#include "core/nn/trainer.h"
#include "core/solver/photometric_host_solver.h"
#include "core/solver/photometric_pyramid.h"
#include "core/util/malloc_tuning.h"
#include "loaders/io/dataset.h"

namespace regnet {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Row {
  std::string name;
  double pyramid_ms = 0, setup_ms = 0, solve_ms = 0;
  double points = 0, error_sum = 0;
  int runs = 0, finite = 0, successes = 0;

  void Add(const ImagePair& pair, const Rigid3d& pose) {
    ++runs;
    const double e = ReprojectionErrorPercent(pair, pose);
    if (std::isfinite(e)) {
      error_sum += e;
      ++finite;
    }
    if (e < kSuccessReprojectionPercent) ++successes;
  }
};

int Usage(const char* argv0, int code) {
  std::fprintf(stderr,
               "usage: %s [--size WxH] [--pairs N] [--trials T] "
               "[--budgets B1,B2,...]\n"
               "  conventional with each point budget (0 = every pixel) and "
               "opencv-rgbd on the\n"
               "  same `paper` starts of the DeMoN dev pairs; prints ms per "
               "registration\n"
               "  (pyramid / solver set-up / solve), points over all levels, "
               "success at 5 %%\n"
               "  and the mean final reprojection error.\n",
               argv0);
  return code;
}

int Main(int argc, char** argv) {
  int width = 320, height = 240, pairs_per_file = 10, trials = 10;
  std::vector<int> budgets = {0, 20000};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "-h" || a == "--help") return Usage(argv[0], 0);
    if (i + 1 >= argc) return Usage(argv[0], 2);
    const std::string v = argv[++i];
    if (a == "--size") {
      if (std::sscanf(v.c_str(), "%dx%d", &width, &height) != 2)
        return Usage(argv[0], 2);
    } else if (a == "--pairs") {
      pairs_per_file = std::atoi(v.c_str());
    } else if (a == "--trials") {
      trials = std::atoi(v.c_str());
    } else if (a == "--budgets") {
      budgets.clear();
      std::stringstream ss(v);
      for (std::string item; std::getline(ss, item, ',');)
        budgets.push_back(std::atoi(item.c_str()));
    } else {
      return Usage(argv[0], 2);
    }
  }
  TuneMalloc();
  std::vector<ImagePair> pairs;
  for (const char* file :
       {"sun3d_dev.h5", "rgbd_dev.h5", "mvs_dev.h5", "scenes11_dev.h5"}) {
    auto dataset =
        OpenDataset(std::string(REGNET_SHARED_DIR) + "/data/demon/" + file);
    for (size_t i = 0;
         i < dataset->NumPairs() && i < static_cast<size_t>(pairs_per_file);
         ++i)
      pairs.push_back(dataset->ReadPair(i));
  }
  MethodOptions method_options;
  method_options.width = width;
  method_options.height = height;
  method_options.iterations_per_level = 5;
  method_options.num_threads = 1;
  std::vector<RegistrationOptions> variants;
  std::vector<Row> rows;
  for (const int budget : budgets) {
    RegistrationOptions o = ConventionalRegistrationOptions(method_options);
    o.max_points_per_level = budget;
    o.Check();
    variants.push_back(o);
    rows.push_back({"conventional, budget " + std::to_string(budget)});
  }
  auto opencv = CreateRegistrationMethod("opencv-rgbd", method_options);
  rows.push_back({"opencv-rgbd"});
  const DistortionOptions distortion = DistortionOptions::Paper(0);
  for (size_t p = 0; p < pairs.size(); ++p) {
    const ImagePair& pair = pairs[p];
    const double mean_depth = MeanValidDepth(pair.v0.depth);
    std::fprintf(stderr, "\rpair %zu / %zu", p + 1, pairs.size());
    for (int t = 0; t < trials; ++t) {
      const Rigid3d init = DistortedPose(pair.cam1_from_cam0(), mean_depth,
                                         distortion, pair.name, t);
      // The order rotates with the start, so that no variant always runs
      // right after another one (cache state).
      for (size_t k = 0; k <= variants.size(); ++k) {
        const size_t v = (k + t) % (variants.size() + 1);
        if (v == variants.size()) {
          const auto a = Clock::now();
          const Rigid3d pose = opencv->Register(pair, init).cam1_from_cam0;
          rows[v].solve_ms += Ms(a, Clock::now());
          rows[v].Add(pair, pose);
          continue;
        }
        const RegistrationOptions& o = variants[v];
        const auto a = Clock::now();
        auto pyramid =
            BuildPhotometricPyramid(pair, o.num_levels, o.width, o.height);
        const auto b = Clock::now();
        const PhotometricHostSolver solver(std::move(pyramid), o);
        const auto c = Clock::now();
        RegistrationSummary summary;
        const Rigid3d pose = solver.Solve(init, &summary);
        const auto d = Clock::now();
        rows[v].pyramid_ms += Ms(a, b);
        rows[v].setup_ms += Ms(b, c);
        rows[v].solve_ms += Ms(c, d);
        for (int l = 0; l < solver.NumLevels(); ++l)
          rows[v].points += solver.NumSelectedPixels(l);
        rows[v].Add(pair, pose);
      }
    }
  }
  std::fprintf(stderr, "\n");
  std::printf("%dx%d, %zu pairs x %d starts\n\n", width, height, pairs.size(),
              trials);
  std::printf(
      "| method | ms total | pyramid | set-up | solve | points | success | "
      "mean %% |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  for (const Row& r : rows) {
    const double n = std::max(r.runs, 1);
    std::printf("| %s | %.2f | %.2f | %.2f | %.2f | %.0f | %.3f | %.3f |\n",
                r.name.c_str(), (r.pyramid_ms + r.setup_ms + r.solve_ms) / n,
                r.pyramid_ms / n, r.setup_ms / n, r.solve_ms / n, r.points / n,
                r.successes / n, r.finite ? r.error_sum / r.finite : NAN);
  }
  return 0;
}

}  // namespace
}  // namespace regnet

int main(int argc, char** argv) { return regnet::Main(argc, argv); }
