#include "core/nn/feature_network.h"

#include <gtest/gtest.h>

#include <fstream>

#include "core/nn/depth_network.h"
#include "core/nn/jacobian_network.h"
#include "core/nn/network_config.h"
#include "core/nn/regnet_model.h"
#include "core/nn/regnet_model_torch.h"
#include "core/util/check.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

void ExpectShape(const torch::Tensor& t, std::vector<int64_t> shape) {
  EXPECT_EQ(t.sizes().vec(), shape);
}

TEST(NetworkConfig, PresetsAreValidAndRoundTrip) {
  for (const std::string& name : NetworkConfigNames()) {
    const NetworkConfig c = NetworkConfig::Preset(name);
    EXPECT_EQ(c.name, name);
    EXPECT_EQ(NetworkConfig::Parse(c.ToString()), c);
  }
  EXPECT_THROW(NetworkConfig::Preset("huge"), Error);
  NetworkConfig bad = NetworkConfig::Preset("cpu");
  bad.input_width = 250;
  EXPECT_THROW(bad.Check(), Error);
  EXPECT_THROW(NetworkConfig::Parse("name=x\nbogus=1\n"), Error);
}

TEST(FeatureNetwork, CpuConfigShapes) {
  torch::NoGradGuard no_grad;
  const NetworkConfig c = NetworkConfig::Preset("cpu");
  FeatureNetwork net(c);
  const auto f = net->forward(torch::rand({2, 3, 192, 256}));
  ASSERT_EQ(f.size(), 4u);
  ExpectShape(f[0], {2, 64, 6, 8});
  ExpectShape(f[1], {2, 32, 12, 16});
  ExpectShape(f[2], {2, 16, 24, 32});
  ExpectShape(f[3], {2, 8, 48, 64});
  EXPECT_THROW(net->forward(torch::rand({1, 3, 96, 128})), Error);
  DepthNetwork depth(c);
  const DepthBasisOutput d = depth->forward(torch::rand({2, 3, 192, 256}));
  ExpectShape(d.bases, {2, 8, 48, 64});
  ExpectShape(d.weights, {2, 8});
  EXPECT_GT(DepthFromBasis(d.bases, d.weights).min().item<double>(), 0.0);
}

TEST(FeatureNetwork, PaperConfigShapes) {
  torch::NoGradGuard no_grad;
  const NetworkConfig c = NetworkConfig::Preset("paper");
  FeatureNetwork net(c);
  const auto f = net->forward(torch::rand({1, 3, 384, 512}));
  ExpectShape(f[0], {1, 256, 12, 16});
  ExpectShape(f[1], {1, 128, 24, 32});
  ExpectShape(f[2], {1, 64, 48, 64});
  ExpectShape(f[3], {1, 32, 96, 128});
  JacobianNetwork jpn(c);
  ExpectShape(jpn->forward(f[0], f[0]), {1, 256 * 6, 12, 16});
}

TEST(FeatureNetwork, BlurPoolKeepsConstantsAndHalves) {
  BlurPool pool(5);
  const torch::Tensor x = torch::full({1, 3, 8, 12}, 0.7);
  const torch::Tensor y = pool->forward(x);
  ExpectShape(y, {1, 3, 4, 6});
  EXPECT_NEAR(y.min().item<double>(), 0.7, 1e-6);
  EXPECT_NEAR(y.max().item<double>(), 0.7, 1e-6);
}

TEST(JacobianNetwork, ModesAndJacobianSourceLayout) {
  torch::NoGradGuard no_grad;
  NetworkConfig c = NetworkConfig::Preset("tiny");
  JacobianNetwork pose_net(c);
  const int64_t c0 = c.feature_channels[0];
  const torch::Tensor f = torch::rand({2, c0, 3, 4});
  ExpectShape(pose_net->forward(f, f), {2, c0 * 6, 3, 4});
  c.jacobian_mode = JacobianMode::kLearnedFeatureGradient;
  JacobianNetwork grad_net(c);
  ExpectShape(grad_net->forward(f, f), {2, c0 * 2, 3, 4});
  c.jacobian_mode = JacobianMode::kNumerical;
  EXPECT_THROW(JacobianNetwork{c}, Error);

  WarpState state;
  state.level = 0;
  state.f1 = f;
  state.f2 = f;
  state.f2_warped = f;
  state.valid = torch::ones({2, 1, 3, 4}, torch::kBool);
  state.uv = torch::rand({2, 3, 4, 2}) * 3 + 0.5;
  state.duv_ddelta = torch::rand({2, 3, 4, 2, 6});
  LearnedJacobian pose_source(pose_net, JacobianMode::kLearnedPose, false);
  ExpectShape(pose_source.PoseJacobian(state), {2, 3, 4, c0, 6});
  LearnedJacobian grad_source(grad_net, JacobianMode::kLearnedFeatureGradient,
                              true);
  ExpectShape(grad_source.PoseJacobian(state), {2, 3, 4, c0, 6});
  // Entry (c, j) of pixel (y, x) is output channel c * 6 + j.
  const torch::Tensor raw = pose_net->forward(f, f);
  const torch::Tensor j = pose_source.PoseJacobian(state);
  EXPECT_FLOAT_EQ(j[1][2][3][c0 - 1][4].item<float>(),
                  raw[1][(c0 - 1) * 6 + 4][2][3].item<float>());
  // Other levels get the numerical Jacobian.
  state.level = 1;
  EXPECT_TRUE(torch::allclose(pose_source.PoseJacobian(state),
                              NumericalJacobian().PoseJacobian(state)));
}

TEST(RegNetModel, SaveLoadGivesIdenticalOutputsAndHash) {
  const std::string dir = test::MakeTempDir("regnet_model");
  torch::manual_seed(3);
  RegNetModel model(NetworkConfig::Preset("tiny"));
  const std::string path = dir + "/m.pt";
  const ModelInfo saved = SaveModel(model, path, "seed=3\nlm_lambda=0.01\n");
  EXPECT_EQ(saved.hash.size(), 16u);
  EXPECT_EQ(saved.hash, HashFileHex(path));

  ModelInfo info;
  RegNetModel loaded = LoadModel(path, torch::kCPU, &info);
  EXPECT_EQ(info.hash, saved.hash);
  EXPECT_EQ(info.config, model->config());
  EXPECT_EQ(info.MetadataValue("lm_lambda"), "0.01");
  EXPECT_EQ(info.MetadataValue("missing"), "");
  EXPECT_NE(info.Brief().find(saved.hash), std::string::npos);
  EXPECT_EQ(ReadModelInfo(path).hash, saved.hash);

  torch::NoGradGuard no_grad;
  const torch::Tensor x = torch::rand({1, 3, 96, 128});
  const auto a = model->fln()->forward(x);
  const auto b = loaded->fln()->forward(x);
  for (int l = 0; l < 4; ++l)
    EXPECT_TRUE(torch::equal(a[l], b[l])) << "level " << l;
  EXPECT_TRUE(torch::equal(model->jpn()->forward(a[0], a[0]),
                           loaded->jpn()->forward(b[0], b[0])));
  EXPECT_TRUE(torch::equal(model->depth()->forward(x).bases,
                           loaded->depth()->forward(x).bases));
  // Saving the loaded model again reproduces the bytes.
  EXPECT_EQ(SaveModel(loaded, dir + "/m2.pt", "seed=3\nlm_lambda=0.01\n").hash,
            saved.hash);

  std::ofstream(dir + "/bad.pt") << "not a model";
  EXPECT_THROW(ReadModelInfo(dir + "/bad.pt"), Error);
  EXPECT_THROW(ReadModelInfo(dir + "/absent.pt"), Error);
}

}  // namespace
}  // namespace regnet
