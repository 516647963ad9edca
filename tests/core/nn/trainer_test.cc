#include "core/nn/trainer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "core/geometry/pose_distortion.h"
#include "core/methods/learned_methods.h"
#include "core/methods/registration_method.h"
#include "core/nn/jacobian_network.h"
#include "core/nn/regnet_model.h"
#include "core/nn/regnet_model_torch.h"
#include "core/nn/torch_geometry.h"
#include "core/nn/torch_lm_solver.h"
#include "core/util/check.h"
#include "loaders/synth/synth_generator.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

// Synthetic pairs at the tiny config's 128x96, small motion.
std::vector<ImagePair> TinyPairs(int n, uint64_t seed = 7) {
  SynthOptions so;
  so.width = 128;
  so.height = 96;
  so.motion = SynthMotionPreset::Small();
  SynthGenerator gen(seed, so);
  std::vector<ImagePair> pairs;
  for (int i = 0; i < n; ++i) pairs.push_back(gen.Generate(i));
  return pairs;
}

// s(theta) = sum(W * pose after two differentiable LM iterations with the JPN's
// Jacobian), in double. Returns s and fills the analytic gradients of the
// chosen inputs.
struct TinyLmProblem {
  JacobianNetwork jpn{nullptr};
  torch::Tensor f1, f2, depth, K, init, weights;
  bool residual = true;

  explicit TinyLmProblem(bool residual_jacobian) : residual(residual_jacobian) {
    torch::manual_seed(11);
    NetworkConfig c = NetworkConfig::Preset("tiny");
    c.jpn_residual = residual;
    jpn = JacobianNetwork(c);
    jpn->to(torch::kDouble);
    const int64_t ch = c.feature_channels[0];
    const auto d = torch::kDouble;
    // Smooth random features: upsampled noise.
    f2 = torch::nn::functional::interpolate(
        torch::rand({1, ch, 4, 5}, d),
        torch::nn::functional::InterpolateFuncOptions()
            .size(std::vector<int64_t>{6, 8})
            .mode(torch::kBilinear)
            .align_corners(false));
    f1 = (f2 + 0.05 * torch::rand({1, ch, 6, 8}, d)).set_requires_grad(true);
    depth = torch::full({1, 1, 6, 8}, 2.0, d);
    K = torch::tensor({6.0, 0.0, 4.0, 0.0, 6.0, 3.0, 0.0, 0.0, 1.0}, d)
            .view({1, 3, 3});
    Rigid3d pose;
    pose.rotation =
        Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.2, 1, 0.1).normalized())
            .toRotationMatrix();
    pose.translation = Eigen::Vector3d(0.04, -0.02, 0.03);
    init = tg::PosesToTensor({pose}, torch::TensorOptions().dtype(d));
    weights = torch::rand({1, 4, 4}, d);
  }

  torch::Tensor Evaluate() {
    LearnedJacobian source(jpn, JacobianMode::kLearnedPose, residual);
    LmLevel level;
    level.f1 = f1;
    level.f2 = f2;
    level.K0 = K;
    level.K1 = K;
    level.depth = depth;
    level.jacobian = &source;
    RegistrationOptions ro;
    ro.adaptive_lambda = false;
    ro.differentiable = true;
    ro.iterations_per_level = 2;
    // Heavy damping keeps both steps inside the 8x6 image (small, smooth
    // steps).
    ro.initial_lambda = 100.0;
    ro.min_valid_pixels = 4;
    ro.record_iterations = false;
    const LmOutput out = SolveLm({level}, init, ro);
    EXPECT_EQ(out.summaries[0].termination, TerminationType::kMaxIterations)
        << out.summaries[0].message;
    return (out.cam1_from_cam0 * weights).sum();
  }
};

class LearnedJacobianGradient : public ::testing::TestWithParam<bool> {};

TEST_P(LearnedJacobianGradient, ThroughLmMatchesFiniteDifferences) {
  TinyLmProblem p(GetParam());
  torch::Tensor bias = p.jpn->named_parameters(true)["output.bias"];
  torch::Tensor w_in = p.jpn->named_parameters(true)["input.weight"];
  const torch::Tensor s = p.Evaluate();
  s.backward();
  ASSERT_TRUE(bias.grad().defined());
  ASSERT_TRUE(p.f1.grad().defined());
  EXPECT_GT(bias.grad().abs().sum().item<double>(), 0.0);
  const double eps = 1e-6;
  auto check = [&](torch::Tensor param, std::vector<int64_t> index) {
    torch::NoGradGuard no_grad;
    torch::Tensor flat = param.view(-1);
    int64_t i = 0;
    for (size_t k = 0; k < index.size(); ++k) i = i * param.size(k) + index[k];
    const double analytic = param.grad().view(-1)[i].item<double>();
    const double old = flat[i].item<double>();
    flat[i] = old + eps;
    const double plus = p.Evaluate().item<double>();
    flat[i] = old - eps;
    const double minus = p.Evaluate().item<double>();
    flat[i] = old;
    const double numeric = (plus - minus) / (2 * eps);
    EXPECT_NEAR(analytic, numeric, 1e-5 + 1e-4 * std::abs(numeric))
        << "entry " << i << " of a tensor of shape " << param.sizes();
  };
  check(bias, {0});
  check(bias, {17});
  check(bias, {40});
  check(w_in, {3, 2, 1, 1});
  check(p.f1, {0, 2, 3, 4});
  check(p.f1, {0, 5, 1, 6});
}

INSTANTIATE_TEST_SUITE_P(ResidualAndWhole, LearnedJacobianGradient,
                         ::testing::Bool());

// The tiny network, batches of 2, 2 LM iterations, no validation and no
// checkpoints: a few quick steps of `stage_steps`.
TrainOptions QuickOptions(std::array<int64_t, 4> stage_steps, uint64_t seed) {
  TrainOptions o;
  o.config = "tiny";
  o.stage_steps = stage_steps;
  o.batch_size = 2;
  o.lm_iterations = 2;
  o.val_fraction = 0;
  o.checkpoint_every = 0;
  o.quiet = true;
  o.seed = seed;
  return o;
}

TEST(Trainer, FortyStepsLowerTheLossOnAFixedBatch) {
  TrainOptions o = QuickOptions({40, 0, 0, 0}, 5);
  o.learning_rate = 1e-3;
  o.lm_iterations = 3;
  o.vary_distortion = false;
  o.bootstrap_fraction = 1.0;
  VectorPairSource data(TinyPairs(2));
  const std::string dir = test::MakeTempDir("regnet_train");
  const TrainSummary s = Train(data, o, dir + "/m.pt");
  ASSERT_EQ(s.losses.size(), 40u);
  const double first =
      std::accumulate(s.losses.begin(), s.losses.begin() + 5, 0.0);
  const double last = std::accumulate(s.losses.end() - 5, s.losses.end(), 0.0);
  // Deterministic (seeded, fixed batch and distortion); the JPN's correction
  // starts at zero. Adam's first steps move every weight by about the
  // learning rate and may raise the loss for a few steps (by 10 % on some
  // CPUs' rounding); 40 steps lower it well below the start.
  EXPECT_LT(last, 0.99 * first)
      << "first " << first / 5 << " last " << last / 5;
  EXPECT_EQ(ReadModelInfo(dir + "/m.pt").hash, s.model_hash);
}

TEST(Trainer, AllStagesCheckpointResumeAndLearnedMethods) {
  const std::string dir = test::MakeTempDir("regnet_train");
  std::vector<ImagePair> pairs = TinyPairs(5, 9);
  VectorPairSource data(pairs);
  TrainOptions o = QuickOptions({1, 1, 1, 1}, 0);
  o.jacobian_mode = JacobianMode::kNumerical;
  o.val_fraction = 0.2;
  o.val_every = 2;
  o.checkpoint_every = 2;
  o.log_path = dir + "/log.csv";
  const TrainSummary s = Train(data, o, dir + "/lf.pt");
  EXPECT_EQ(s.steps, 4);
  for (double l : s.losses) EXPECT_TRUE(std::isfinite(l));
  ASSERT_FALSE(s.validations.empty());
  EXPECT_EQ(s.validations.back().num_pairs, 1);
  EXPECT_EQ(ReadModelInfo(dir + "/lf.pt").config.jacobian_mode,
            JacobianMode::kNumerical);
  EXPECT_EQ(ReadModelInfo(dir + "/lf.pt").MetadataValue("step"), "4");

  // Resume from the step-2 checkpoint: two steps remain.
  TrainOptions r = o;
  r.resume_path = dir + "/lf.pt.ckpt";
  EXPECT_EQ(ReadModelInfo(r.resume_path).MetadataValue("step"), "2");
  EXPECT_EQ(Train(data, r, dir + "/lf2.pt").steps, 2);
  r.jacobian_mode = JacobianMode::kLearnedPose;
  EXPECT_THROW(Train(data, r, dir + "/bad.pt"), Error);

  MethodOptions mo;
  mo.model_path = dir + "/lf.pt";
  mo.iterations_per_level = 2;
  auto lf = CreateRegistrationMethod("learned-feature", mo);
  EXPECT_EQ(lf->Name(), "learned-feature");
  const ImagePair& pair = pairs[0];
  RegistrationResult res = lf->Register(pair, Rigid3d());
  EXPECT_TRUE(res.summary.usable()) << res.summary.message;
  EXPECT_TRUE(res.cam1_from_cam0.ToMatrix().allFinite());
  mo.mode = DepthMode::kMono;
  res = CreateRegistrationMethod("learned-feature", mo)
            ->Register(pair, Rigid3d());
  EXPECT_TRUE(res.summary.usable()) << res.summary.message;
  EXPECT_EQ(res.depth0.width(), pair.v0.image.width());
  try {
    CreateRegistrationMethod("regnet", mo);
    ADD_FAILURE() << "regnet accepted a numerical-Jacobian model";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("learned-feature"), std::string::npos);
  }

  // A JPN model: regnet and regnet-nj run, learned-feature refuses.
  o.jacobian_mode = JacobianMode::kLearnedPose;
  o.stage_steps = {1, 0, 0, 0};
  o.log_path.clear();
  Train(data, o, dir + "/rn.pt");
  mo.model_path = dir + "/rn.pt";
  mo.mode = DepthMode::kRgbd;
  for (const std::string name : {"regnet", "regnet-nj"}) {
    res = CreateRegistrationMethod(name, mo)->Register(pair, Rigid3d());
    EXPECT_TRUE(res.summary.usable()) << name << ": " << res.summary.message;
  }
  EXPECT_THROW(CreateRegistrationMethod("learned-feature", mo), Error);
}

// Stage 3 alone, twice from the same seed with different weights of the
// reprojection term of Eq. 9; returns the two models.
std::pair<RegNetModel, RegNetModel> DepthStageWithTwoLambdas(bool joint) {
  const std::string dir = test::MakeTempDir("regnet_train");
  VectorPairSource data(TinyPairs(2, 21));
  TrainOptions o = QuickOptions({0, 0, 0, 2}, 4);
  o.vary_distortion = false;
  o.depth_stage_trains_features = joint;
  o.depth_stage_lambda = 0.1;
  Train(data, o, dir + "/a.pt");
  o.depth_stage_lambda = 10.0;
  Train(data, o, dir + "/b.pt");
  ModelInfo info;
  return {LoadModel(dir + "/a.pt", torch::kCPU, &info),
          LoadModel(dir + "/b.pt", torch::kCPU, &info)};
}

// The largest absolute difference between two modules' parameters.
double MaxParameterDifference(const torch::nn::Module& a,
                              const torch::nn::Module& b) {
  const auto pa = a.parameters(), pb = b.parameters();
  double d = 0;
  for (size_t i = 0; i < pa.size(); ++i)
    d = std::max(d, (pa[i] - pb[i]).abs().max().item<double>());
  return d;
}

TEST(Trainer, SplitDepthStageKeepsTheMonocularCostOffTheFeatures) {
  // The monocular cost trains only the depth network: its weight changes the
  // depth network and leaves the features and the JPN exactly as they are.
  auto [a, b] = DepthStageWithTwoLambdas(false);
  EXPECT_EQ(MaxParameterDifference(*a->fln(), *b->fln()), 0.0);
  EXPECT_EQ(MaxParameterDifference(*a->jpn(), *b->jpn()), 0.0);
  EXPECT_GT(MaxParameterDifference(*a->depth(), *b->depth()), 0.0);
  // As in the paper, the same cost moves the features too.
  auto [c, d] = DepthStageWithTwoLambdas(true);
  EXPECT_GT(MaxParameterDifference(*c->fln(), *d->fln()), 0.0);
}

// Pairs of another source; throws on the read after the first `reads`, as a
// run that dies part-way would.
class FailingPairSource : public PairSource {
 public:
  FailingPairSource(const PairSource& source, int reads)
      : source_(source), reads_left_(reads) {}
  size_t NumPairs() const override { return source_.NumPairs(); }
  ImagePair Read(size_t index) const override {
    REGNET_CHECK(reads_left_-- > 0) << "the run was interrupted";
    return source_.Read(index);
  }

 private:
  const PairSource& source_;
  mutable int reads_left_;
};

TEST(Trainer, WeightAveragingKeepsTheAverageAndResumesIt) {
  const std::string dir = test::MakeTempDir("regnet_train");
  VectorPairSource data(TinyPairs(3, 27));
  TrainOptions o = QuickOptions({4, 0, 0, 0}, 3);
  o.learning_rate = 1e-3;
  o.weight_average_decay = 0.9;
  o.checkpoint_every = 2;
  Train(data, o, dir + "/avg.pt");
  ModelInfo info;
  const RegNetModel avg = LoadModel(dir + "/avg.pt", torch::kCPU, &info);
  EXPECT_EQ(info.MetadataValue("weight_average_decay"), "0.9");
  // The final checkpoint holds the last weights, which differ from the
  // average; the same run without averaging ends at those last weights.
  const RegNetModel last = LoadModel(dir + "/avg.pt.ckpt", torch::kCPU, &info);
  EXPECT_EQ(info.MetadataValue("step"), "4");
  EXPECT_GT(MaxParameterDifference(*avg, *last), 1e-5);
  TrainOptions plain = o;
  plain.weight_average_decay = 0;
  Train(data, plain, dir + "/plain.pt");
  const RegNetModel p = LoadModel(dir + "/plain.pt", torch::kCPU, &info);
  EXPECT_LT(MaxParameterDifference(*p, *last), 1e-6);

  // Interrupted in its third step (batches of 2), resumed from the step-2
  // checkpoint: the same average as the uninterrupted run.
  FailingPairSource failing(data, 5);
  EXPECT_THROW(Train(failing, o, dir + "/cut.pt"), Error);
  TrainOptions r = o;
  r.resume_path = dir + "/cut.pt.ckpt";
  EXPECT_EQ(ReadModelInfo(r.resume_path).MetadataValue("step"), "2");
  Train(data, r, dir + "/resumed.pt");
  const RegNetModel resumed =
      LoadModel(dir + "/resumed.pt", torch::kCPU, &info);
  EXPECT_LT(MaxParameterDifference(*avg, *resumed), 1e-6);
  // A checkpoint written without averaging has no average to continue.
  r.resume_path = dir + "/plain.pt.ckpt";
  try {
    Train(data, r, dir + "/bad.pt");
    ADD_FAILURE() << "resumed an average that was never written";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no weight average"),
              std::string::npos)
        << e.what();
  }
}

TEST(Trainer, InitStartsFromAModelsWeights) {
  const std::string dir = test::MakeTempDir("regnet_train");
  VectorPairSource data(TinyPairs(2, 23));
  const TrainOptions o = QuickOptions({1, 0, 0, 0}, 1);
  Train(data, o, dir + "/a.pt");
  // A step too small to matter from a's weights, against a fresh start.
  TrainOptions fine = o;
  fine.seed = 2;
  fine.learning_rate = 1e-12;
  fine.init_path = dir + "/a.pt";
  Train(data, fine, dir + "/b.pt");
  fine.init_path.clear();
  Train(data, fine, dir + "/c.pt");
  ModelInfo info;
  const RegNetModel a = LoadModel(dir + "/a.pt", torch::kCPU, &info);
  const RegNetModel b = LoadModel(dir + "/b.pt", torch::kCPU, &info);
  EXPECT_NE(info.MetadataValue("init").find(ReadModelInfo(dir + "/a.pt").hash),
            std::string::npos)
      << info.MetadataValue("init");
  const RegNetModel c = LoadModel(dir + "/c.pt", torch::kCPU, &info);
  EXPECT_LT(MaxParameterDifference(*a, *b), 1e-9);
  EXPECT_GT(MaxParameterDifference(*a, *c), 1e-2);
  // Another Jacobian mode's model is refused, naming the file.
  fine.init_path = dir + "/a.pt";
  fine.jacobian_mode = JacobianMode::kNumerical;
  try {
    Train(data, fine, dir + "/d.pt");
    ADD_FAILURE() << "a learned-pose model initialised a numerical run";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a.pt"), std::string::npos);
  }
}

// RunPipeline on two tiny pairs with an untrained model, from a distorted
// start.
struct TinyPipeline {
  RegNetModel model{nullptr};
  std::vector<ImagePair> pairs = TinyPairs(2, 13);
  PairBatch batch;
  torch::Tensor init;

  TinyPipeline() {
    torch::manual_seed(3);
    model = RegNetModel(NetworkConfig::Preset("tiny"));
    model->eval();
    std::vector<const ImagePair*> ptrs = {&pairs[0], &pairs[1]};
    batch = MakePairBatch(ptrs, 128, 96, torch::kCPU);
    std::vector<Rigid3d> starts;
    DistortionOptions d;
    for (const ImagePair& p : pairs) {
      starts.push_back(DistortedPose(p.cam1_from_cam0(),
                                     MeanValidDepth(p.v0.depth), d, p.name, 0));
    }
    init = tg::PosesToTensor(starts, batch.pose_gt.options());
  }

  PipelineOptions Options() const {
    PipelineOptions po;
    po.learned_jacobian = false;
    po.solver.adaptive_lambda = false;
    po.solver.initial_lambda = 1e-2;
    po.solver.iterations_per_level = 3;
    po.solver.min_valid_pixels = 4;
    po.solver.record_iterations = true;
    return po;
  }
};

TEST(RunPipeline, AdaptiveFineLevelsTakeOnlyCostLoweringSteps) {
  TinyPipeline t;
  torch::NoGradGuard no_grad;
  for (const bool adaptive : {false, true}) {
    PipelineOptions po = t.Options();
    po.adaptive_fine_levels = adaptive;
    const PipelineOutput out = RunPipeline(t.model, t.batch, t.init, po);
    ASSERT_EQ(out.lm.level_poses.size(), 4u);
    ASSERT_EQ(out.lm.summaries.size(), 2u);
    int fine_records = 0, rejected = 0;
    for (const RegistrationSummary& s : out.lm.summaries) {
      int last_level = 0;
      for (const IterationRecord& r : s.iterations) {
        // Levels are numbered 0..3 in order across the per-level solves.
        EXPECT_GE(r.level, last_level);
        last_level = r.level;
        if (r.level == 0 || !adaptive) {
          // Fixed damping takes every step that keeps enough valid pixels.
          EXPECT_EQ(r.accepted, r.num_valid >= 4)
              << "level " << r.level << " valid " << r.num_valid;
          continue;
        }
        ++fine_records;
        if (r.accepted) {
          EXPECT_LT(r.new_cost, r.cost) << "level " << r.level;
        } else {
          ++rejected;
          EXPECT_EQ(r.new_cost, r.cost);
        }
      }
      EXPECT_EQ(last_level, 3);
      EXPECT_EQ(s.num_iterations, static_cast<int>(s.iterations.size()));
    }
    if (adaptive) {
      EXPECT_GT(fine_records, 0);
    }
  }
}

TEST(RunPipeline, DetachBetweenLevelsCutsTheGradientToTheStart) {
  TinyPipeline t;
  for (const bool detach : {false, true}) {
    PipelineOptions po = t.Options();
    po.solver.differentiable = true;
    po.solver.record_iterations = false;
    po.solver.initial_lambda = 10.0;  // small, smooth steps
    po.detach_between_levels = detach;
    const torch::Tensor init = t.init.clone().set_requires_grad(true);
    const PipelineOutput out = RunPipeline(t.model, t.batch, init, po);
    out.lm.cam1_from_cam0.sum().backward();
    const torch::Tensor g = init.grad();
    const double norm = g.defined() ? g.abs().sum().item<double>() : 0.0;
    // Cut: the final pose no longer depends on the start (only on the
    // level-0 pose's value); not cut: it does, through all four levels.
    if (detach) {
      EXPECT_EQ(norm, 0.0);
    } else {
      EXPECT_GT(norm, 0.0);
      EXPECT_TRUE(std::isfinite(norm));
    }
  }
}

}  // namespace
}  // namespace regnet
