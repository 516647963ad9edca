#include "core/conventional_method.h"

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
  return r;
}

ConventionalMethod::ConventionalMethod(const MethodOptions& options)
    : options_(ConventionalRegistrationOptions(options)) {
  REGNET_CHECK(options.mode == DepthMode::kRgbd)
      << "the conventional method needs v0's depth (rgbd mode), not mono mode";
}

ConventionalMethod::ConventionalMethod(const RegistrationOptions& options)
    : options_(options) {
  options_.Check();
}

RegistrationResult ConventionalMethod::Register(const ImagePair& pair,
                                                const Rigid3d& init) {
  return RegisterDirect(pair, init, options_);
}

}  // namespace regnet
