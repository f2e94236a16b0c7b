#include "core/physics/rewards.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/physics/test_motions.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;

const Skeleton& skeleton() {
  static const Skeleton s = make_skeleton(1.70);
  return s;
}

TEST(ImitationReward, PerfectImitationScoresTheSumOfTheWeights) {
  const Motion m = testing::squat_dance(skeleton(), 40);
  const auto r = imitation_reward(m, m, skeleton());
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->total, 1.0, 1e-12);
  for (double e : r->errors) EXPECT_NEAR(e, 0.0, 1e-20);
  for (double f : r->per_frame) EXPECT_NEAR(f, 1.0, 1e-12);
  EXPECT_NEAR(r->terms[kLocalRotation], 0.6, 1e-12);
  EXPECT_NEAR(r->terms[kJointVelocity], 0.1, 1e-12);
}

// A leaf joint (the left hand) off by theta in every frame: its local and global rotations
// differ by theta, no position and no velocity changes. Mean over 24 joints of theta^2.
TEST(ImitationReward, LeafRotationErrorByHand) {
  const Motion x = testing::standing(20, skeleton());
  Motion y = x;
  const double theta = 0.2;
  for (int f = 0; f < y.frames(); ++f) y.set_rotation(f, kLeftHand, Vec3(0, theta, 0));
  const auto r = imitation_reward(x, y, skeleton());
  ASSERT_TRUE(r.has_value());
  const double e = theta * theta / 24;
  EXPECT_NEAR(r->errors[kLocalRotation], e, 1e-12);
  EXPECT_NEAR(r->errors[kGlobalRotation], e, 1e-12);
  EXPECT_NEAR(r->errors[kWorldPosition], 0.0, 1e-20);
  EXPECT_NEAR(r->errors[kJointVelocity], 0.0, 1e-20);
  EXPECT_NEAR(r->total, 0.6 * std::exp(-60 * e) + 0.1 + 0.2 + 0.1 * std::exp(-40 * e), 1e-12);
  // Frame by frame the same terms (the error is the same in every frame).
  ASSERT_EQ(r->per_frame_terms.size(), static_cast<size_t>(x.frames()));
  for (const auto& t : r->per_frame_terms) {
    EXPECT_NEAR(t[kLocalRotation], 0.6 * std::exp(-60 * e), 1e-12);
    EXPECT_NEAR(t[kWorldPosition], 0.2, 1e-12);
    EXPECT_NEAR(t[kGlobalRotation], 0.1 * std::exp(-40 * e), 1e-12);
  }
}

// The whole imitated body shifted by d: every joint off by d, rotations equal.
TEST(ImitationReward, PositionErrorByHandWithBothNorms) {
  const Motion x = testing::squat_dance(skeleton(), 20);
  Motion y = x;
  const double d = 0.05;
  y.root_position.col(1).array() += d;
  auto r = imitation_reward(x, y, skeleton());
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->errors[kWorldPosition], d * d, 1e-12);
  EXPECT_NEAR(r->total, 0.8 + 0.2 * std::exp(-100 * d * d), 1e-12);
  RewardConfig plain;
  plain.squared_errors = false;
  r = imitation_reward(x, y, skeleton(), plain);
  EXPECT_NEAR(r->errors[kWorldPosition], d, 1e-12);
  EXPECT_NEAR(r->total, 0.8 + 0.2 * std::exp(-100 * d), 1e-12);
}

// The hand turning at c rad/frame in x and 2c in y: velocities differ by c x fps (rad/s).
TEST(ImitationReward, VelocityErrorByHand) {
  Motion x = testing::standing(12, skeleton());
  Motion y = x;
  const double c = 0.01;
  for (int f = 0; f < x.frames(); ++f) {
    x.set_rotation(f, kRightHand, Vec3(c * f, 0, 0));
    y.set_rotation(f, kRightHand, Vec3(2 * c * f, 0, 0));
  }
  const auto r = imitation_reward(x, y, skeleton());
  ASSERT_TRUE(r.has_value());
  const double dw = c * 30;
  EXPECT_NEAR(r->errors[kJointVelocity], dw * dw / 24, 1e-12);
}

TEST(ImitationReward, RejectsMismatchedOrBadMotions) {
  const Motion x = testing::standing(10, skeleton());
  EXPECT_FALSE(imitation_reward(x, testing::standing(9, skeleton()), skeleton()).has_value());
  Motion bad = x;
  bad.root_position(3, 2) = std::numeric_limits<double>::infinity();
  const auto r = imitation_reward(x, bad, skeleton());
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("imitated motion"), std::string::npos) << r.error().message;
  Motion slow = x;
  slow.fps = 15;
  EXPECT_FALSE(imitation_reward(x, slow, skeleton()).has_value());
}

Imitation perfect(const Motion& m, double force_bw) {
  Imitation im;
  im.imitated = m;
  im.body_weight_n = 600;
  im.residual_wrench = RowMatrixXd::Zero(m.frames(), 6);
  im.residual_wrench.col(2).setConstant(force_bw * 600);
  return im;
}

TEST(PolicyReward, AddsTheResidualForceTermInBodyWeights) {
  const Motion m = testing::standing(30, skeleton());
  auto r = policy_reward(m, perfect(m, 0.1), skeleton());
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->imitation, 1.0, 1e-12);
  EXPECT_NEAR(r->residual, 0.1 * std::exp(-30 * 0.01), 1e-12);
  EXPECT_NEAR(r->total, 1.0 + 0.1 * std::exp(-0.3), 1e-12);
  // Zero residual: the maximum, 1.1.
  EXPECT_NEAR(policy_reward(m, perfect(m, 0.0), skeleton())->total, 1.1, 1e-12);
}

TEST(PolicyReward, FailedFramesScoreZero) {
  const Motion m = testing::standing(30, skeleton());
  Imitation im = perfect(m, 0.0);
  im.failed = true;
  im.first_failed_frame = 12;
  const auto r = policy_reward(m, im, skeleton());
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->total, 1.1 * 12 / 30, 1e-12);
  EXPECT_NEAR(r->per_frame[11], 1.1, 1e-12);
  EXPECT_EQ(r->per_frame[12], 0.0);
}

TEST(PolicyReward, RejectsAWrenchOfTheWrongShape) {
  const Motion m = testing::standing(30, skeleton());
  Imitation im = perfect(m, 0.0);
  im.residual_wrench.conservativeResize(29, 6);
  EXPECT_FALSE(policy_reward(m, im, skeleton()).has_value());
}

TEST(AntiFreezing, StandingStillIsZero) {
  const auto r = anti_freezing_reward(testing::standing(60, skeleton()));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->total, 0.0);
}

// The root gliding at v per frame: one of the 75 channels is v, no acceleration.
TEST(AntiFreezing, ConstantVelocityByHand) {
  Motion m = testing::standing(10, skeleton());
  const double v = 0.01;
  for (int f = 0; f < m.frames(); ++f) m.root_position(f, 0) = v * f;
  auto r = anti_freezing_reward(m);
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->velocity, v * v / 75, 1e-15);
  EXPECT_NEAR(r->acceleration, 0.0, 1e-20);
  RewardConfig per_second;
  per_second.anti_freezing_per_second = true;
  r = anti_freezing_reward(m, per_second);
  EXPECT_NEAR(r->velocity, (v * 30) * (v * 30) / 75, 1e-12);
}

// A joint spinning up: angle a f^2 / 2, so velocity a (f + 1/2) and acceleration a per frame.
TEST(AntiFreezing, ConstantAccelerationByHand) {
  Motion m = testing::standing(6, skeleton());
  const double a = 0.02;
  for (int f = 0; f < m.frames(); ++f) m.set_rotation(f, kLeftElbow, Vec3(0, 0, a * f * f / 2));
  const auto r = anti_freezing_reward(m);
  ASSERT_TRUE(r.has_value());
  double v2 = 0;
  for (int f = 0; f < 5; ++f) v2 += std::pow(a * (f + 0.5), 2);
  EXPECT_NEAR(r->velocity, v2 / (5 * 75), 1e-14);
  EXPECT_NEAR(r->acceleration, a * a / 75, 1e-14);
}

TEST(AntiFreezing, FastMotionScoresFarAboveSlowAndStill) {
  const auto slow = anti_freezing_reward(testing::squat_dance(skeleton(), 150, 0.5));
  const auto fast = anti_freezing_reward(testing::squat_dance(skeleton(), 150, 2.0));
  ASSERT_TRUE(slow.has_value() && fast.has_value());
  EXPECT_GT(fast->total, 4 * slow->total);  // velocity x4 squared: x16 for the velocity part
  EXPECT_GT(fast->total, 1e-4);
}

TEST(AntiFreezing, RejectsBadMotions) {
  Motion m = testing::standing(10, skeleton());
  m.local_rotation(2, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(anti_freezing_reward(m).has_value());
  EXPECT_FALSE(anti_freezing_reward(testing::standing(0, skeleton())).has_value());
}

}  // namespace
}  // namespace dancerl::physics
