#include "core/methods/registration_method.h"

#include <sstream>

#include "core/methods/classical_methods.h"
#include "core/methods/composed_method.h"
#include "core/methods/conventional_method.h"
#include "core/methods/learned_library.h"
#include "core/methods/learned_methods.h"
#include "core/methods/registration_verdict.h"
#include "core/util/check.h"

namespace regnet {

void MethodOptions::Check() const {
  REGNET_CHECK(iterations_per_level >= 0)
      << "iterations_per_level must be >= 0, got " << iterations_per_level;
  REGNET_CHECK(width >= 0 && height >= 0 && (width == 0) == (height == 0))
      << "working size must be both 0 or both positive, got " << width << "x"
      << height;
  REGNET_CHECK(num_threads >= 1) << "num_threads must be >= 1";
  REGNET_CHECK(conventional_max_points >= 0)
      << "conventional_max_points must be >= 0, got "
      << conventional_max_points;
}

std::vector<std::string> RegistrationMethodNames() {
  return {"conventional", "learned-feature", "regnet", "regnet-nj",
          "opencv-rgbd",  "open3d",          "sift",   "sift-pnp"};
}

namespace {

std::unique_ptr<RegistrationMethod> CreateUncheckedMethod(
    const std::string& name, const MethodOptions& options) {
  if (IsComposedMethodName(name)) return CreateComposedMethod(name, options);
  if (name == "conventional")
    return std::make_unique<ConventionalMethod>(options);
  if (name == "opencv-rgbd") return CreateOpenCvRgbdMethod(options);
  if (name == "open3d") return CreateOpen3dMethod(options);
  if (name == "sift") return CreateSiftMethod(options);
  if (name == "sift-pnp") return CreateSiftPnpMethod(options);
  if (IsLearnedMethodName(name))
    return GetLearnedLibrary().CreateMethod(name, options);
  std::ostringstream known;
  for (const auto& n : RegistrationMethodNames()) known << " " << n;
  REGNET_THROW() << "unknown or unavailable registration method '" << name
                 << "' (methods:" << known.str()
                 << ", or two of them composed as A+B)";
}

}  // namespace

std::unique_ptr<RegistrationMethod> CreateRegistrationMethod(
    const std::string& name, const MethodOptions& options) {
  options.Check();
  return WithVerdict(CreateUncheckedMethod(name, options), options.mode);
}

}  // namespace regnet
