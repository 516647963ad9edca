#include "core/solver/lm_strategy.h"

#include <Eigen/LU>
#include <algorithm>

namespace regnet {

Vector6d DampedStep(const Matrix6d& hessian, const Vector6d& gradient,
                    double lambda, DampingType damping) {
  const Vector6d diag = hessian.diagonal();
  Matrix6d a = hessian;
  if (damping == DampingType::kIdentity) {
    a.diagonal().array() += lambda;
  } else {
    a.diagonal() += lambda * diag;
  }
  a.diagonal().array() +=
      diag.sum() / 6.0 * kLmRelativeRegularizer + kLmAbsoluteRegularizer;
  const Vector6d x = a.partialPivLu().solve(gradient);
  return -x;
}

LmStrategy::LmStrategy(const RegistrationOptions& options)
    : adaptive_(options.adaptive_lambda),
      min_valid_pixels_(options.min_valid_pixels),
      lambda_up_(options.lambda_up),
      lambda_down_(options.lambda_down),
      min_lambda_(options.min_lambda),
      max_lambda_(options.max_lambda),
      step_tolerance_(options.step_tolerance),
      cost_tolerance_(options.cost_tolerance),
      damping_(options.damping),
      lambda_(options.initial_lambda) {}

Vector6d LmStrategy::ComputeStep(const Matrix6d& hessian,
                                 const Vector6d& gradient) const {
  return DampedStep(hessian, gradient, lambda_, damping_);
}

LmStepVerdict LmStrategy::Update(double cost, double new_cost,
                                 int new_num_valid, double step_norm) {
  LmStepVerdict v;
  const bool enough = new_num_valid >= min_valid_pixels_;
  if (!adaptive_) {
    v.accepted = enough;
    v.too_few_valid_pixels = !enough;
    return v;
  }
  v.accepted = enough && new_cost < cost;
  lambda_ =
      std::clamp(v.accepted ? lambda_ * lambda_down_ : lambda_ * lambda_up_,
                 min_lambda_, std::max(max_lambda_ * 10.0, min_lambda_));
  v.converged = step_norm < step_tolerance_ ||
                (v.accepted && cost - new_cost < cost_tolerance_ * cost) ||
                lambda_ > max_lambda_;
  return v;
}

}  // namespace regnet
