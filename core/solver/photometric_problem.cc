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
  return impl_->host->Evaluate(poses, level, lambda);
}

CostAndStep PhotometricProblem::Evaluate(const Rigid3d& pose, int level,
                                         double lambda) const {
  return Evaluate(std::vector<Rigid3d>{pose}, level, lambda)[0];
}

namespace {

// Never hands out a non-finite pose: `init` with a kFailure summary instead.
Rigid3d FinitePoseOrInit(const Rigid3d& pose, const Rigid3d& init,
                         RegistrationSummary s, RegistrationSummary* summary) {
  const bool finite = pose.rotation.allFinite() && pose.translation.allFinite();
  if (!finite) {
    s.termination = TerminationType::kFailure;
    s.message = "non-finite pose";
  }
  if (summary != nullptr) *summary = std::move(s);
  return finite ? pose : init;
}

}  // namespace

Rigid3d PhotometricProblem::Solve(const Rigid3d& init,
                                  RegistrationSummary* summary) const {
  RegistrationSummary s;
  const Rigid3d pose = impl_->host->Solve(init, &s);
  return FinitePoseOrInit(pose, init, std::move(s), summary);
}

Rigid3d PhotometricProblem::SolveLevel(const Rigid3d& init, int level,
                                       RegistrationSummary* summary) const {
  RegistrationSummary s;
  const Rigid3d pose = impl_->host->SolveLevel(init, level, &s);
  return FinitePoseOrInit(pose, init, std::move(s), summary);
}

std::vector<Rigid3d> PhotometricProblem::SolveLevel(
    const std::vector<Rigid3d>& inits, int level,
    std::vector<RegistrationSummary>* summaries) const {
  std::vector<RegistrationSummary> s;
  std::vector<Rigid3d> poses = impl_->host->SolveLevel(inits, level, &s);
  if (summaries != nullptr) summaries->resize(inits.size());
  for (size_t i = 0; i < inits.size(); ++i) {
    poses[i] =
        FinitePoseOrInit(poses[i], inits[i], std::move(s[i]),
                         summaries != nullptr ? &(*summaries)[i] : nullptr);
  }
  return poses;
}

}  // namespace regnet
