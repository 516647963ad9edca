#include "core/nn/torch_photometric_problem.h"

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <ATen/core/grad_mode.h>

#include <utility>

#include "core/nn/torch_geometry.h"
#include "core/nn/torch_lm_solver.h"
#include "core/solver/photometric_pyramid.h"
#include "core/util/check.h"

namespace regnet {
namespace {

at::Tensor ImageToTensor(const ImageF& image) {
  return at::from_blob(const_cast<float*>(image.data()),
                       {1, 1, image.height(), image.width()}, at::kFloat)
      .clone();
}

}  // namespace

struct TorchPhotometricProblem::Impl {
  RegistrationOptions options;
  // The pyramid as tensors, coarsest first.
  std::vector<LmLevel> levels;
};

TorchPhotometricProblem::TorchPhotometricProblem(
    const ImagePair& pair, const RegistrationOptions& options)
    : impl_(new Impl) {
  options.Check();
  impl_->options = options;
  if (options.num_threads > 0) at::set_num_threads(options.num_threads);
  const at::TensorOptions fopt = at::TensorOptions().dtype(at::kFloat);
  for (const PhotometricLevel& p : BuildPhotometricPyramid(
           pair, options.num_levels, options.width, options.height)) {
    LmLevel level;
    level.f1 = ImageToTensor(p.image0);
    level.f2 = ImageToTensor(p.image1);
    level.depth = ImageToTensor(p.depth0);
    level.K0 = tg::CamerasToTensor({p.camera0}, fopt);
    level.K1 = tg::CamerasToTensor({p.camera1}, fopt);
    impl_->levels.push_back(level);
  }
}

TorchPhotometricProblem::~TorchPhotometricProblem() = default;

int TorchPhotometricProblem::NumLevels() const {
  return static_cast<int>(impl_->levels.size());
}

int TorchPhotometricProblem::LevelWidth(int level) const {
  REGNET_CHECK(level >= 0 && level < NumLevels()) << "no level " << level;
  return static_cast<int>(impl_->levels[level].f1.size(3));
}

int TorchPhotometricProblem::LevelHeight(int level) const {
  REGNET_CHECK(level >= 0 && level < NumLevels()) << "no level " << level;
  return static_cast<int>(impl_->levels[level].f1.size(2));
}

std::vector<CostAndStep> TorchPhotometricProblem::Evaluate(
    const std::vector<Rigid3d>& poses, int level_index, double lambda) const {
  REGNET_CHECK(level_index >= 0 && level_index < NumLevels())
      << "no level " << level_index << " (the problem has " << NumLevels()
      << ")";
  if (poses.empty()) return {};
  if (impl_->options.num_threads > 0)
    at::set_num_threads(impl_->options.num_threads);
  at::NoGradGuard no_grad;
  const LmLevel& base = impl_->levels[level_index];
  const LmLevel level = RepeatLevel(base, static_cast<int64_t>(poses.size()));
  const at::Tensor pose = tg::PosesToTensor(poses, base.f1.options());
  const LmStep step = EvaluateLmStep(level, pose, lambda, impl_->options);
  return ToCostAndSteps(step, impl_->options.min_valid_pixels);
}

CostAndStep TorchPhotometricProblem::Evaluate(const Rigid3d& pose, int level,
                                              double lambda) const {
  return Evaluate(std::vector<Rigid3d>{pose}, level, lambda)[0];
}

Rigid3d TorchPhotometricProblem::Solve(const Rigid3d& init,
                                       RegistrationSummary* summary) const {
  at::NoGradGuard no_grad;
  RegistrationOptions opts = impl_->options;
  opts.differentiable = false;
  const at::Tensor pose0 =
      tg::PosesToTensor({init}, impl_->levels[0].f1.options());
  LmOutput out = SolveLm(impl_->levels, pose0, opts);
  if (summary != nullptr) *summary = std::move(out.summaries[0]);
  return tg::TensorToPoses(out.cam1_from_cam0)[0];
}

}  // namespace regnet
