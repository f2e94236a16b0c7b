#include "core/physics/amp_features.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/physics/tracking_env.hpp"
#include "tests/physics/test_motions.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;

class Amp : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto h = make_env_humanoid(make_skeleton(1.70), TrackingEnvConfig{});
    ASSERT_TRUE(h.has_value()) << h.error().message;
    humanoid_ = *h;
  }
  static void TearDownTestSuite() { humanoid_.reset(); }
  const Skeleton& skeleton() const { return humanoid_->skeleton(); }
  static std::shared_ptr<const Humanoid> humanoid_;

  // Largest difference per feature block between the simulation put onto every frame of
  // `m` (frames 1..n-2, by the env's reference-state initialization) and the motion's own.
  struct Errors {
    double pose = 0, velocity = 0;
  };
  Errors compare(const Motion& m) const {
    auto env = TrackingEnv::create(humanoid_);
    EXPECT_TRUE(env.has_value());
    auto kinematic = amp_features(m, skeleton());
    EXPECT_TRUE(kinematic.has_value());
    Errors e;
    for (int f = 1; f + 1 < m.frames(); ++f) {
      EXPECT_TRUE(env->reset(m, f).has_value());
      const std::vector<double>& sim = env->amp_features();
      for (int i = 0; i < kAmpFeatureSize; ++i) {
        const double d = std::abs(sim[i] - (*kinematic)(f, i));
        const bool velocity = (i >= 7 && i < 13) || (i >= 151 && i < 220);
        double& slot = velocity ? e.velocity : e.pose;
        slot = std::max(slot, d);
      }
    }
    return e;
  }
};
std::shared_ptr<const Humanoid> Amp::humanoid_;

TEST_F(Amp, HeadingRemovesYawOnly) {
  const Quat yaw(Eigen::AngleAxisd(0.7, Vec3::UnitZ()));
  const Quat tilt(Eigen::AngleAxisd(0.3, Vec3::UnitY()));
  EXPECT_NEAR(heading_quat(yaw * tilt).angularDistance(yaw), 0, 1e-12);
  EXPECT_NEAR(heading_quat(Quat::Identity()).angularDistance(Quat::Identity()), 0, 1e-12);
}

TEST_F(Amp, RestPoseFeaturesByHand) {
  const Motion rest = rest_motion(3, skeleton());
  auto f = amp_features(rest, skeleton());
  ASSERT_TRUE(f.has_value());
  ASSERT_EQ(f->rows(), 3);
  ASSERT_EQ(f->cols(), kAmpFeatureSize);
  EXPECT_NEAR((*f)(1, 0), skeleton().offsets(kPelvis, 2), 1e-12);  // root height
  // Identity rotations: 6-d (1 0 0 0 1 0); no velocity.
  for (int i : {1, 5, 13, 17, 13 + 6 * 22, 17 + 6 * 22}) EXPECT_DOUBLE_EQ((*f)(1, i), 1.0) << i;
  for (int i = 7; i < 13; ++i) EXPECT_DOUBLE_EQ((*f)(1, i), 0.0);
  // The left wrist in the T-pose: 0.4315 H to the left (+x) of the pelvis and 0.288 H up.
  const double h = skeleton().height_m;
  EXPECT_NEAR((*f)(1, 220), 0.4315 * h, 1e-9);
  EXPECT_NEAR((*f)(1, 222), (0.818 - 0.530) * h, 1e-9);
  EXPECT_NEAR((*f)(1, 223), -0.4315 * h, 1e-9);  // the right wrist
  EXPECT_FALSE(amp_features(rest_motion(1, skeleton()), skeleton()).has_value());
}

// Constant rates (the root translating and turning, joints turning about fixed axes): the
// motion's finite differences are exact, so both sources agree to the hinge-rate solve.
TEST_F(Amp, SimulationAndMotionAgreeAtConstantRates) {
  const int n = 12;
  Motion m = rest_motion(n, skeleton());
  const double v[3] = {0.4, -0.2, 0.05};  // m/s
  for (int f = 0; f < n; ++f) {
    for (int c = 0; c < 3; ++c) m.root_position(f, c) += v[c] * f / m.fps;
    m.set_rotation(f, kPelvis, Vec3(0, 0, 0.05 * f));
    m.set_rotation(f, kLeftElbow, Vec3(0, 0, -0.04 * f));
    m.set_rotation(f, kRightShoulder, Vec3(0, -0.03 * f, 0.01 * f));
    m.set_rotation(f, kLeftKnee, Vec3(0.05 * f, 0, 0));
    m.set_rotation(f, kSpine2, Vec3(0.01 * f, 0.0, 0.02 * f));
  }
  const Errors e = compare(m);
  EXPECT_LT(e.pose, 1e-9);
  EXPECT_LT(e.velocity, 1e-3);  // hinge_rates' damped least squares
  auto f = amp_features(m, skeleton());
  // The root velocity in the heading frame: v turned by minus the yaw at frame 5.
  const double c = std::cos(0.25), s = std::sin(0.25);
  EXPECT_NEAR((*f)(5, 7), c * 0.4 + s * -0.2, 1e-9);
  EXPECT_NEAR((*f)(5, 8), -s * 0.4 + c * -0.2, 1e-9);
  EXPECT_NEAR((*f)(5, 9), 0.05, 1e-9);
  EXPECT_NEAR((*f)(5, 12), 0.05 * m.fps, 1e-9);  // yaw rate
}

// A dance: velocities agree within the finite-difference error (the simulation is put on the
// reference with the velocity of the interval after the frame, the motion's is central).
TEST_F(Amp, SimulationAndMotionAgreeOnADance) {
  const Errors e = compare(testing::squat_dance(skeleton(), 40));
  RecordProperty("dance_velocity_error", std::to_string(e.velocity));
  EXPECT_LT(e.pose, 1e-6);
  EXPECT_LT(e.velocity, 0.5);
}

}  // namespace
}  // namespace dancerl::physics
