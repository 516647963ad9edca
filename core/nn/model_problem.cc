#include "core/nn/model_problem.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "core/nn/jacobian_network.h"
#include "core/nn/regnet_model_torch.h"
#include "core/nn/torch_geometry.h"
#include "core/nn/torch_lm_solver.h"
#include "core/nn/trainer.h"
#include "core/util/check.h"
#include "core/util/malloc_tuning.h"

namespace regnet {

void ModelProblemOptions::Check() const {
  REGNET_CHECK(!device.empty()) << "ModelProblemOptions: empty device";
  REGNET_CHECK(num_threads >= 0)
      << "ModelProblemOptions: num_threads must be >= 0, got " << num_threads;
  REGNET_CHECK(batch_size >= 1)
      << "ModelProblemOptions: batch_size must be >= 1, got " << batch_size;
  REGNET_CHECK(min_valid_pixels >= 1)
      << "ModelProblemOptions: min_valid_pixels must be >= 1, got "
      << min_valid_pixels;
  REGNET_CHECK(min_z >= 0.0) << "ModelProblemOptions: min_z must be >= 0";
}

struct ModelProblem::Impl {
  ModelProblemOptions options;
  ModelInfo info;
  RegNetModel model{nullptr};
  // One batch element per level, coarsest first (RunPipeline's RGB-D levels).
  std::vector<LmLevel> levels;
  std::unique_ptr<LearnedJacobian> learned;
  RegistrationOptions solver;

  void SetThreads() const {
    if (options.num_threads > 0) at::set_num_threads(options.num_threads);
  }

  // Calls fn(level, pose_tensor, offset) for `poses` in batches of
  // options.batch_size, level `level_index` repeated to each batch's size,
  // under no-grad.
  template <typename Fn>
  void ForEachBatch(const std::vector<Rigid3d>& poses, int level_index,
                    ModelJacobianKind kind, Fn fn) const;
};

ModelProblem::ModelProblem(const std::string& model_path, const ImagePair& pair,
                           const ModelProblemOptions& options)
    : impl_(std::make_unique<Impl>()) {
  options.Check();
  Impl& m = *impl_;
  m.options = options;
  torch::Device device(torch::kCPU);
  try {
    device = torch::Device(options.device);
  } catch (const std::exception&) {
    REGNET_THROW() << "unknown LibTorch device '" << options.device
                   << "' (expected cpu, cuda, cuda:N)";
  }
  REGNET_CHECK(!device.is_cuda() || torch::cuda::is_available())
      << "device '" << options.device << "': CUDA is not available";
  REGNET_CHECK(!pair.v0.depth.empty())
      << "pair '" << pair.name
      << "': the feature-metric problem needs v0's depth (RGB-D)";
  TuneMalloc();
  m.SetThreads();
  m.model = LoadModel(model_path, device, &m.info);
  m.model->eval();
  // The solver settings the learned methods use for one evaluation (the step
  // is the fixed-lambda step of RunPipeline at the given lambda).
  m.solver.damping = options.damping;
  m.solver.min_valid_pixels = options.min_valid_pixels;
  m.solver.min_z = options.min_z;
  m.solver.adaptive_lambda = false;
  m.solver.differentiable = false;
  m.solver.Check();

  torch::NoGradGuard no_grad;
  const NetworkConfig& config = m.model->config();
  const PairBatch batch =
      MakePairBatch({&pair}, config.input_width, config.input_height, device);
  // As RunPipeline: one FLN pass over both images, level l of the pair at
  // input / 2^(5 - l), intrinsics scaled, v0's depth resized per level.
  const std::vector<torch::Tensor> features =
      m.model->fln()->forward(torch::cat({batch.image0, batch.image1}));
  for (int l = 0; l < 4; ++l) {
    const int wl = config.LevelWidth(l), hl = config.LevelHeight(l);
    LmLevel level;
    level.f1 = features[l].slice(0, 0, 1).contiguous();
    level.f2 = features[l].slice(0, 1, 2).contiguous();
    const double sx = double(wl) / config.input_width;
    const double sy = double(hl) / config.input_height;
    level.K0 = tg::ScaleIntrinsics(batch.K0, sx, sy);
    level.K1 = tg::ScaleIntrinsics(batch.K1, sx, sy);
    level.depth = ResizeMap(batch.depth0, hl, wl, true);
    level.index = l;
    REGNET_CHECK(level.f1.size(2) == hl && level.f1.size(3) == wl)
        << m.info.path << ": feature level " << l << " is " << level.f1.size(3)
        << "x" << level.f1.size(2) << ", expected " << wl << "x" << hl;
    m.levels.push_back(level);
  }
  if (config.has_jpn()) {
    m.learned =
        std::make_unique<LearnedJacobian>(m.model->jpn(), config.jacobian_mode,
                                          config.jpn_residual, kLearnedLevel);
  }
}

ModelProblem::~ModelProblem() = default;

const ModelInfo& ModelProblem::info() const { return impl_->info; }
const ModelProblemOptions& ModelProblem::options() const {
  return impl_->options;
}
int ModelProblem::NumLevels() const {
  return static_cast<int>(impl_->levels.size());
}
int ModelProblem::LevelWidth(int level) const {
  REGNET_CHECK(level >= 0 && level < NumLevels())
      << "no feature level " << level << " (the model has " << NumLevels()
      << ", 0 = coarsest)";
  return impl_->info.config.LevelWidth(level);
}
int ModelProblem::LevelHeight(int level) const {
  REGNET_CHECK(level >= 0 && level < NumLevels())
      << "no feature level " << level << " (the model has " << NumLevels()
      << ", 0 = coarsest)";
  return impl_->info.config.LevelHeight(level);
}
bool ModelProblem::HasLearnedJacobian() const {
  return impl_->learned != nullptr;
}
double ModelProblem::FixedLambda() const {
  const std::string value = impl_->info.MetadataValue("lm_lambda");
  if (value.empty()) return 1e-2;
  try {
    return std::stod(value);
  } catch (const std::exception&) {
    REGNET_THROW() << impl_->info.path << ": metadata lm_lambda='" << value
                   << "' is not a number";
  }
}
bool ModelProblem::AdaptiveFineLevels() const {
  return impl_->info.MetadataValue("lm_adaptive_fine_levels") == "1";
}

namespace {

// The pair's level repeated along a batch of `batch` poses with the pose
// Jacobian of `kind`, as RunPipeline chooses it: the JPN at level 0 for
// kLearned; for kNumerical at a JPN model's level 0 the JPN's own numerical
// base (what `regnet-nj` runs), elsewhere the solver's fast path.
LmLevel BatchLevel(const LmLevel& base, int64_t batch, ModelJacobianKind kind,
                   LearnedJacobian* learned, NumericalJacobian* jpn_base) {
  LmLevel level = RepeatLevel(base, batch);
  level.jacobian = nullptr;
  if (kind == ModelJacobianKind::kLearned) {
    level.jacobian = learned;
  } else if (base.index == ModelProblem::kLearnedLevel && learned != nullptr) {
    level.jacobian = jpn_base;
  }
  return level;
}

}  // namespace

template <typename Fn>
void ModelProblem::Impl::ForEachBatch(const std::vector<Rigid3d>& poses,
                                      int level_index, ModelJacobianKind kind,
                                      Fn fn) const {
  if (poses.empty()) return;
  SetThreads();
  torch::NoGradGuard no_grad;
  const LmLevel& base = levels[level_index];
  const int64_t batch = options.batch_size;
  for (size_t start = 0; start < poses.size(); start += batch) {
    const int64_t b =
        std::min<int64_t>(batch, static_cast<int64_t>(poses.size() - start));
    NumericalJacobian jpn_base;
    const LmLevel level = BatchLevel(base, b, kind, learned.get(), &jpn_base);
    const std::vector<Rigid3d> chunk(poses.begin() + start,
                                     poses.begin() + start + b);
    fn(level, tg::PosesToTensor(chunk, base.f1.options()), start);
  }
}

void ModelProblem::CheckLevelAndKind(int level_index,
                                     ModelJacobianKind kind) const {
  const Impl& m = *impl_;
  REGNET_CHECK(level_index >= 0 && level_index < NumLevels())
      << m.info.path << ": no feature level " << level_index
      << " (the model has " << NumLevels() << ", 0 = coarsest)";
  if (kind == ModelJacobianKind::kLearned) {
    REGNET_CHECK(m.learned != nullptr)
        << m.info.path << ": the learned Jacobian needs a model with a "
        << "Jacobian Prediction Network; config '" << m.info.config.name
        << "' has jacobian " << JacobianModeName(m.info.config.jacobian_mode)
        << " (trained with the numerical Jacobian)";
    REGNET_CHECK(level_index == kLearnedLevel)
        << m.info.path << ": the learned Jacobian exists only at level "
        << kLearnedLevel << " (the JPN's level), not at level " << level_index;
  }
}

std::vector<CostAndStep> ModelProblem::Evaluate(
    const std::vector<Rigid3d>& poses, int level_index, double lambda,
    ModelJacobianKind kind) const {
  const Impl& m = *impl_;
  CheckLevelAndKind(level_index, kind);
  REGNET_CHECK(lambda >= 0.0 && std::isfinite(lambda))
      << "LM damping lambda must be finite and >= 0, got " << lambda;
  std::vector<CostAndStep> out(poses.size());
  m.ForEachBatch(
      poses, level_index, kind,
      [&](const LmLevel& level, const torch::Tensor& pose, size_t offset) {
        const LmStep step = EvaluateLmStep(level, pose, lambda, m.solver);
        const std::vector<CostAndStep> part =
            ToCostAndSteps(step, m.solver.min_valid_pixels);
        std::copy(part.begin(), part.end(), out.begin() + offset);
      });
  return out;
}

RegistrationOptions ModelProblem::SolverOptions() const {
  return impl_->solver;
}

std::vector<Rigid3d> ModelProblem::Solve(
    const std::vector<Rigid3d>& starts, int level_index, ModelJacobianKind kind,
    const RegistrationOptions& solver,
    std::vector<RegistrationSummary>* summaries) const {
  const Impl& m = *impl_;
  CheckLevelAndKind(level_index, kind);
  solver.Check();
  RegistrationOptions ro = solver;
  ro.differentiable = false;
  std::vector<Rigid3d> out(starts.size());
  if (summaries != nullptr) summaries->assign(starts.size(), {});
  m.ForEachBatch(
      starts, level_index, kind,
      [&](const LmLevel& level, const torch::Tensor& pose, size_t offset) {
        const LmOutput lm = SolveLm({level}, pose, ro);
        const std::vector<Rigid3d> poses =
            tg::TensorToPoses(lm.cam1_from_cam0.to(torch::kFloat64));
        std::copy(poses.begin(), poses.end(), out.begin() + offset);
        if (summaries != nullptr) {
          std::copy(lm.summaries.begin(), lm.summaries.end(),
                    summaries->begin() + offset);
        }
      });
  return out;
}

std::vector<Rigid3d> ModelProblem::EvaluateAndSolve(
    const std::vector<Rigid3d>& starts, int level_index, ModelJacobianKind kind,
    const RegistrationOptions& solver,
    std::vector<CostAndStep>* evaluated) const {
  const Impl& m = *impl_;
  CheckLevelAndKind(level_index, kind);
  solver.Check();
  REGNET_CHECK(evaluated != nullptr)
      << "ModelProblem::EvaluateAndSolve needs an output for the evaluation";
  RegistrationOptions ro = solver;
  ro.differentiable = false;
  std::vector<Rigid3d> out(starts.size());
  evaluated->assign(starts.size(), {});
  m.ForEachBatch(
      starts, level_index, kind,
      [&](const LmLevel& level, const torch::Tensor& pose, size_t offset) {
        const LmStep first = EvaluateLmStep(level, pose, ro.initial_lambda, ro);
        const std::vector<CostAndStep> part =
            ToCostAndSteps(first, ro.min_valid_pixels);
        std::copy(part.begin(), part.end(), evaluated->begin() + offset);
        const LmOutput lm = SolveLm({level}, pose, ro, &first);
        const std::vector<Rigid3d> poses =
            tg::TensorToPoses(lm.cam1_from_cam0.to(torch::kFloat64));
        std::copy(poses.begin(), poses.end(), out.begin() + offset);
      });
  return out;
}

CostAndStep ModelProblem::Evaluate(const Rigid3d& pose, int level,
                                   double lambda,
                                   ModelJacobianKind kind) const {
  return Evaluate(std::vector<Rigid3d>{pose}, level, lambda, kind)[0];
}

}  // namespace regnet
