#include "core/eval/eval_options.h"

#include <cmath>
#include <set>

#include "core/util/check.h"

namespace regnet {

const char* DepthModeName(DepthMode mode) {
  return mode == DepthMode::kRgbd ? "rgbd" : "mono";
}

DepthMode ParseDepthMode(const std::string& name) {
  if (name == "rgbd") return DepthMode::kRgbd;
  if (name == "mono") return DepthMode::kMono;
  REGNET_THROW() << "mode must be rgbd or mono, got '" << name << "'";
}

void EvaluationOptions::Check() const {
  REGNET_CHECK(!methods.empty()) << "evaluation: no methods given";
  std::set<std::string> unique(methods.begin(), methods.end());
  REGNET_CHECK(unique.size() == methods.size())
      << "evaluation: a method is listed twice";
  for (const auto& m : methods) {
    REGNET_CHECK(!m.empty()) << "evaluation: empty method name";
  }
  REGNET_CHECK(num_trials >= 0)
      << "evaluation: trials must be >= 0, got " << num_trials;
  REGNET_CHECK(iterations_per_level >= 0)
      << "evaluation: iterations per level must be >= 0, got "
      << iterations_per_level;
  REGNET_CHECK(conventional_max_points >= 0)
      << "evaluation: conventional's point budget must be >= 0, got "
      << conventional_max_points;
  REGNET_CHECK(std::isfinite(success_threshold_pct) &&
               success_threshold_pct > 0)
      << "evaluation: success threshold must be > 0, got "
      << success_threshold_pct;
  REGNET_CHECK(width >= 0 && height >= 0 && (width == 0) == (height == 0))
      << "evaluation: size must be both 0 or both positive, got " << width
      << "x" << height;
  REGNET_CHECK(num_jobs >= 1)
      << "evaluation: jobs must be >= 1, got " << num_jobs;
  REGNET_CHECK(threads_per_method >= 1)
      << "evaluation: threads per method must be >= 1";
  REGNET_CHECK(shard_count >= 1 && shard_index >= 1 &&
               shard_index <= shard_count)
      << "evaluation: shard must be k/n with 1 <= k <= n, got " << shard_index
      << "/" << shard_count;
}

DistortionOptions EvaluationOptions::Distortion() const {
  return DistortionOptions::Preset(preset, seed);
}

MethodOptions EvaluationOptions::MethodOptionsForRun() const {
  MethodOptions m;
  m.mode = mode;
  m.iterations_per_level = iterations_per_level;
  m.conventional_max_points = conventional_max_points;
  m.width = width;
  m.height = height;
  m.model_path = model_path;
  m.num_threads = threads_per_method;
  return m;
}

}  // namespace regnet
