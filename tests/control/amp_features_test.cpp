// AMP's frame features: hand values for a turned and a tilted root, invariance under a turn
// about the vertical and a horizontal shift of the whole body, and the transition layout.

#include "core/control/amp_features.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace dancerl::control {
namespace {

using Eigen::AngleAxisd;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using nn::Index;
using nn::Matrix;

constexpr double kPi = std::numbers::pi;

TEST(AmpFeatures, TurnedRootAgainstHandValues) {
  AmpFrame f;
  f.root_position = {2, 3, 0.9};
  f.root_rotation = Quaterniond(AngleAxisd(kPi / 2, Vector3d::UnitZ()));  // facing world +y
  f.root_linear_velocity = {0, 1, 0};                                     // forward
  f.root_angular_velocity = {0, 0, 2};
  f.joint_rotations = {Quaterniond::Identity(),
                       Quaterniond(AngleAxisd(kPi / 6, Vector3d::UnitX()))};
  f.joint_velocities = {0.25, -0.5};
  f.end_effectors = {{2, 3.5, 0.1}};  // 0.5 m ahead of the root, 0.8 m below
  const std::vector<double> phi = amp_features(f);
  ASSERT_EQ(static_cast<Index>(phi.size()), amp_feature_count(2, 2, 1));
  const double s = 0.5, c = std::sqrt(3.0) / 2;
  const std::vector<double> expected = {
      0.9,                        // height
      1,    0,    0,   0, 0,  1,  // root rotation in its heading frame: identity
      1,    0,    0,              // forward velocity on the heading x axis
      0,    0,    2,              // yaw rate unchanged
      1,    0,    0,   0, 0,  1,  // identity joint
      1,    0,    0,   0, -s, c,  // 30 degrees about x: R e_z = (0, -sin, cos)
      0.25, -0.5,                 // joint velocities as given
      0.5,  0,    -0.8};          // end effector in the heading frame
  ASSERT_EQ(phi.size(), expected.size());
  for (size_t i = 0; i < phi.size(); ++i) EXPECT_NEAR(phi[i], expected[i], 1e-12) << i;
}

TEST(AmpFeatures, InvariantToTurnAndHorizontalShiftOfTheBody) {
  AmpFrame f;
  f.root_position = {0.3, -1.2, 0.85};
  f.root_rotation = Quaterniond(AngleAxisd(0.7, Vector3d::UnitZ()) *
                                AngleAxisd(0.2, Vector3d(1, 1, 0).normalized()));
  f.root_linear_velocity = {0.4, -0.1, 0.05};
  f.root_angular_velocity = {0.1, 0.3, -0.6};
  f.joint_rotations = {Quaterniond(AngleAxisd(0.5, Vector3d(0, 1, 1).normalized()))};
  f.joint_velocities = {1.0, 2.0, 3.0};
  f.end_effectors = {{0.5, -1.0, 0.1}, {0.1, -1.4, 1.2}};
  AmpFrame g = f;
  const Quaterniond turn(AngleAxisd(0.65, Vector3d::UnitZ()));
  const Vector3d shift(4, -2, 0);
  g.root_position = turn * f.root_position + shift;
  g.root_rotation = turn * f.root_rotation;
  g.root_linear_velocity = turn * f.root_linear_velocity;
  g.root_angular_velocity = turn * f.root_angular_velocity;
  for (Vector3d& p : g.end_effectors) p = turn * p + shift;
  const std::vector<double> a = amp_features(f), b = amp_features(g);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-12) << i;
  // A tilt is not a turn: the features see it.
  g.root_rotation = Quaterniond(AngleAxisd(0.3, Vector3d::UnitX())) * f.root_rotation;
  EXPECT_GT(std::abs(amp_features(g)[6] - a[6]) + std::abs(amp_features(g)[5] - a[5]), 0.01);
}

TEST(AmpFeatures, TransitionsPairConsecutiveFrames) {
  std::vector<AmpFrame> frames(3);
  for (size_t t = 0; t < 3; ++t) frames[t].root_position.z() = 0.5 + 0.1 * static_cast<double>(t);
  const Matrix<float> x = transition_features<float>(frames);
  ASSERT_EQ(x.rows(), 2);
  ASSERT_EQ(x.cols(), 2 * amp_feature_count(0, 0, 0));
  EXPECT_FLOAT_EQ(x(0, 0), 0.5f);
  EXPECT_FLOAT_EQ(x(0, 13), 0.6f);
  EXPECT_FLOAT_EQ(x(1, 0), 0.6f);
  EXPECT_FLOAT_EQ(x(1, 13), 0.7f);
}

}  // namespace
}  // namespace dancerl::control
