#include "core/geometry/trajectory.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/geometry/se3.h"

namespace regnet {
namespace {

using Names = std::vector<std::string>;

TEST(SplitSequencePairName, SplitsAtTheOnlyUnderscore) {
  std::string a, b;
  ASSERT_TRUE(
      SplitSequencePairName("1305031102.175304_1305031102.211214", &a, &b));
  EXPECT_EQ(a, "1305031102.175304");
  EXPECT_EQ(b, "1305031102.211214");
  for (const char* bad : {"pair0", "a_b_c", "_b", "a_", ""}) {
    EXPECT_FALSE(SplitSequencePairName(bad, &a, &b)) << bad;
  }
}

TEST(SequenceChainOrder, OrdersShuffledPairsIntoOneChain) {
  Names frames;
  const auto order = SequenceChainOrder({"2_3", "1_2", "3_4"}, &frames);
  ASSERT_TRUE(order.has_value());
  EXPECT_EQ(*order, (std::vector<size_t>{1, 0, 2}));
  EXPECT_EQ(frames, (Names{"1", "2", "3", "4"}));
}

TEST(SequenceChainOrder, RefusesWhatIsNoSingleChain) {
  const std::vector<Names> bad = {
      {},                     // nothing
      {"1_2", "3_4"},         // a gap
      {"1_2", "1_3"},         // two pairs leave frame 1
      {"1_3", "2_3"},         // two pairs arrive at frame 3
      {"1_2", "2_1"},         // a cycle
      {"1_2", "2_3", "3_2"},  // back to a frame
      {"1_1"},                // a frame with itself
      {"pair0", "pair1"},     // no sequence names
      {"1_3", "1_2", "2_3"},  // stride-2 and stride-1 pairs mixed
  };
  for (const Names& names : bad) {
    EXPECT_FALSE(SequenceChainOrder(names, nullptr).has_value())
        << ::testing::PrintToString(names);
  }
}

// A known trajectory: world_from_cam of 5 frames on a helix, turning.
std::vector<Rigid3d> Helix() {
  std::vector<Rigid3d> world_from_cam;
  for (int k = 0; k < 5; ++k) {
    world_from_cam.emplace_back(
        SO3Exp(Eigen::Vector3d(0.02 * k, 0.1 * k, -0.03 * k)),
        Eigen::Vector3d(std::cos(0.3 * k), std::sin(0.3 * k), 0.05 * k));
  }
  return world_from_cam;
}

TEST(ChainPairMotions, RebuildsTheTrajectoryFromItsPairMotions) {
  const std::vector<Rigid3d> truth = Helix();
  // Pair k's ground truth as a pair stores it: cam_{k+1}_from_cam_k =
  // cam_from_world_{k+1} * world_from_cam_k.
  std::vector<Rigid3d> next_from_prev;
  for (size_t k = 0; k + 1 < truth.size(); ++k) {
    next_from_prev.push_back(truth[k + 1].Inverse() * truth[k]);
  }
  const std::vector<Rigid3d> chained =
      ChainPairMotions(truth[0], next_from_prev);
  ASSERT_EQ(chained.size(), truth.size());
  for (size_t k = 0; k < truth.size(); ++k) {
    EXPECT_TRUE(chained[k].ToMatrix().isApprox(truth[k].ToMatrix(), 1e-12))
        << "frame " << k;
  }
}

TEST(ChainPairMotions, MovesTheCameraByTheInverseOfEachPairMotion) {
  // The camera moves 0.1 along its own +x: points move by -0.1 in x, so
  // cam1_from_cam0 has translation (-0.1, 0, 0).
  const Rigid3d step(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.1, 0, 0));
  const std::vector<Rigid3d> chained =
      ChainPairMotions(Rigid3d::Identity(), {step, step});
  ASSERT_EQ(chained.size(), 3u);
  EXPECT_TRUE(chained[2].translation.isApprox(Eigen::Vector3d(0.2, 0, 0)));
  EXPECT_EQ(ChainPairMotions(Rigid3d::Identity(), {}).size(), 1u);
}

}  // namespace
}  // namespace regnet
