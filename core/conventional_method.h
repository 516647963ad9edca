#pragma once

#include <memory>

#include "core/lm_solver.h"
#include "core/registration_method.h"

namespace regnet {

// The `conventional` method (PROTOCOL.md section 4, paper Sec. 4.2): grey-level
// residual, numerical Jacobian (Eq. 7), the engine's LM and pyramid (4 levels,
// MethodOptions::iterations_per_level per level), resized to MethodOptions'
// width x height when given. Needs v0's depth (RGB-D mode). Runs the fused
// host solver (PhotometricBackend::kHost); the LibTorch solver is the tested
// reference (RegistrationOptions::backend = kTorch through the second
// constructor).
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

}  // namespace regnet
