#pragma once

#include <memory>

#include "core/methods/registration_method.h"
#include "core/solver/lm_options.h"

namespace regnet {

// The `conventional` method (docs/PROTOCOL.md section 4, paper Sec. 4.2):
// grey-level residual, numerical Jacobian (Eq. 7), the engine's LM and pyramid
// (4 levels, MethodOptions::iterations_per_level per level), resized to
// MethodOptions' width x height when given. Needs v0's depth (RGB-D mode). Runs
// the fused host solver through RegisterDirect.
class ConventionalMethod : public RegistrationMethod {
 public:
  explicit ConventionalMethod(const MethodOptions& options);
  // Full control over the solver (tests, benchmarks).
  explicit ConventionalMethod(const RegistrationOptions& options);

  std::string Name() const override { return "conventional"; }
  bool RequiresDepth() const override { return true; }
  RegistrationResult Register(const ImagePair& pair,
                              const Rigid3d& cam1_from_cam0_init) override;

  const RegistrationOptions& options() const { return options_; }

 private:
  RegistrationOptions options_;
};

// RegistrationOptions the conventional method derives from MethodOptions.
RegistrationOptions ConventionalRegistrationOptions(
    const MethodOptions& options);

// One-shot conventional registration (what the `conventional` method runs):
// never throws for a pair it cannot register (no depth, too few valid pixels);
// the summary says why and the pose is the initial one. result.depth0 is v0's
// stored depth. summary.time_ms covers the whole call.
RegistrationResult RegisterDirect(const ImagePair& pair,
                                  const Rigid3d& cam1_from_cam0_init,
                                  const RegistrationOptions& options);

}  // namespace regnet
