#include "core/nn/model_problem.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/geometry/se3.h"
#include "core/nn/jacobian_network.h"
#include "core/nn/regnet_model.h"
#include "core/nn/regnet_model_torch.h"
#include "core/nn/torch_geometry.h"
#include "core/nn/torch_lm_solver.h"
#include "core/util/check.h"
#include "tests/test_util.h"
#include "tests/viz/synthetic_pair.h"

namespace regnet {
namespace {

// The tiny networks at a 256x192 input, so level 0 has 8 x 6 pixels (the cpu
// config's level 0) instead of tiny's 4 x 3.
NetworkConfig TestConfig(JacobianMode mode = JacobianMode::kLearnedPose) {
  NetworkConfig c = NetworkConfig::Preset("tiny");
  c.name = "custom";
  c.input_width = 256;
  c.input_height = 192;
  c.jacobian_mode = mode;
  c.jpn_residual = true;
  return c;
}

// A fresh (untrained) model saved to a temporary file. The FLN's convolutions
// are re-drawn with He initialisation: LibTorch's default shrinks the
// activations through the encoder so much that a fresh level 0 is constant
// (feature-metric cost ~1e-14), which would make the level-0 checks vacuous.
// `jpn_scale` != 0 sets the JPN's output weights (zero at initialisation in
// residual mode) to jpn_scale * random.
std::string SaveFreshModel(const NetworkConfig& config, const std::string& name,
                           double jpn_scale = 0.0) {
  static const std::string dir = test::MakeTempDir("model_problem");
  torch::manual_seed(5);
  RegNetModel model(config);
  {
    torch::NoGradGuard no_grad;
    for (auto& p : model->fln()->named_parameters(true)) {
      if (p.value().dim() == 4) {
        torch::nn::init::kaiming_normal_(p.value(), 0.1, torch::kFanIn,
                                         torch::kLeakyReLU);
      }
    }
  }
  if (jpn_scale != 0.0) {
    torch::NoGradGuard no_grad;
    torch::Tensor w = model->named_parameters(true)["jpn.output.weight"];
    w.copy_(jpn_scale * torch::randn_like(w));
  }
  const std::string path = dir + "/" + name + ".pt";
  SaveModel(model, path, "seed=5\nlm_lambda=0.05\n");
  return path;
}

ImagePair TestPair() { return test::SyntheticPlanePair(256, 192); }

// Poses around the ground truth (small left perturbations).
std::vector<Rigid3d> PosesAround(const Rigid3d& gt) {
  std::vector<Rigid3d> poses;
  for (int k = 0; k < 5; ++k) {
    Vector6d d;
    d << 0.01 * k, -0.006 * k, 0.008 * (k - 2), 0.004 * (2 - k), 0.003 * k,
        -0.002 * k;
    poses.push_back(PerturbLeft(d, gt));
  }
  return poses;
}

// The pipeline's level `l` of the pair, built here from the model file the
// way RunPipeline does (one batch element).
LmLevel DirectLevel(RegNetModel& model, const ImagePair& pair, int l) {
  torch::NoGradGuard no_grad;
  const NetworkConfig& c = model->config();
  const PairBatch batch =
      MakePairBatch({&pair}, c.input_width, c.input_height, torch::kCPU);
  const auto f =
      model->fln()->forward(torch::cat({batch.image0, batch.image1}));
  LmLevel level;
  level.f1 = f[l].slice(0, 0, 1);
  level.f2 = f[l].slice(0, 1, 2);
  const double sx = double(c.LevelWidth(l)) / c.input_width;
  const double sy = double(c.LevelHeight(l)) / c.input_height;
  level.K0 = tg::ScaleIntrinsics(batch.K0, sx, sy);
  level.K1 = tg::ScaleIntrinsics(batch.K1, sx, sy);
  level.depth =
      ResizeMap(batch.depth0, c.LevelHeight(l), c.LevelWidth(l), true);
  level.index = l;
  return level;
}

// EvaluateLmStep on one pose of a direct level as a CostAndStep.
CostAndStep DirectStep(const LmLevel& level, const Rigid3d& pose, double lambda,
                       const ModelProblemOptions& o) {
  torch::NoGradGuard no_grad;
  RegistrationOptions ro;
  ro.damping = o.damping;
  ro.min_valid_pixels = o.min_valid_pixels;
  ro.adaptive_lambda = false;
  const LmStep s = EvaluateLmStep(
      level, tg::PosesToTensor({pose}, level.f1.options()), lambda, ro);
  CostAndStep c;
  c.num_valid = static_cast<int>(s.num_valid[0].item<int64_t>());
  c.valid = c.num_valid >= o.min_valid_pixels;
  c.cost = s.cost[0].item<double>();
  const torch::Tensor st = s.step.to(torch::kDouble);
  const torch::Tensor g = s.gradient.to(torch::kDouble);
  const torch::Tensor h = s.hessian.to(torch::kDouble);
  for (int r = 0; r < 6; ++r) {
    c.step(r) = st[0][r].item<double>();
    c.gradient(r) = g[0][r].item<double>();
    for (int k = 0; k < 6; ++k) c.hessian(r, k) = h[0][r][k].item<double>();
  }
  return c;
}

// Relative closeness of two evaluations (float32 networks and solver).
void ExpectSameEvaluation(const CostAndStep& a, const CostAndStep& b,
                          double tol, const std::string& what) {
  ASSERT_EQ(a.valid, b.valid) << what;
  EXPECT_EQ(a.num_valid, b.num_valid) << what;
  EXPECT_NEAR(a.cost, b.cost, tol * (std::abs(b.cost) + 1e-12)) << what;
  EXPECT_LE((a.hessian - b.hessian).norm(), tol * (b.hessian.norm() + 1e-12))
      << what;
  EXPECT_LE((a.gradient - b.gradient).norm(), tol * (b.gradient.norm() + 1e-12))
      << what;
  EXPECT_LE((a.step - b.step).norm(), tol * (b.step.norm() + 1e-12)) << what;
}

TEST(ModelProblem, LevelsInfoAndLambdaOfTheModel) {
  const std::string path = SaveFreshModel(TestConfig(), "jpn");
  const ModelProblem problem(path, TestPair());
  EXPECT_EQ(problem.NumLevels(), 4);
  EXPECT_EQ(problem.LevelWidth(0), 8);
  EXPECT_EQ(problem.LevelHeight(0), 6);
  EXPECT_EQ(problem.LevelWidth(3), 64);
  EXPECT_EQ(problem.LevelHeight(3), 48);
  EXPECT_TRUE(problem.HasLearnedJacobian());
  EXPECT_EQ(problem.info().hash, HashFileHex(path));
  EXPECT_NE(problem.info().Brief().find(problem.info().hash),
            std::string::npos);
  EXPECT_DOUBLE_EQ(problem.FixedLambda(), 0.05);
  EXPECT_FALSE(problem.AdaptiveFineLevels());
  EXPECT_EQ(problem.options().damping, RegistrationOptions().damping);
}

TEST(ModelProblem, NumericalEqualsEvaluateLmStepAtEveryLevel) {
  const std::string path = SaveFreshModel(TestConfig(), "jpn");
  const ImagePair pair = TestPair();
  ModelProblemOptions o;
  o.batch_size = 2;  // 5 poses: chunks of 2, 2, 1
  const ModelProblem problem(path, pair, o);
  RegNetModel model = LoadModel(path, torch::kCPU);
  model->eval();
  const std::vector<Rigid3d> poses = PosesAround(pair.cam1_from_cam0());
  NumericalJacobian jpn_base;
  for (int l = 0; l < 4; ++l) {
    LmLevel level = DirectLevel(model, pair, l);
    // A JPN model's numerical level 0 is the JPN's base (what regnet-nj runs).
    if (l == 0) level.jacobian = &jpn_base;
    const std::vector<CostAndStep> got =
        problem.Evaluate(poses, l, 0.05, ModelJacobianKind::kNumerical);
    ASSERT_EQ(got.size(), poses.size());
    for (size_t k = 0; k < poses.size(); ++k) {
      const CostAndStep want = DirectStep(level, poses[k], 0.05, o);
      ASSERT_TRUE(want.valid) << "level " << l << " pose " << k;
      ExpectSameEvaluation(
          got[k], want, 1e-4,
          "level " + std::to_string(l) + " pose " + std::to_string(k));
      // The single-pose overload is the batched one.
      if (k == 3) {
        ExpectSameEvaluation(
            problem.Evaluate(poses[k], l, 0.05, ModelJacobianKind::kNumerical),
            want, 1e-4, "single pose");
      }
    }
  }
}

// A fresh residual JPN predicts a zero correction, so the learned Jacobian is
// the numerical one (NumericalJacobian, Eq. 5 + 7); a perturbed JPN output
// layer changes the learned kind only.
TEST(ModelProblem, ZeroJpnCorrectionIsTheNumericalJacobian) {
  const ImagePair pair = TestPair();
  const std::vector<Rigid3d> poses = PosesAround(pair.cam1_from_cam0());
  const std::string fresh = SaveFreshModel(TestConfig(), "jpn");
  const ModelProblem problem(fresh, pair);
  RegNetModel model = LoadModel(fresh, torch::kCPU);
  model->eval();
  LmLevel level = DirectLevel(model, pair, 0);
  NumericalJacobian numerical;
  level.jacobian = &numerical;

  const auto learned =
      problem.Evaluate(poses, 0, 0.05, ModelJacobianKind::kLearned);
  const auto fast =
      problem.Evaluate(poses, 0, 0.05, ModelJacobianKind::kNumerical);
  for (size_t k = 0; k < poses.size(); ++k) {
    const std::string what = "pose " + std::to_string(k);
    ExpectSameEvaluation(learned[k],
                         DirectStep(level, poses[k], 0.05, problem.options()),
                         1e-4, what);
    // A zero correction: the learned kind is exactly the numerical kind.
    ExpectSameEvaluation(learned[k], fast[k], 1e-6, what);
    EXPECT_EQ(learned[k].num_valid, fast[k].num_valid) << what;
  }
  // Away from f2's border the solver's fast numerical path is the same
  // Jacobian: at the finest level (64 x 48, few border pixels) the two steps
  // agree closely. (At level 0, 8 x 6, most pixels are within 1.5 pixels of
  // the border, where the fast path's replicated central differences and
  // NumericalJacobian's border-padded taps differ.)
  {
    LmLevel fine = DirectLevel(model, pair, 3);
    fine.jacobian = &numerical;
    const auto fine_fast =
        problem.Evaluate(poses[1], 3, 0.05, ModelJacobianKind::kNumerical);
    const CostAndStep slow =
        DirectStep(fine, poses[1], 0.05, problem.options());
    EXPECT_LE((fine_fast.step - slow.step).norm(), 0.1 * slow.step.norm());
  }

  const std::string perturbed = SaveFreshModel(TestConfig(), "jpn_perturbed",
                                               /*jpn_scale=*/10.0);
  const ModelProblem changed(perturbed, pair);
  const auto learned2 =
      changed.Evaluate(poses, 0, 0.05, ModelJacobianKind::kLearned);
  const auto numerical2 =
      changed.Evaluate(poses, 0, 0.05, ModelJacobianKind::kNumerical);
  for (size_t k = 0; k < poses.size(); ++k) {
    const std::string what = "pose " + std::to_string(k);
    // Same features (only the JPN changed): same cost and numerical step.
    EXPECT_NEAR(numerical2[k].cost, fast[k].cost, 1e-6 * fast[k].cost) << what;
    EXPECT_LE((numerical2[k].step - fast[k].step).norm(),
              1e-5 * fast[k].step.norm())
        << what;
    // The learned Jacobian moved.
    EXPECT_GT((learned2[k].hessian - learned[k].hessian).norm(),
              3e-3 * learned[k].hessian.norm())
        << what;
    EXPECT_GT((learned2[k].step - learned[k].step).norm(),
              3e-3 * learned[k].step.norm())
        << what;
  }
}

// The (numerical) LM step from a small perturbation lowers the feature-metric
// cost, at every level of the fresh model, and the learned one with a zero
// correction at level 0.
TEST(ModelProblem, StepLowersTheCostNearTheGroundTruth) {
  const ImagePair pair = TestPair();
  const ModelProblem problem(SaveFreshModel(TestConfig(), "jpn"), pair);
  Vector6d d;
  d << 0.02, -0.01, 0.02, 0.01, -0.008, 0.005;
  const Rigid3d start = PerturbLeft(d, pair.cam1_from_cam0());
  for (int l = 0; l < 4; ++l) {
    for (ModelJacobianKind kind :
         {ModelJacobianKind::kNumerical, ModelJacobianKind::kLearned}) {
      if (kind == ModelJacobianKind::kLearned && l != 0) continue;
      const std::string what =
          "level " + std::to_string(l) + " " + ModelJacobianKindName(kind);
      const CostAndStep at = problem.Evaluate(start, l, 1e-3, kind);
      ASSERT_TRUE(at.valid) << what;
      EXPECT_GT(at.step.norm(), 0.0) << what;
      const CostAndStep after =
          problem.Evaluate(PerturbLeft(at.step, start), l, 1e-3, kind);
      ASSERT_TRUE(after.valid) << what;
      EXPECT_LT(after.cost, at.cost) << what;
    }
  }
}

// Solve is the learned methods' LM of one level: RunPipeline with that level
// alone (one pair; both Jacobian kinds at level 0 with the model's fixed
// lambda), and SolveLm on the pipeline's level 2 with adaptive lambda. The
// problem solves in batches of 2 poses.
TEST(ModelProblem, SolveIsTheLearnedMethodsSolveOfOneLevel) {
  const std::string path =
      SaveFreshModel(TestConfig(), "jpn_solve", /*jpn_scale=*/10.0);
  const ImagePair pair = TestPair();
  ModelProblemOptions o;
  o.batch_size = 2;
  const ModelProblem problem(path, pair, o);
  RegNetModel model = LoadModel(path, torch::kCPU);
  model->eval();
  torch::NoGradGuard no_grad;
  const std::vector<Rigid3d> starts = PosesAround(pair.cam1_from_cam0());
  RegistrationOptions ro = problem.SolverOptions();
  ro.iterations_per_level = 3;
  ro.initial_lambda = problem.FixedLambda();
  const NetworkConfig& c = model->config();
  const PairBatch batch =
      MakePairBatch({&pair}, c.input_width, c.input_height, torch::kCPU);
  auto expect_same = [](const Rigid3d& got, const Rigid3d& want,
                        const Rigid3d& start, const std::string& what) {
    EXPECT_LT((got.ToMatrix() - want.ToMatrix()).norm(), 1e-6) << what;
    EXPECT_GT((got.ToMatrix() - start.ToMatrix()).norm(), 1e-6)
        << what << ": the LM should move the pose";
  };
  for (ModelJacobianKind kind :
       {ModelJacobianKind::kLearned, ModelJacobianKind::kNumerical}) {
    std::vector<RegistrationSummary> summaries;
    const std::vector<Rigid3d> got =
        problem.Solve(starts, 0, kind, ro, &summaries);
    ASSERT_EQ(got.size(), starts.size());
    ASSERT_EQ(summaries.size(), starts.size());
    PipelineOptions po;
    po.num_levels = 1;
    po.learned_jacobian = kind == ModelJacobianKind::kLearned;
    po.solver = ro;
    for (size_t k = 0; k < starts.size(); ++k) {
      const PipelineOutput out = RunPipeline(
          model, batch, tg::PosesToTensor({starts[k]}, batch.pose_gt.options()),
          po);
      const std::string what = std::string(ModelJacobianKindName(kind)) +
                               " pose " + std::to_string(k);
      expect_same(
          got[k],
          tg::TensorToPoses(out.lm.cam1_from_cam0.to(torch::kDouble))[0],
          starts[k], what);
      EXPECT_EQ(summaries[k].num_iterations, out.lm.summaries[0].num_iterations)
          << what;
    }
  }
  ro.adaptive_lambda = true;
  ro.initial_lambda = 1e-3;
  const LmLevel level = DirectLevel(model, pair, 2);
  const std::vector<Rigid3d> got =
      problem.Solve(starts, 2, ModelJacobianKind::kNumerical, ro);
  for (size_t k = 0; k < starts.size(); ++k) {
    const LmOutput lm = SolveLm(
        {level}, tg::PosesToTensor({starts[k]}, level.f1.options()), ro);
    expect_same(got[k],
                tg::TensorToPoses(lm.cam1_from_cam0.to(torch::kDouble))[0],
                starts[k], "level 2 pose " + std::to_string(k));
  }
}

// One pass of evaluation and solve gives Evaluate's values and Solve's poses.
TEST(ModelProblem, EvaluateAndSolveIsEvaluateThenSolve) {
  const std::string path =
      SaveFreshModel(TestConfig(), "jpn_evaluate_and_solve", 10.0);
  const ImagePair pair = TestPair();
  ModelProblemOptions o;
  o.batch_size = 3;
  const ModelProblem problem(path, pair, o);
  const std::vector<Rigid3d> starts = PosesAround(pair.cam1_from_cam0());
  RegistrationOptions ro = problem.SolverOptions();
  ro.iterations_per_level = 3;
  ro.initial_lambda = problem.FixedLambda();
  for (ModelJacobianKind kind :
       {ModelJacobianKind::kLearned, ModelJacobianKind::kNumerical}) {
    const std::string what = ModelJacobianKindName(kind);
    std::vector<CostAndStep> evaluated;
    const std::vector<Rigid3d> got =
        problem.EvaluateAndSolve(starts, 0, kind, ro, &evaluated);
    const std::vector<CostAndStep> want =
        problem.Evaluate(starts, 0, ro.initial_lambda, kind);
    const std::vector<Rigid3d> want_poses = problem.Solve(starts, 0, kind, ro);
    ASSERT_EQ(evaluated.size(), starts.size()) << what;
    ASSERT_EQ(got.size(), starts.size()) << what;
    for (size_t k = 0; k < starts.size(); ++k) {
      EXPECT_EQ(evaluated[k].valid, want[k].valid) << what << " " << k;
      EXPECT_EQ(evaluated[k].num_valid, want[k].num_valid) << what << " " << k;
      EXPECT_EQ(evaluated[k].cost, want[k].cost) << what << " " << k;
      EXPECT_EQ(evaluated[k].step, want[k].step) << what << " " << k;
      EXPECT_EQ(got[k].ToMatrix(), want_poses[k].ToMatrix())
          << what << " " << k;
    }
  }
}

TEST(ModelProblem, BadInputsThrowClearErrors) {
  const ImagePair pair = TestPair();
  const ModelProblem jpn(SaveFreshModel(TestConfig(), "jpn"), pair);
  const Rigid3d gt = pair.cam1_from_cam0();
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([&] {
              jpn.Evaluate(gt, 4, 0.01, ModelJacobianKind::kNumerical);
            }).find("no feature level 4 (the model has 4, 0 = coarsest)"),
            std::string::npos);
  EXPECT_THROW(jpn.Evaluate(gt, -1, 0.01, ModelJacobianKind::kNumerical),
               Error);
  EXPECT_THROW(
      jpn.Solve({gt}, 1, ModelJacobianKind::kLearned, jpn.SolverOptions()),
      Error);
  EXPECT_THROW(
      jpn.Solve({gt}, 4, ModelJacobianKind::kNumerical, jpn.SolverOptions()),
      Error);
  EXPECT_NE(message([&] {
              jpn.Evaluate(gt, 1, 0.01, ModelJacobianKind::kLearned);
            }).find("only at level 0"),
            std::string::npos);
  EXPECT_THROW(jpn.Evaluate(gt, 0, -1.0, ModelJacobianKind::kNumerical), Error);

  const std::string no_jpn_path =
      SaveFreshModel(TestConfig(JacobianMode::kNumerical), "no_jpn");
  const ModelProblem no_jpn(no_jpn_path, pair);
  EXPECT_FALSE(no_jpn.HasLearnedJacobian());
  EXPECT_TRUE(
      no_jpn.Evaluate(gt, 0, 0.01, ModelJacobianKind::kNumerical).valid);
  const std::string m = message(
      [&] { no_jpn.Evaluate(gt, 0, 0.01, ModelJacobianKind::kLearned); });
  EXPECT_NE(m.find("needs a model with a Jacobian Prediction Network"),
            std::string::npos)
      << m;
  EXPECT_NE(m.find(no_jpn_path), std::string::npos) << m;

  ImagePair mono = pair;
  mono.v0.depth = ImageF();
  EXPECT_NE(message([&] {
              ModelProblem p(no_jpn_path, mono);
            }).find("needs v0's depth"),
            std::string::npos);
  EXPECT_THROW({ ModelProblem p("/nonexistent/model.pt", pair); }, Error);
  ModelProblemOptions bad;
  bad.device = "toaster";
  EXPECT_NE(message([&] {
              ModelProblem p(no_jpn_path, pair, bad);
            }).find("unknown LibTorch device 'toaster'"),
            std::string::npos);
  bad = ModelProblemOptions();
  bad.batch_size = 0;
  EXPECT_THROW({ ModelProblem p(no_jpn_path, pair, bad); }, Error);
}

}  // namespace
}  // namespace regnet
