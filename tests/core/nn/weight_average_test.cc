#include "core/nn/weight_average.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/util/check.h"
#include "tests/test_util.h"

namespace regnet {
namespace {

TEST(WeightAverage, UpdateBlendsWithTheWarmedUpDecay) {
  torch::Tensor w = torch::zeros({2});
  WeightAverage average({w}, 0.5);
  w.fill_(1.0);
  average.Update();  // t = 1: d = min(0.5, 1 / 10) = 0.1
  EXPECT_NEAR(average.values()[0][0].item<double>(), 0.9, 1e-6);
  w.fill_(2.0);
  average.Update();  // t = 2: d = 2 / 11
  const double d2 = 2.0 / 11.0;
  const double a2 = d2 * 0.9 + (1 - d2) * 2.0;
  EXPECT_NEAR(average.values()[0][1].item<double>(), a2, 1e-6);
  for (int t = 3; t <= 20; ++t) average.Update();  // d reaches the decay
  w.fill_(0.0);
  const double before = average.values()[0][0].item<double>();
  average.Update();
  EXPECT_NEAR(average.values()[0][0].item<double>(), 0.5 * before, 1e-6);
  EXPECT_EQ(average.steps(), 21);
  // The parameters themselves are untouched.
  EXPECT_EQ(w.abs().sum().item<double>(), 0.0);
}

TEST(WeightAverage, SwapExchangesAndTwiceRestores) {
  torch::Tensor w = torch::full({3}, 4.0);
  WeightAverage average({w}, 0.9);
  w.fill_(7.0);
  average.Reset(5);
  EXPECT_EQ(average.steps(), 5);
  w.fill_(1.0);
  average.Swap();
  EXPECT_EQ(w[0].item<double>(), 7.0);
  EXPECT_EQ(average.values()[0][0].item<double>(), 1.0);
  {
    ScopedAveragedWeights back(&average);
    EXPECT_EQ(w[2].item<double>(), 1.0);
  }
  EXPECT_EQ(w[2].item<double>(), 7.0);
  ScopedAveragedWeights none(nullptr);  // no average: nothing to swap
  EXPECT_EQ(w[1].item<double>(), 7.0);
}

TEST(WeightAverage, SaveAndLoadRoundTripAndCheckShapes) {
  const std::string dir = test::MakeTempDir("regnet_average");
  torch::Tensor a = torch::arange(6, torch::kFloat).reshape({2, 3});
  torch::Tensor b = torch::ones({4});
  WeightAverage average({a, b}, 0.9);
  average.Save(dir + "/avg");
  a.zero_();
  WeightAverage loaded({a, b}, 0.9);
  loaded.Load(dir + "/avg", 12);
  EXPECT_EQ(loaded.steps(), 12);
  EXPECT_TRUE(torch::equal(loaded.values()[0],
                           torch::arange(6, torch::kFloat).reshape({2, 3})));
  torch::Tensor c = torch::ones({3, 2});
  WeightAverage other({c, b}, 0.9);
  try {
    other.Load(dir + "/avg", 0);
    ADD_FAILURE() << "an average of other shapes was loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir + "/avg"), std::string::npos);
  }
  WeightAverage fewer({b}, 0.9);
  EXPECT_THROW(fewer.Load(dir + "/avg", 0), Error);
  EXPECT_THROW(fewer.Load(dir + "/missing", 0), Error);
  EXPECT_THROW(WeightAverage({b}, 1.0), Error);
  EXPECT_THROW(WeightAverage({b}, -0.1), Error);
}

}  // namespace
}  // namespace regnet
