#include "core/methods/composed_method.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <utility>
#include <vector>

#include "core/methods/registration_verdict.h"
#include "core/solver/photometric_host_solver.h"
#include "core/solver/photometric_pyramid.h"
#include "core/util/check.h"

namespace regnet {
namespace {

// A candidate pose with its photometric check.
struct Candidate {
  Rigid3d pose;
  bool valid = false;
  double cost = 0.0;
  int num_valid = 0;
};

// The photometric comparison of two candidate poses of one pair, warping with
// one depth map of v0 (the conventional problem at one level, Eq. 1 with grey
// levels). Both are scored on the pixels valid at both poses, by the variance
// of the residual (a mean brightness change between the views costs nothing).
class PhotometricCheck {
 public:
  // No check (Compare leaves both invalid) when depth0 is empty or the pair
  // cannot be evaluated.
  PhotometricCheck(const ImagePair& pair, const ImageF& depth0,
                   int check_width) {
    const int w = pair.v0.image.width(), h = pair.v0.image.height();
    if (depth0.empty() || w <= 0 || h <= 0) return;
    ImagePair with_depth = pair;
    with_depth.v0.depth = depth0;
    RegistrationOptions o;
    o.num_levels = 1;
    CheckSize(w, h, check_width, &o.width, &o.height);
    try {
      solver_ = std::make_unique<PhotometricHostSolver>(
          BuildPhotometricPyramid(with_depth, 1, o.width, o.height), o);
    } catch (const Error&) {
      solver_.reset();  // e.g. no valid depth: no check
    }
  }

  bool enabled() const { return solver_ != nullptr; }

  // Fills a and b (their poses set by the caller) with their costs on the
  // common valid pixels and their own valid counts.
  void Compare(Candidate* a, Candidate* b) const {
    if (!solver_ || !Finite(a->pose) || !Finite(b->pose)) return;
    const std::vector<PhotometricTerm> ta = solver_->Terms(a->pose, 0);
    const std::vector<PhotometricTerm> tb = solver_->Terms(b->pose, 0);
    double sa = 0, sa2 = 0, sb = 0, sb2 = 0;
    int common = 0;
    a->num_valid = b->num_valid = 0;
    for (size_t i = 0; i < ta.size(); ++i) {
      a->num_valid += ta[i].valid;
      b->num_valid += tb[i].valid;
      if (!ta[i].valid || !tb[i].valid) continue;
      sa += ta[i].residual;
      sa2 += ta[i].residual * ta[i].residual;
      sb += tb[i].residual;
      sb2 += tb[i].residual * tb[i].residual;
      ++common;
    }
    if (common < kMinCommonPixels) return;
    a->valid = b->valid = true;
    a->cost = sa2 / common - (sa / common) * (sa / common);
    b->cost = sb2 / common - (sb / common) * (sb / common);
  }

 private:
  static constexpr int kMinCommonPixels = 64;
  static bool Finite(const Rigid3d& p) {
    return p.rotation.allFinite() && p.translation.allFinite();
  }
  std::unique_ptr<PhotometricHostSolver> solver_;
};

// Mean displacement, in % of v1's width, between the projections of v0's
// pixels with depth under two poses (a grid of at most 64 x 48 samples).
double DisplacementPercent(const ImagePair& pair, const ImageF& depth0,
                           const Rigid3d& a, const Rigid3d& b) {
  const int w = depth0.width(), h = depth0.height();
  if (w <= 0 || h <= 0 || pair.v1.image.width() <= 0) return 0.0;
  const int step = std::max(1, std::max(w / 64, h / 48));
  double sum = 0.0;
  int n = 0;
  for (int y = step / 2; y < h; y += step) {
    for (int x = step / 2; x < w; x += step) {
      const double z = depth0.at(x, y);
      if (!(z > 0.0) || !std::isfinite(z)) continue;
      const Eigen::Vector3d p = pair.v0.camera.Unproject({x + 0.5, y + 0.5}, z);
      const Eigen::Vector3d pa = a * p, pb = b * p;
      if (pa.z() <= 0.0 || pb.z() <= 0.0) continue;
      sum += (pair.v1.camera.Project(pa) - pair.v1.camera.Project(pb)).norm();
      ++n;
    }
  }
  return n > 0 ? 100.0 * sum / n / pair.v1.image.width() : 0.0;
}

// True when `b` is better than `a` by the check: enough valid pixels and a
// cost at least `margin` (a fraction) below a's.
bool Improves(const Candidate& b, const Candidate& a,
              const ComposedMethodOptions& o) {
  return b.valid && a.valid && b.num_valid >= o.min_valid_ratio * a.num_valid &&
         b.cost <= (1.0 - o.min_improvement) * a.cost;
}

StageResult MakeStage(const std::string& method, const std::string& start,
                      const RegistrationResult& r, const Candidate& check) {
  StageResult s;
  s.method = method;
  s.start = start;
  s.cam1_from_cam0 = r.cam1_from_cam0;
  s.summary = r.summary;
  s.summary.iterations.clear();  // the kept stage's trace is the result's
  s.check_valid = check.valid;
  s.check_cost = check.cost;
  s.check_num_valid = check.num_valid;
  return s;
}

}  // namespace

void ComposedMethodOptions::Check() const {
  REGNET_CHECK(check_width >= 8)
      << "check_width must be >= 8, got " << check_width;
  REGNET_CHECK(min_valid_ratio >= 0.0 && min_valid_ratio <= 1.0)
      << "min_valid_ratio must be in [0, 1], got " << min_valid_ratio;
  REGNET_CHECK(max_refinement_percent > 0.0)
      << "max_refinement_percent must be > 0, got " << max_refinement_percent;
  REGNET_CHECK(min_improvement >= 0.0 && min_improvement < 1.0)
      << "min_improvement must be in [0, 1), got " << min_improvement;
}

ComposedMethod::ComposedMethod(std::unique_ptr<RegistrationMethod> first,
                               std::unique_ptr<RegistrationMethod> second,
                               const ComposedMethodOptions& options)
    : first_(std::move(first)), second_(std::move(second)), options_(options) {
  REGNET_CHECK(first_ && second_) << "a composed method needs two stages";
  options_.Check();
}

std::string ComposedMethod::Name() const {
  return first_->Name() + "+" + second_->Name();
}

bool ComposedMethod::RequiresDepth() const {
  return first_->RequiresDepth() || second_->RequiresDepth();
}

RegistrationResult ComposedMethod::Register(const ImagePair& pair,
                                            const Rigid3d& init) {
  const auto start_time = std::chrono::steady_clock::now();
  const bool rgbd = options_.mode == DepthMode::kRgbd;
  const double ratio = options_.min_valid_ratio;

  // Stage A, and whether its pose is a better start than the caller's.
  const RegistrationResult a = first_->Register(pair, init);
  const PhotometricCheck check_a(pair, rgbd ? pair.v0.depth : a.depth0,
                                 options_.check_width);
  Candidate init_a{init}, cand_a{a.cam1_from_cam0};
  check_a.Compare(&init_a, &cand_a);
  // A's pose is refused only when the check says it is clearly worse.
  const bool a_trusted =
      a.summary.usable() &&
      !(check_a.enabled() && Improves(init_a, cand_a, options_));

  // Stage B from A's pose, or from the initial pose when A is not trusted.
  const Rigid3d& b_start = a_trusted ? a.cam1_from_cam0 : init;
  const RegistrationResult b = second_->Register(pair, b_start);
  const ImageF& depth_b =
      rgbd ? pair.v0.depth : (b.depth0.empty() ? a.depth0 : b.depth0);
  const PhotometricCheck check_b(pair, depth_b, options_.check_width);
  Candidate start_b{b_start}, cand_b{b.cam1_from_cam0};
  check_b.Compare(&start_b, &cand_b);
  // B's pose replaces a trusted A's only when it is clearly better; from the
  // initial pose (A failed) any success of B is kept unless clearly worse.
  // A refinement of a trusted A is a correction inside A's basin: a B that
  // moves v0's pixels by more than max_refinement_percent on average has
  // left it.
  const bool b_in_basin =
      !a_trusted || depth_b.empty() ||
      DisplacementPercent(pair, depth_b, b_start, b.cam1_from_cam0) <=
          options_.max_refinement_percent;
  const bool b_kept = b.summary.usable() && b_in_basin &&
                      (!check_b.enabled() ||
                       (a_trusted ? Improves(cand_b, start_b, options_)
                                  : !Improves(start_b, cand_b, options_)));

  RegistrationResult out;
  out.stages.push_back(MakeStage(first_->Name(), "init", a, cand_a));
  out.stages.push_back(MakeStage(
      second_->Name(), a_trusted ? first_->Name() : "init", b, cand_b));
  std::ostringstream why;
  if (b_kept) {
    out.kept_stage = 1;
    out.cam1_from_cam0 = b.cam1_from_cam0;
    // The depth and the initial depth of one stage, so that both depth
    // errors describe the same refinement.
    const RegistrationResult& with_depth = b.depth0.empty() ? a : b;
    out.depth0 = with_depth.depth0;
    out.initial_depth0 = with_depth.initial_depth0;
    out.summary = b.summary;
    why << "kept " << second_->Name();
  } else if (a_trusted) {
    out.kept_stage = 0;
    out.cam1_from_cam0 = a.cam1_from_cam0;
    out.depth0 = a.depth0;
    out.initial_depth0 = a.initial_depth0;
    out.summary = a.summary;
    why << "kept " << first_->Name() << ": " << second_->Name()
        << (b.summary.usable() ? " raised the photometric cost" : " failed");
  } else {
    out.kept_stage = -1;
    out.cam1_from_cam0 = init;
    out.depth0 = rgbd ? pair.v0.depth : ImageF();
    out.summary = RegistrationSummary();
    out.summary.termination = TerminationType::kFailure;
    why << "kept the initial pose: neither stage improved on it";
  }
  if (!a_trusted) {
    why << "; " << first_->Name()
        << (a.summary.usable() ? " raised the photometric cost" : " failed")
        << ", so " << second_->Name() << " started from the initial pose";
  }
  if (!out.summary.message.empty()) why << " (" << out.summary.message << ")";
  out.summary.message = why.str();
  out.summary.time_ms = std::chrono::duration<double, std::milli>(
                            std::chrono::steady_clock::now() - start_time)
                            .count();
  return out;
}

bool IsComposedMethodName(const std::string& name) {
  return name.find('+') != std::string::npos;
}

std::unique_ptr<RegistrationMethod> CreateComposedMethod(
    const std::string& name, const MethodOptions& options) {
  const size_t plus = name.find('+');
  REGNET_CHECK(plus != std::string::npos)
      << "'" << name << "' is not a composition A+B";
  const std::string first = name.substr(0, plus);
  const std::string second = name.substr(plus + 1);
  REGNET_CHECK(!first.empty() && !second.empty() &&
               second.find('+') == std::string::npos)
      << "composed method '" << name
      << "' must name exactly two methods, as A+B";
  ComposedMethodOptions co;
  co.mode = options.mode;
  return std::make_unique<ComposedMethod>(
      CreateRegistrationMethod(first, options),
      CreateRegistrationMethod(second, options), co);
}

}  // namespace regnet
