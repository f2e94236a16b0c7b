#include "core/physics/tracking_env.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/physics/rewards.hpp"
#include "core/physics/tracking_imitator.hpp"
#include "tests/physics/test_motions.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;

class Env : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto h = make_env_humanoid(make_skeleton(1.70), TrackingEnvConfig{});
    ASSERT_TRUE(h.has_value()) << h.error().message;
    humanoid_ = *h;
  }
  static void TearDownTestSuite() { humanoid_.reset(); }
  static TrackingEnv make(const TrackingEnvConfig& config = {}) {
    auto env = TrackingEnv::create(humanoid_, config);
    EXPECT_TRUE(env.has_value()) << env.error().message;
    return std::move(*env);
  }
  const Skeleton& skeleton() const { return humanoid_->skeleton(); }
  static std::shared_ptr<const Humanoid> humanoid_;
};
std::shared_ptr<const Humanoid> Env::humanoid_;

const std::vector<double> kZero(kEnvActionSize, 0.0);

TEST_F(Env, SizesAndLayout) {
  TrackingEnv env = make();
  EXPECT_EQ(env.observation_size(), 499 + 2 * 429);
  EXPECT_EQ(env.action_size(), 75);
  EXPECT_EQ(env.amp_feature_size(), 232);
  EXPECT_EQ(env.observation_layout(),
            "tracking-v1 bodies=24 hinges=69 future=2 obs=1357 action=75 amp=232 physics_hz=120 "
            "hinge_scale=1 force_bw=0.2 torque_bwh=0.2");
  TrackingEnvConfig one;
  one.future_frames = 1;
  EXPECT_EQ(make(one).observation_size(), 928);
  ASSERT_TRUE(env.reset(testing::squat_dance(skeleton()), 10).has_value());
  EXPECT_EQ(static_cast<int>(env.observation().size()), env.observation_size());
  EXPECT_EQ(static_cast<int>(env.amp_features().size()), kAmpFeatureSize);
  auto s = env.step(kZero);
  ASSERT_TRUE(s.has_value()) << s.error().message;
  EXPECT_EQ(static_cast<int>(s->amp.size()), kAmpFeatureSize);
  EXPECT_EQ(s->frame, 11);
}

TEST_F(Env, RefusesAHumanoidOfAnotherRate) {
  TrackingEnvConfig config;
  config.physics_hz = 240;
  EXPECT_FALSE(TrackingEnv::create(humanoid_, config).has_value());
  config.physics_hz = 120;
  config.future_frames = 0;
  EXPECT_FALSE(TrackingEnv::create(humanoid_, config).has_value());
}

TEST_F(Env, ResetPutsTheBodyOnTheReference) {
  TrackingEnv env = make();
  const Motion dance = testing::squat_dance(skeleton());
  ASSERT_TRUE(env.reset(dance, 40).has_value());
  const Imitation im = env.imitation();
  ASSERT_EQ(im.imitated.frames(), 1);
  EXPECT_LT(im.body_distance_m[0], 1e-6);
  // The observation's residual to the next frame: small position differences (one frame of
  // motion), the self part's pelvis height the reference's.
  EXPECT_NEAR(env.observation()[0], dance.root_position(40, 2), 1e-9);
  double largest = 0;
  for (int i = kEnvSelfSize; i < kEnvSelfSize + 72; ++i)
    largest = std::max(largest, std::abs(env.observation()[i]));
  EXPECT_LT(largest, 0.05);
  EXPECT_GT(largest, 1e-4);  // the dance moves between frames 40 and 41
  EXPECT_FALSE(env.reset(dance, dance.frames() - 1).has_value());
  EXPECT_FALSE(env.reset(dance, -1).has_value());
}

TEST_F(Env, APreparedReferenceServesSeveralEnvs) {
  const Motion dance = testing::squat_dance(skeleton(), 30);
  auto prepared = prepare_env_reference(*humanoid_, dance);
  ASSERT_TRUE(prepared.has_value()) << prepared.error().message;
  TrackingEnv a = make(), b = make();
  ASSERT_TRUE(a.reset(*prepared, 3).has_value());
  ASSERT_TRUE(b.reset(dance, 3).has_value());
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(a.step(kZero).has_value());
    ASSERT_TRUE(b.step(kZero).has_value());
  }
  EXPECT_EQ(a.observation(), b.observation());
  EXPECT_FALSE(prepare_env_reference(*humanoid_, slice(dance, 0, 1)).has_value());
  auto other = make_env_humanoid(make_skeleton(1.80), TrackingEnvConfig{});
  ASSERT_TRUE(other.has_value());
  auto env = TrackingEnv::create(*other);
  ASSERT_TRUE(env.has_value());
  EXPECT_FALSE(env->reset(*prepared, 0).has_value());  // prepared for another body
  EXPECT_FALSE(a.reset(std::shared_ptr<const EnvReference>(), 0).has_value());
}

TEST_F(Env, ZeroActionStandsForASecond) {
  TrackingEnv env = make();
  ASSERT_TRUE(env.reset(testing::standing(60, skeleton()), 0).has_value());
  double worst = 0, reward = 0;
  for (int k = 0; k < 30; ++k) {
    auto s = env.step(kZero);
    ASSERT_TRUE(s.has_value()) << s.error().message;
    EXPECT_FALSE(s->terminal) << "frame " << s->frame;
    worst = std::max(worst, s->body_distance_m);
    reward = s->reward;
  }
  RecordProperty("standing_worst_distance_m", std::to_string(worst));
  EXPECT_LT(worst, 0.01);
  EXPECT_GT(reward, 1.0);  // eq. 5 near 1 plus the residual term's 0.1 for no force
  EXPECT_NEAR(env.imitation().residual_wrench.norm(), 0, 1e-12);
}

// With action 0 the env is the tracker's hinge-space PD with the residual wrench bounded to 0.
TEST_F(Env, ZeroActionIsTheTrackerWithoutResidual) {
  const Motion dance = testing::squat_dance(skeleton(), 60);
  ImitatorConfig none;
  none.residual_force_max_bw = 0;
  none.residual_torque_max_bw_h = 0;
  auto tracked = TrackingImitator(humanoid_, none).imitate(dance);
  ASSERT_TRUE(tracked.has_value());
  TrackingEnv env = make();
  ASSERT_TRUE(env.reset(dance, 0).has_value());
  for (int k = 1; k < dance.frames(); ++k) ASSERT_TRUE(env.step(kZero).has_value());
  const Imitation im = env.imitation();
  ASSERT_EQ(im.imitated.frames(), dance.frames());
  double largest = 0;
  for (int k = 0; k < dance.frames(); ++k)
    largest = std::max(largest, std::abs(im.body_distance_m[k] - tracked->body_distance_m[k]));
  EXPECT_LT(largest, 1e-6);
  EXPECT_GT(tracked->body_distance_m.back(), 0.005);  // it is not trivially zero
  EXPECT_EQ(im.physics_steps, tracked->physics_steps);
}

// The observation is in the heading frame: the same dance turned about z (and moved) gives
// the same observation and the same AMP features.
TEST_F(Env, ObservationIgnoresHeading) {
  const Motion dance = testing::squat_dance(skeleton(), 40);
  Motion turned = dance;
  const Quat yaw(Eigen::AngleAxisd(2.0, Vec3::UnitZ()));
  for (int f = 0; f < dance.frames(); ++f) {
    const Vec3 p = yaw * Vec3(dance.root_position.row(f).transpose()) + Vec3(1.5, -0.7, 0);
    for (int c = 0; c < 3; ++c) turned.root_position(f, c) = p[c];
    turned.set_rotation(f, kPelvis,
                        quat_to_axis_angle(yaw * axis_angle_to_quat(dance.rotation(f, kPelvis))));
  }
  TrackingEnv a = make(), b = make();
  ASSERT_TRUE(a.reset(dance, 5).has_value());
  ASSERT_TRUE(b.reset(turned, 5).has_value());
  // Right after the reset (kinematics alone: after steps MuJoCo's friction pyramids, fixed
  // to the contact frame, differ by millimetres with the heading).
  double obs = 0, amp = 0;
  for (int i = 0; i < a.observation_size(); ++i)
    obs = std::max(obs, std::abs(a.observation()[i] - b.observation()[i]));
  for (int i = 0; i < kAmpFeatureSize; ++i)
    amp = std::max(amp, std::abs(a.amp_features()[i] - b.amp_features()[i]));
  EXPECT_LT(obs, 1e-9);
  EXPECT_LT(amp, 1e-9);
  double residual = 0;  // the residual to the next frame is not all zero
  for (int i = kEnvSelfSize; i < kEnvSelfSize + 72; ++i)
    residual = std::max(residual, std::abs(a.observation()[i]));
  EXPECT_GT(residual, 1e-4);
}

TEST_F(Env, AFallIsTerminal) {
  // Tipping forward 40 degrees about the ankles: with no residual support the body cannot
  // follow and the 0.25 m test fires.
  TrackingEnv env = make();
  ASSERT_TRUE(env.reset(testing::leaning(skeleton(), 150, 10, 0.7), 0).has_value());
  int terminal_at = -1;
  for (int k = 0; k < 148 && terminal_at < 0; ++k) {
    auto s = env.step(kZero);
    ASSERT_TRUE(s.has_value()) << s.error().message;
    if (s->terminal) {
      terminal_at = s->frame;
      EXPECT_GT(s->body_distance_m, 0.25);
      EXPECT_NE(s->failure, Failure::kNone);
    }
  }
  EXPECT_GT(terminal_at, 10);
  const Imitation im = env.imitation();
  EXPECT_TRUE(im.failed);
  EXPECT_EQ(im.first_failed_frame, terminal_at);
}

// The bound keeps flight untrackable: a reference floating 0.5 m up for a second cannot be
// followed even with the whole residual force pushing up (0.2 x weight, tanh(5) of it).
TEST_F(Env, TheResidualBoundLeavesFlightUntrackable) {
  const Motion stand = testing::standing(90, skeleton());
  const Motion flying = testing::floating(stand, 20, 40, 0.5);
  TrackingEnv env = make();
  ASSERT_TRUE(env.reset(flying, 0).has_value());
  std::vector<double> up(kEnvActionSize, 0.0);
  up[71] = 5;  // force along z
  bool terminal = false;
  double force = 0;
  for (int k = 0; k < 60 && !terminal; ++k) {
    auto s = env.step(up);
    ASSERT_TRUE(s.has_value());
    terminal = s->terminal;
    force = s->residual_force_bw;
    if (terminal) {
      EXPECT_EQ(s->failure, Failure::kLeftBehind);
    }
  }
  EXPECT_TRUE(terminal);
  EXPECT_NEAR(force, 0.2 * std::tanh(5.0), 1e-12);
  // World z: the force acts upwards whatever the heading.
  const Imitation im = env.imitation();
  EXPECT_NEAR(im.residual_wrench(5, 2), force * humanoid_->body_weight_n(), 1e-9);
}

TEST_F(Env, TheEndOfTheClipTruncates) {
  TrackingEnv env = make();
  const Motion stand = testing::standing(20, skeleton());
  ASSERT_TRUE(env.reset(stand, 15).has_value());
  for (int k = 16; k < 20; ++k) {
    auto s = env.step(kZero);
    ASSERT_TRUE(s.has_value());
    EXPECT_EQ(s->truncated, k == 19) << k;
  }
  EXPECT_FALSE(env.step(kZero).has_value());  // past the end: an error, not a crash
  const Imitation im = env.imitation();
  EXPECT_EQ(im.imitated.frames(), 5);
  EXPECT_EQ(im.residual_wrench.rows(), 5);
}

TEST_F(Env, RewardIsEq5OfTheFramePlusTheResidualTerm) {
  // A pushed body: a residual force and hinge offsets, so every term is off its maximum.
  TrackingEnv env = make();
  const Motion dance = testing::squat_dance(skeleton());
  const int start = 30;
  ASSERT_TRUE(env.reset(dance, start).has_value());
  std::vector<double> action(kEnvActionSize, 0.0);
  for (int i = 0; i < 69; ++i) action[i] = 0.2 * std::sin(i);
  action[69] = 0.5;  // force along heading x
  StepResult last;
  for (int k = 0; k < 5; ++k) {
    auto s = env.step(action);
    ASSERT_TRUE(s.has_value());
    last = *s;
  }
  const Imitation im = env.imitation();
  const int k = last.frame;
  // Eq. 5 of the last frame, from imitation_reward on the two-frame motions [k - 1, k]: its
  // last frame's joint velocities are those of the interval before it, as the env's.
  auto r =
      imitation_reward(slice(dance, k - 1, 2), slice(im.imitated, k - 1 - start, 2), skeleton());
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(last.imitation, r->per_frame[1], 1e-9);
  EXPECT_LT(last.imitation, 0.99);
  const double weight = humanoid_->body_weight_n();
  const double f = 0.2 * weight * std::tanh(0.5) / weight;
  EXPECT_NEAR(last.residual_force_bw, f, 1e-12);
  EXPECT_NEAR(last.residual, 0.1 * std::exp(-30 * f * f), 1e-12);
  EXPECT_NEAR(last.reward, last.imitation + last.residual, 1e-12);
  EXPECT_NEAR(im.residual_wrench.row(k - 1 - start).head<3>().norm(), f * weight, 1e-9);
}

TEST_F(Env, BadActionsAreErrors) {
  TrackingEnv env = make();
  EXPECT_FALSE(env.step(kZero).has_value());  // before reset
  ASSERT_TRUE(env.reset(testing::standing(30, skeleton()), 0).has_value());
  EXPECT_FALSE(env.step(std::vector<double>(74, 0.0)).has_value());
  EXPECT_FALSE(env.step(std::vector<double>(76, 0.0)).has_value());
  std::vector<double> nan = kZero;
  nan[5] = std::numeric_limits<double>::quiet_NaN();
  auto s = env.step(nan);
  ASSERT_FALSE(s.has_value());
  EXPECT_NE(s.error().message.find("not finite"), std::string::npos);
  nan[5] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(env.step(nan).has_value());
  // Huge finite actions: targets clamp to the limits, the wrench to its bound; no NaN.
  std::vector<double> huge(kEnvActionSize, 1e12);
  for (int k = 0; k < 5; ++k) {
    auto h = env.step(huge);
    ASSERT_TRUE(h.has_value());
    EXPECT_LE(h->residual_force_bw, 0.2 + 1e-12);
    for (double x : env.observation()) ASSERT_TRUE(std::isfinite(x));
  }
}

}  // namespace
}  // namespace dancerl::physics
