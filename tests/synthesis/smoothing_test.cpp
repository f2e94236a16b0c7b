#include "synthesis/smoothing.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace dancerl::corpus {
namespace {

constexpr double kPi = std::numbers::pi;

std::vector<Pose> turning(int frames, double rad_per_frame) {
  std::vector<Pose> poses(static_cast<size_t>(frames));
  for (int f = 0; f < frames; ++f) poses[f].local[motion::kLeftShoulder] = rot_z(rad_per_frame * f);
  return poses;
}

TEST(TurnRates, SlowMotionIsLeftAlone) {
  std::vector<Pose> poses = turning(30, 0.1);
  const std::vector<Pose> before = poses;
  const int joints[] = {motion::kLeftShoulder};
  EXPECT_EQ(limit_turn_rates(poses, joints, 0.2), 0);
  for (size_t f = 0; f < poses.size(); ++f)
    EXPECT_TRUE(poses[f].local[motion::kLeftShoulder].isApprox(before[f].local[motion::kLeftShoulder]));
}

TEST(TurnRates, AFlipIsSpreadAtTheCappedRateAndOnlyThatJointMoves) {
  // Held at 0, then flipped by 170 degrees in one frame and held there.
  std::vector<Pose> poses(40);
  for (int f = 20; f < 40; ++f) {
    poses[f].local[motion::kLeftShoulder] = rot_z(170.0 * kPi / 180.0);
    poses[f].local[motion::kLeftElbow] = rot_z(1.0);  // also jumps, but is not limited
  }
  const int joints[] = {motion::kLeftShoulder};
  const double cap = 0.3;
  const int replaced = limit_turn_rates(poses, joints, cap);
  // 2.967 rad at 0.3 rad/frame needs 10 intervals: the span widens symmetrically to 11.
  EXPECT_GE(replaced, 9);
  EXPECT_LE(replaced, 11);
  for (size_t f = 0; f + 1 < poses.size(); ++f)
    EXPECT_LE(turn_angle(poses[f].local[motion::kLeftShoulder],
                         poses[f + 1].local[motion::kLeftShoulder]),
              cap + 1e-9)
        << f;
  EXPECT_TRUE(poses[0].local[motion::kLeftShoulder].isApprox(Quat::Identity()));
  EXPECT_NEAR(turn_angle(poses[39].local[motion::kLeftShoulder], rot_z(170.0 * kPi / 180.0)), 0,
              1e-12);
  EXPECT_NEAR(turn_angle(poses[19].local[motion::kLeftElbow], poses[20].local[motion::kLeftElbow]),
              1.0, 1e-12);
}

TEST(TurnRates, QuaternionSignDoesNotCountAsATurn) {
  std::vector<Pose> poses = turning(10, 0.05);
  poses[5].local[motion::kHead] = Quat(-1, 0, 0, 0);  // the identity, other sign
  const int joints[] = {motion::kHead};
  EXPECT_EQ(limit_turn_rates(poses, joints, 0.01), 0);
}

TEST(TurnRates, AJumpAtTheEndIsSpreadBackwardsAndTheLastFrameKept) {
  std::vector<Pose> poses(6);
  poses[5].local[motion::kRightWrist] = rot_x(2.0);
  const int joints[] = {motion::kRightWrist};
  // The span can only widen backwards: frames 1..5, four intervals of 0.5 rad.
  EXPECT_EQ(limit_turn_rates(poses, joints, 0.5), 3);
  EXPECT_NEAR(turn_angle(poses[0].local[motion::kRightWrist], poses[1].local[motion::kRightWrist]),
              0.0, 1e-12);
  for (size_t f = 1; f + 1 < poses.size(); ++f)
    EXPECT_NEAR(turn_angle(poses[f].local[motion::kRightWrist], poses[f + 1].local[motion::kRightWrist]),
                0.5, 1e-9);
  EXPECT_TRUE(poses[5].local[motion::kRightWrist].isApprox(rot_x(2.0)));
}

}  // namespace
}  // namespace dancerl::corpus
