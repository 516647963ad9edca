#include "core/solver/photometric_problem.h"

#include <utility>

#include "core/solver/photometric_host_solver.h"
#include "core/solver/photometric_pyramid.h"
#include "core/util/check.h"

namespace regnet {

struct PhotometricProblem::Impl {
  std::unique_ptr<PhotometricHostSolver> host;
};

PhotometricProblem::PhotometricProblem(const ImagePair& pair,
                                       const RegistrationOptions& options)
    : impl_(new Impl) {
  options.Check();
  std::vector<PhotometricLevel> pyramid = BuildPhotometricPyramid(
      pair, options.num_levels, options.width, options.height);
  impl_->host =
      std::make_unique<PhotometricHostSolver>(std::move(pyramid), options);
}

PhotometricProblem::~PhotometricProblem() = default;

int PhotometricProblem::NumLevels() const { return impl_->host->NumLevels(); }

int PhotometricProblem::LevelWidth(int level) const {
  REGNET_CHECK(level >= 0 && level < NumLevels()) << "no level " << level;
  return impl_->host->Level(level).image0.width();
}

int PhotometricProblem::LevelHeight(int level) const {
  REGNET_CHECK(level >= 0 && level < NumLevels()) << "no level " << level;
  return impl_->host->Level(level).image0.height();
}

std::vector<CostAndStep> PhotometricProblem::Evaluate(
    const std::vector<Rigid3d>& poses, int level, double lambda) const {
  REGNET_CHECK(level >= 0 && level < NumLevels())
      << "no level " << level << " (the problem has " << NumLevels() << ")";
  std::vector<CostAndStep> out(poses.size());
  for (size_t i = 0; i < poses.size(); ++i)
    out[i] = impl_->host->Evaluate(poses[i], level, lambda);
  return out;
}

CostAndStep PhotometricProblem::Evaluate(const Rigid3d& pose, int level,
                                         double lambda) const {
  return Evaluate(std::vector<Rigid3d>{pose}, level, lambda)[0];
}

Rigid3d PhotometricProblem::Solve(const Rigid3d& init,
                                  RegistrationSummary* summary) const {
  RegistrationSummary s;
  const Rigid3d pose = impl_->host->Solve(init, &s);
  if (summary != nullptr) *summary = std::move(s);
  // Never hand out a non-finite pose.
  if (!pose.rotation.allFinite() || !pose.translation.allFinite()) {
    if (summary != nullptr) {
      summary->termination = TerminationType::kFailure;
      summary->message = "non-finite pose";
    }
    return init;
  }
  return pose;
}

}  // namespace regnet
