#include "core/methods/registration_verdict.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>

#include "core/geometry/image_ops.h"
#include "core/solver/photometric_problem.h"
#include "core/solver/photometric_pyramid.h"
#include "core/util/check.h"

namespace regnet {
namespace {

// Mean and variance of a grey image over the pixels where `mask` (optional,
// same size) is > 0.
void MeanAndVariance(const ImageF& grey, const ImageF* mask, double* mean,
                     double* variance) {
  double sum = 0.0, sum2 = 0.0;
  int64_t n = 0;
  for (int y = 0; y < grey.height(); ++y) {
    for (int x = 0; x < grey.width(); ++x) {
      if (mask != nullptr && !(mask->at(x, y) > 0.0f)) continue;
      const double g = grey.at(x, y);
      sum += g;
      sum2 += g * g;
      ++n;
    }
  }
  *mean = n > 0 ? sum / n : 0.0;
  *variance = n > 0 ? std::max(0.0, sum2 / n - *mean * *mean) : 0.0;
}

int CountValidDepth(const ImageF& depth) {
  int n = 0;
  for (int y = 0; y < depth.height(); ++y)
    for (int x = 0; x < depth.width(); ++x)
      n += std::isfinite(depth.at(x, y)) && depth.at(x, y) > 0.0f;
  return n;
}

// Overlap and photometric checks at the result's pose with depth0.
// The check at `pose`; for a translation known only up to scale, at the scale
// (from 0.2 % to 100 % of v0's mean depth, geometric steps) whose cost is
// lowest among those keeping at least half of the identity's valid pixels.
CostAndStep BestScaledPose(const PhotometricProblem& problem,
                           const Rigid3d& pose, const ImageF& depth0,
                           bool up_to_scale, const CostAndStep& at_identity) {
  if (!up_to_scale) return problem.Evaluate(pose, 0, 0.0);
  double sum = 0.0;
  int n = 0;
  for (int y = 0; y < depth0.height(); ++y)
    for (int x = 0; x < depth0.width(); ++x)
      if (std::isfinite(depth0.at(x, y)) && depth0.at(x, y) > 0.0f) {
        sum += depth0.at(x, y);
        ++n;
      }
  const double mean_depth = n > 0 ? sum / n : 1.0;
  CostAndStep best;
  constexpr int kSteps = 28;
  for (int i = 0; i < kSteps; ++i) {
    const double scale =
        mean_depth * 0.002 * std::pow(500.0, i / (kSteps - 1.0));
    Rigid3d scaled = pose;
    scaled.translation = pose.translation.normalized() * scale;
    const CostAndStep c = problem.Evaluate(scaled, 0, 0.0);
    if (!c.valid || c.num_valid < at_identity.num_valid / 2) continue;
    if (!best.valid || c.cost < best.cost) best = c;
  }
  return best.valid ? best : problem.Evaluate(pose, 0, 0.0);
}

void CheckPose(const ImagePair& pair, const ImageF& depth0, const Rigid3d& pose,
               bool up_to_scale, const VerdictOptions& o,
               RegistrationVerdict* v) {
  int w = 0, h = 0;
  CheckSize(pair.v0.image.width(), pair.v0.image.height(), o.check_width, &w,
            &h);
  ImagePair p = pair;
  p.v0.depth = depth0;
  RegistrationOptions ro;
  ro.num_levels = 1;
  ro.width = w;
  ro.height = h;
  std::unique_ptr<PhotometricProblem> problem;
  try {
    problem = std::make_unique<PhotometricProblem>(p, ro);
  } catch (const Error& e) {
    v->reason = std::string("the photometric check cannot run: ") + e.what();
    return;
  }
  v->checked = true;
  const CostAndStep at_identity = problem->Evaluate(Rigid3d(), 0, 0.0);
  const CostAndStep at_pose =
      BestScaledPose(*problem, pose, depth0, up_to_scale, at_identity);
  v->overlap =
      at_identity.num_valid > 0
          ? static_cast<double>(at_pose.num_valid) / at_identity.num_valid
          : 0.0;
  v->cost = at_pose.cost;
  const ImageF g0 = GreyImage(pair.v0.image, w, h);
  const ImageF g1 = GreyImage(pair.v1.image, w, h);
  const ImageF d0 = SanitizedDepth(depth0, w, h);
  double m0, var0, m1, var1;
  MeanAndVariance(g0, &d0, &m0, &var0);
  MeanAndVariance(g1, nullptr, &m1, &var1);
  v->unrelated_cost = var0 + var1 + (m0 - m1) * (m0 - m1);
  std::ostringstream why;
  if (!at_pose.valid || v->overlap < o.min_overlap) {
    why << "only " << std::lround(100.0 * v->overlap)
        << " % of v0's pixels land inside v1 (at least "
        << std::lround(100.0 * o.min_overlap) << " % needed)";
  } else if (v->cost > o.max_unrelated_cost_ratio * v->unrelated_cost) {
    why << "the photometric residual is "
        << std::lround(100.0 * v->cost / std::max(v->unrelated_cost, 1e-12))
        << " % of that of unrelated views (at most "
        << std::lround(100.0 * o.max_unrelated_cost_ratio) << " % trusted)";
  }
  v->reason = why.str();
}

std::string PairPrefix(const ImagePair& pair) {
  return pair.name.empty() ? "" : "pair '" + pair.name + "': ";
}

class VerdictMethod : public RegistrationMethod {
 public:
  VerdictMethod(std::unique_ptr<RegistrationMethod> method, DepthMode mode,
                const VerdictOptions& options)
      : method_(std::move(method)), mode_(mode), options_(options) {
    options_.Check();
  }
  std::string Name() const override { return method_->Name(); }
  bool RequiresDepth() const override { return method_->RequiresDepth(); }

  RegistrationResult Register(const ImagePair& pair,
                              const Rigid3d& init) override {
    const auto start = std::chrono::steady_clock::now();
    const std::string degenerate = DegenerateInputReason(pair, mode_, options_);
    if (!degenerate.empty()) {
      RegistrationResult r;
      r.cam1_from_cam0 = init;
      r.summary.termination = TerminationType::kFailure;
      r.summary.message = PairPrefix(pair) + "degenerate input: " + degenerate;
      r.verdict.reason = r.summary.message;
      return r;
    }
    RegistrationResult r = method_->Register(pair, init);
    r.verdict = JudgeRegistration(pair, r, mode_, options_);
    if (!r.verdict.trusted && r.summary.usable()) {
      r.summary.termination = TerminationType::kFailure;
      r.summary.message =
          PairPrefix(pair) + "untrusted pose: " + r.verdict.reason +
          (r.summary.message.empty() ? "" : " (" + r.summary.message + ")");
    }
    r.summary.time_ms = std::chrono::duration<double, std::milli>(
                            std::chrono::steady_clock::now() - start)
                            .count();
    return r;
  }

 private:
  std::unique_ptr<RegistrationMethod> method_;
  DepthMode mode_;
  VerdictOptions options_;
};

}  // namespace

void VerdictOptions::Check() const {
  REGNET_CHECK(check_width >= 8)
      << "check_width must be >= 8, got " << check_width;
  REGNET_CHECK(min_image_size >= 1)
      << "min_image_size must be >= 1, got " << min_image_size;
  REGNET_CHECK(min_grey_stddev >= 0.0 && min_valid_depth_pixels >= 0)
      << "texture and depth thresholds must be >= 0";
  REGNET_CHECK(min_overlap >= 0.0 && min_overlap <= 1.0)
      << "min_overlap must be in [0, 1], got " << min_overlap;
  REGNET_CHECK(max_unrelated_cost_ratio > 0.0)
      << "max_unrelated_cost_ratio must be > 0, got "
      << max_unrelated_cost_ratio;
}

std::string DegenerateInputReason(const ImagePair& pair, DepthMode mode,
                                  const VerdictOptions& o) {
  std::ostringstream why;
  const Frame* views[2] = {&pair.v0, &pair.v1};
  for (int i = 0; i < 2; ++i) {
    const ImageRgb8& image = views[i]->image;
    if (image.width() < o.min_image_size || image.height() < o.min_image_size) {
      why << "v" << i << " is " << image.width() << "x" << image.height()
          << " pixels (at least " << o.min_image_size << " per side needed)";
      return why.str();
    }
  }
  for (int i = 0; i < 2; ++i) {
    int w = 0, h = 0;
    CheckSize(views[i]->image.width(), views[i]->image.height(), o.check_width,
              &w, &h);
    double mean, variance;
    MeanAndVariance(GreyImage(views[i]->image, w, h), nullptr, &mean,
                    &variance);
    if (std::sqrt(variance) < o.min_grey_stddev) {
      why << "v" << i << " has no texture (grey-level standard deviation "
          << std::sqrt(variance) * 255.0 << " / 255)";
      return why.str();
    }
  }
  if (mode == DepthMode::kRgbd) {
    const int n = pair.v0.depth.empty() ? 0 : CountValidDepth(pair.v0.depth);
    if (n < o.min_valid_depth_pixels) {
      why << "v0 has " << n << " pixels with valid depth (at least "
          << o.min_valid_depth_pixels << " needed in rgbd mode)";
      return why.str();
    }
  }
  return "";
}

RegistrationVerdict JudgeRegistration(const ImagePair& pair,
                                      const RegistrationResult& result,
                                      DepthMode mode, const VerdictOptions& o) {
  RegistrationVerdict v;
  if (!result.summary.usable()) {
    v.reason = "the method failed: " + result.summary.message;
    return v;
  }
  const Rigid3d& pose = result.cam1_from_cam0;
  if (!pose.rotation.allFinite() || !pose.translation.allFinite()) {
    v.reason = "non-finite pose";
    return v;
  }
  const ImageF& depth0 =
      mode == DepthMode::kRgbd ? pair.v0.depth : result.depth0;
  if (!depth0.empty() && depth0.width() == pair.v0.image.width() &&
      depth0.height() == pair.v0.image.height()) {
    CheckPose(pair, depth0, pose, result.translation_up_to_scale, o, &v);
  }
  v.trusted = v.reason.empty();
  return v;
}

std::unique_ptr<RegistrationMethod> WithVerdict(
    std::unique_ptr<RegistrationMethod> method, DepthMode mode,
    const VerdictOptions& options) {
  return std::make_unique<VerdictMethod>(std::move(method), mode, options);
}

void CheckSize(int width, int height, int check_width, int* w, int* h) {
  *w = std::min(check_width, width);
  *h = std::max(1, static_cast<int>(std::lround(static_cast<double>(height) *
                                                *w / std::max(1, width))));
}

}  // namespace regnet
