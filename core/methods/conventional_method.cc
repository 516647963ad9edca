#include "core/methods/conventional_method.h"

#include <chrono>

#include "core/solver/photometric_problem.h"
#include "core/util/check.h"
#include "core/util/malloc_tuning.h"

namespace regnet {

RegistrationOptions ConventionalRegistrationOptions(
    const MethodOptions& options) {
  options.Check();
  RegistrationOptions r;
  r.num_levels = 4;
  r.iterations_per_level = options.iterations_per_level;
  r.width = options.width;
  r.height = options.height;
  r.num_threads = options.num_threads;
  r.adaptive_lambda = true;
  r.differentiable = false;
  // Inference only: the fused host solver
  // (core/solver/photometric_host_solver.h). No gradient threshold (it drops
  // whole flat regions and cost accuracy), but a point budget per level, the
  // best of each b x b block: at the default 20000 as accurate as every pixel
  // on the DeMoN dev pairs (docs/BENCHMARKS.md, point budget) with a quarter to
  // a sixteenth of the finest level's points.
  r.min_gradient = 0.0;
  r.max_points_per_level = options.conventional_max_points;
  r.Check();  // e.g. a budget below min_valid_pixels: refused up front
  return r;
}

ConventionalMethod::ConventionalMethod(const MethodOptions& options)
    : options_(ConventionalRegistrationOptions(options)) {
  REGNET_CHECK(options.mode == DepthMode::kRgbd)
      << "the conventional method needs v0's depth (rgbd mode), not mono mode";
  // Every pair allocates a pyramid, the interleaved f2 and the point arrays
  // (MBs): untuned glibc hands out fresh mmap / brk pages each time and the
  // page faults cost more than the solve (measured: 29 vs 5 ms CPU per pair at
  // 320x240).
  TuneMalloc();
}

ConventionalMethod::ConventionalMethod(const RegistrationOptions& options)
    : options_(options) {
  options_.Check();
  TuneMalloc();  // see above
}

RegistrationResult ConventionalMethod::Register(const ImagePair& pair,
                                                const Rigid3d& init) {
  return RegisterDirect(pair, init, options_);
}

RegistrationResult RegisterDirect(const ImagePair& pair, const Rigid3d& init,
                                  const RegistrationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  RegistrationResult result;
  result.cam1_from_cam0 = init;
  result.depth0 = pair.v0.depth;
  try {
    PhotometricProblem problem(pair, options);
    result.cam1_from_cam0 = problem.Solve(init, &result.summary);
  } catch (const Error& e) {
    result.summary = RegistrationSummary();
    result.summary.termination = TerminationType::kFailure;
    result.summary.message = e.what();
    result.cam1_from_cam0 = init;
  }
  result.summary.time_ms = std::chrono::duration<double, std::milli>(
                               std::chrono::steady_clock::now() - start)
                               .count();
  return result;
}

}  // namespace regnet
