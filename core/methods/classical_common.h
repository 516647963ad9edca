#pragma once

// Internal helpers shared by the classical methods (classical_methods.cc,
// open3d_method.cc). Plain regnet types only.

#include <chrono>
#include <string>

#include "core/geometry/image_pair.h"
#include "core/methods/registration_method.h"

namespace regnet {
namespace internal {

// A copy of `pair` at width x height (0 x 0 = unchanged): images by area
// averaging (linear when enlarging), depth by nearest neighbour, cameras
// scaled.
ImagePair ResizePairForMethod(const ImagePair& pair, int width, int height);

// Largest finite, > 0 value of a depth map; 0 when there is none.
double MaxValidDepth(const ImageF& depth);

// A result holding the initial pose and a failure summary.
RegistrationResult FailureResult(const Rigid3d& init,
                                 const std::string& message);

// Milliseconds since `start`.
inline double MillisecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now() - start)
      .count();
}

// The classical methods all report the wall time of the whole registration
// (resizing included): subclasses implement Run, Register times it.
class TimedMethod : public RegistrationMethod {
 public:
  RegistrationResult Register(const ImagePair& pair,
                              const Rigid3d& init) final {
    const auto start = std::chrono::steady_clock::now();
    RegistrationResult result = Run(pair, init);
    result.summary.time_ms = MillisecondsSince(start);
    return result;
  }

 protected:
  virtual RegistrationResult Run(const ImagePair& pair,
                                 const Rigid3d& init) const = 0;
};

}  // namespace internal
}  // namespace regnet
