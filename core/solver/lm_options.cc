#include "core/solver/lm_options.h"

#include <cmath>

#include "core/util/check.h"

namespace regnet {

void RegistrationOptions::Check() const {
  REGNET_CHECK(num_levels >= 1)
      << "num_levels must be >= 1, got " << num_levels;
  REGNET_CHECK(iterations_per_level >= 0)
      << "iterations_per_level must be >= 0, got " << iterations_per_level;
  REGNET_CHECK(initial_lambda >= 0.0 && std::isfinite(initial_lambda))
      << "initial_lambda must be finite and >= 0, got " << initial_lambda;
  REGNET_CHECK(lambda_up >= 1.0) << "lambda_up must be >= 1, got " << lambda_up;
  REGNET_CHECK(lambda_down > 0.0 && lambda_down <= 1.0)
      << "lambda_down must be in (0, 1], got " << lambda_down;
  REGNET_CHECK(min_lambda >= 0.0 && max_lambda > min_lambda)
      << "need 0 <= min_lambda < max_lambda, got " << min_lambda << ", "
      << max_lambda;
  REGNET_CHECK(min_valid_pixels >= 1)
      << "min_valid_pixels must be >= 1, got " << min_valid_pixels;
  REGNET_CHECK(step_tolerance >= 0.0 && cost_tolerance >= 0.0)
      << "tolerances must be >= 0";
  REGNET_CHECK(min_z > 0.0) << "min_z must be > 0, got " << min_z;
  REGNET_CHECK(width >= 0 && height >= 0 && (width == 0) == (height == 0))
      << "working size must be both 0 or both positive, got " << width << "x"
      << height;
  REGNET_CHECK(num_threads >= 0) << "num_threads must be >= 0";
  REGNET_CHECK(min_gradient >= 0.0 && std::isfinite(min_gradient))
      << "min_gradient must be finite and >= 0, got " << min_gradient;
  REGNET_CHECK(max_points_per_level == 0 ||
               max_points_per_level >= min_valid_pixels)
      << "max_points_per_level must be 0 (every pixel) or at least "
         "min_valid_pixels ("
      << min_valid_pixels << "), got " << max_points_per_level;
}

}  // namespace regnet
