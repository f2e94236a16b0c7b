// physics::Scorer: imitation + rewards + metrics of one motion (score.hpp).

#include "core/physics/score.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "core/metrics/penetration.hpp"
#include "core/motion/fk.hpp"
#include "core/physics/humanoid.hpp"
#include "tests/physics/test_motions.hpp"

namespace dancerl::physics {
namespace {

using motion::make_skeleton;
using motion::Motion;

class ScoreTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto h = make_humanoid(make_skeleton(1.70));
    ASSERT_TRUE(h.has_value()) << h.error().message;
    humanoid_ = *h;
  }
  static void TearDownTestSuite() { humanoid_.reset(); }
  static Scorer scorer(ScoreConfig config = {}) { return Scorer(humanoid_, config); }
  static const motion::Skeleton& skeleton() { return humanoid_->skeleton(); }
  static std::shared_ptr<const Humanoid> humanoid_;
};
std::shared_ptr<const Humanoid> ScoreTest::humanoid_;

void expect_all_finite(const Score& s) {
  EXPECT_TRUE(std::isfinite(s.r_imit));
  EXPECT_TRUE(std::isfinite(s.r_anti));
  EXPECT_TRUE(std::isfinite(s.r_policy));
  for (const auto& [name, value] : s.metrics) EXPECT_TRUE(std::isfinite(value)) << name;
  EXPECT_TRUE(s.imitated.root_position.allFinite());
  EXPECT_TRUE(s.imitated.local_rotation.allFinite());
}

// Standing still: r_imit at its maximum, r_anti 0, no penetration, the stable metric names.
TEST_F(ScoreTest, StandingStillScoresTheMaximumWithTheStableMetricNames) {
  Scorer s = scorer();
  const auto score = s.score(testing::standing(60, skeleton()));
  ASSERT_TRUE(score.has_value()) << score.error().message;
  EXPECT_GT(score->r_imit, 0.99);
  EXPECT_LE(score->r_imit, 1.0 + 1e-12);
  EXPECT_GT(score->r_policy, 1.09);
  EXPECT_LT(score->r_anti, 1e-12);
  EXPECT_FALSE(score->failed);
  EXPECT_EQ(score->failure, "none");
  EXPECT_EQ(score->imitated.frames(), 60);
  std::set<std::string> names;
  for (const auto& [name, value] : score->metrics) names.insert(name);
  for (const char* name :
       {"penetration_rate", "pfc", "magnitude", "mean_residual_force", "max_residual_force", "self_contact_force",
        "mean_body_distance", "max_body_distance", "r_imit_local_rotation", "r_imit_joint_velocity",
        "r_imit_world_position", "r_imit_global_rotation", "r_policy_residual", "r_anti_velocity",
        "r_anti_acceleration"})
    EXPECT_TRUE(names.count(name)) << name;
  EXPECT_FALSE(names.count("bas"));  // no beats given
  EXPECT_EQ(*score->metric("penetration_rate"), 0.0);
  EXPECT_EQ(*score->metric("magnitude"), 0.0);
  EXPECT_EQ(score->metric("no_such_metric"), nullptr);
  // The four eq. 5 terms sum to r_imit.
  const double terms =
      *score->metric("r_imit_local_rotation") + *score->metric("r_imit_joint_velocity") +
      *score->metric("r_imit_world_position") + *score->metric("r_imit_global_rotation");
  EXPECT_NEAR(terms, score->r_imit, 1e-12);
  EXPECT_EQ(score->kinetic_features.size(), 72u);
  EXPECT_EQ(score->geometric_features.size(), 32u);
  EXPECT_EQ(score->penetrating_parts.size(), 60u);
  expect_all_finite(*score);
}

// Through the Scorer: the clean dance beats it floating 0.3 m for 1 s and with
// the arm through the torso for 1 s; the artifacts also show in the metrics.
TEST_F(ScoreTest, CleanDanceBeatsFloatingAndArmThroughTorso) {
  Scorer s = scorer();
  const Motion clean = testing::squat_dance(skeleton());
  const auto a = s.score(clean);
  const auto f = s.score(testing::floating(clean, 60, 30, 0.3));
  const auto t = s.score(testing::arm_through_torso(clean, 60, 30));
  ASSERT_TRUE(a && f && t);
  EXPECT_GT(a->r_imit, f->r_imit);
  EXPECT_GT(a->r_imit, t->r_imit);
  EXPECT_GT(a->r_policy, f->r_policy);
  EXPECT_GT(*f->metric("mean_residual_force"), *a->metric("mean_residual_force"));
  EXPECT_GT(*t->metric("penetration_rate"), *a->metric("penetration_rate"));
  EXPECT_GT(a->r_anti, 0.0);  // a dance moves
  // The arm's parts are flagged in the frames where it is inside the torso.
  EXPECT_NE(t->penetrating_parts[75] &
                (1u << motion::kLeftElbow | 1u << motion::kLeftWrist | 1u << motion::kLeftHand),
            0u);
}

// The Scorer's numbers are the pure functions' numbers.
TEST_F(ScoreTest, AgreesWithTheImitatorAndTheRewardFunctions) {
  Scorer s = scorer();
  const Motion clean = testing::squat_dance(skeleton(), 90);
  const auto score = s.score(clean);
  ASSERT_TRUE(score.has_value());
  const TrackingImitator imitator(humanoid_);
  const auto im = imitator.imitate(clean);
  ASSERT_TRUE(im.has_value());
  EXPECT_EQ(score->imitated.local_rotation, im->imitated.local_rotation);
  EXPECT_DOUBLE_EQ(score->r_imit, imitation_reward(clean, im->imitated, skeleton())->total);
  EXPECT_DOUBLE_EQ(score->r_policy, policy_reward(clean, *im, skeleton())->total);
  EXPECT_DOUBLE_EQ(score->r_anti, anti_freezing_reward(clean)->total);
  EXPECT_DOUBLE_EQ(*score->metric("penetration_rate"),
                   metrics::penetration(clean, skeleton())->rate);
  EXPECT_DOUBLE_EQ(*score->metric("mean_residual_force"), im->mean_residual_force_bw());
  EXPECT_DOUBLE_EQ(*score->metric("self_contact_force"), im->mean_self_contact_force_bw());
  // A second call in the same Scorer (reused mjData) gives the same numbers.
  const auto again = s.score(clean);
  EXPECT_EQ(again->r_imit, score->r_imit);
}

// BAS appears only with beats, and only when one falls inside the clip.
TEST_F(ScoreTest, BeatAlignmentOnlyWithBeatsInTheClip) {
  Scorer s = scorer();
  const Motion clean = testing::squat_dance(skeleton());
  const std::vector<double> beats = {0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0};
  const auto with = s.score(clean, beats);
  ASSERT_TRUE(with.has_value());
  ASSERT_NE(with->metric("bas"), nullptr);
  EXPECT_GE(*with->metric("bas"), 0.0);
  EXPECT_LE(*with->metric("bas"), 1.0);
  const std::vector<double> late = {60.0, 61.0};
  const auto outside = s.score(clean, late);
  ASSERT_TRUE(outside.has_value());
  EXPECT_EQ(outside->metric("bas"), nullptr);
  const std::vector<double> nan = {std::numeric_limits<double>::quiet_NaN()};
  EXPECT_FALSE(s.score(clean, nan).has_value());
}

// Bad input is a clear error.
TEST_F(ScoreTest, BadMotionsAreClearErrors) {
  Scorer s = scorer();
  Motion m = testing::standing(30, skeleton());
  m.local_rotation(10, 7) = std::numeric_limits<double>::quiet_NaN();
  auto r = s.score(m);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("non-finite"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("frame 10"), std::string::npos) << r.error().message;

  Motion wrong = testing::standing(30, skeleton());
  wrong.local_rotation.conservativeResize(30, 66);  // 22 joints
  r = s.score(wrong);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("expected 72"), std::string::npos) << r.error().message;

  r = s.score(Motion{});
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("empty"), std::string::npos) << r.error().message;

  r = s.score(testing::standing(2, skeleton()));
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("at least 3"), std::string::npos) << r.error().message;
}

// An unstable simulation is a failed imitation with finite rewards.
TEST_F(ScoreTest, UnstableSimulationIsAFailedScoreWithFiniteRewards) {
  ScoreConfig config;
  config.humanoid.timestep_s = 1.0 / 60.0;
  config.humanoid.armature = 0;
  for (auto& g : config.humanoid.gains) g = {g.kp * 200, 0.0};
  for (auto& t : config.humanoid.torque_limit_nm) t *= 1e4;
  Scorer s(config);
  ASSERT_TRUE(s.ok());
  const auto score = s.score(testing::squat_dance(skeleton(), 60));
  ASSERT_TRUE(score.has_value()) << score.error().message;
  EXPECT_TRUE(score->failed);
  EXPECT_EQ(score->failure, "unstable");
  expect_all_finite(*score);
}

// The Scorer that builds its own humanoid reports a bad configuration as an error.
TEST_F(ScoreTest, BadConfigurationIsAnError) {
  ScoreConfig config;
  config.humanoid.timestep_s = -1;
  Scorer s(config);
  EXPECT_FALSE(s.ok());
  const auto r = s.score(testing::standing(10, skeleton()));
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("timestep"), std::string::npos) << r.error().message;
}

// The physics volumes as a penetration body: one part per joint, none penetrating in the
// T-pose, an arm through the torso penetrating; both volume sets agree on those.
TEST_F(ScoreTest, PhysicsVolumesCountPenetrationLikeTheMetricVolumes) {
  const auto body = body_model_from_geoms(part_geoms(skeleton()));
  ASSERT_EQ(body.parts.size(), 24u);
  for (int j = 0; j < motion::kNumJoints; ++j) EXPECT_EQ(body.parts[j].joint, j);
  const Motion t_pose = testing::standing(5, skeleton());
  const Motion arm = testing::arm_through_torso(testing::squat_dance(skeleton()), 60, 30);
  const auto rest = metrics::penetration(motion::forward_kinematics(t_pose, skeleton()), body);
  const auto through = metrics::penetration(motion::forward_kinematics(arm, skeleton()), body);
  ASSERT_TRUE(rest && through);
  EXPECT_EQ(rest->rate, 0.0);
  EXPECT_GT(through->faces_per_frame[75], 0);
  ScoreConfig config;
  config.penetration_volumes = PenetrationVolumes::kPhysics;
  config.imitated_metrics = true;
  Scorer s = scorer(config);
  const auto score = s.score(arm);
  ASSERT_TRUE(score.has_value());
  EXPECT_DOUBLE_EQ(*score->metric("penetration_rate"), through->rate);
  // The humanoid's arm is stopped by the torso: the imitation penetrates far less.
  ASSERT_NE(score->metric("imitated_penetration_rate"), nullptr);
  EXPECT_LT(*score->metric("imitated_penetration_rate"), 0.5 * through->rate);
  ASSERT_NE(score->metric("imitated_pfc"), nullptr);
}

}  // namespace
}  // namespace dancerl::physics
