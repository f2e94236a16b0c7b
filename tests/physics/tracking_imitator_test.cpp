#include "core/physics/tracking_imitator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <ctime>
#include <limits>
#include <thread>

#include "core/physics/humanoid.hpp"
#include "core/physics/rewards.hpp"
#include "tests/physics/test_motions.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;

class Imitate : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto h = make_humanoid(make_skeleton(1.70));
    ASSERT_TRUE(h.has_value()) << h.error().message;
    humanoid_ = *h;
  }
  static void TearDownTestSuite() { humanoid_.reset(); }

  static Imitation run(const Motion& reference, const ImitatorConfig& config = {}) {
    const TrackingImitator imitator(humanoid_, config);
    auto result = imitator.imitate(reference);
    EXPECT_TRUE(result.has_value()) << result.error().message;
    return *result;
  }
  static double r_imit(const Motion& reference, const Imitation& imitation) {
    return imitation_reward(reference, imitation.imitated, humanoid_->skeleton())->total;
  }
  static double r_policy(const Motion& reference, const Imitation& imitation) {
    return policy_reward(reference, imitation, humanoid_->skeleton())->total;
  }
  const Skeleton& skeleton() const { return humanoid_->skeleton(); }

  static std::shared_ptr<const Humanoid> humanoid_;
};
std::shared_ptr<const Humanoid> Imitate::humanoid_;

double max_of(const std::vector<double>& v) {
  return *std::max_element(v.begin(), v.end());
}

TEST_F(Imitate, StandingStillIsTrackedAlmostExactly) {
  const Motion reference = testing::standing(150, skeleton());
  const Imitation im = run(reference);
  EXPECT_FALSE(im.failed);
  EXPECT_EQ(im.failure, Failure::kNone);
  EXPECT_EQ(im.imitated.frames(), 150);
  EXPECT_DOUBLE_EQ(im.imitated.fps, 30.0);
  EXPECT_LT(max_of(im.body_distance_m), 0.005);
  EXPECT_LT(im.max_residual_force_bw(), 0.05);
  const double r = r_imit(reference, im);
  RecordProperty("r_imit_standing", std::to_string(r));
  EXPECT_GT(r, 0.99);                    // maximum 1
  EXPECT_EQ(im.physics_steps, 149 * 8);  // 240 Hz over 30 fps
}

TEST_F(Imitate, StartsFromTheReferencesFirstPoseAndVelocity) {
  const Motion reference = testing::squat_dance(skeleton());
  const Imitation im = run(reference);
  EXPECT_LT((im.imitated.root_position.row(0) - reference.root_position.row(0)).norm(), 1e-12);
  for (int j = 0; j < kNumJoints; ++j)
    EXPECT_LT((axis_angle_to_matrix(im.imitated.rotation(0, j)) -
               axis_angle_to_matrix(reference.rotation(0, j)))
                  .norm(),
              1e-9)
        << kJointNames[j];
  EXPECT_LT(im.body_distance_m[0], 1e-9);
  // Moving with the reference from the start: one frame later still within millimetres.
  EXPECT_LT(im.body_distance_m[1], 0.005);
}

TEST_F(Imitate, PlausibleDanceIsTrackedWithASmallResidual) {
  const Motion reference = testing::squat_dance(skeleton());
  const Imitation im = run(reference);
  EXPECT_FALSE(im.failed);
  EXPECT_LT(max_of(im.body_distance_m), 0.05);
  EXPECT_LT(im.mean_residual_force_bw(), 0.1);
  EXPECT_GT(r_imit(reference, im), 0.97);
}

// HumanoidConfig::damping_as_armature (the controller then applies -kd qdot itself): standing
// still and the squat dance are tracked as closely as with MuJoCo's joint damping.
TEST_F(Imitate, DampingAsArmatureTracksAsClosely) {
  HumanoidConfig config;
  config.damping_as_armature = true;
  auto h = make_humanoid(make_skeleton(1.70), config);
  ASSERT_TRUE(h.has_value()) << h.error().message;
  const TrackingImitator imitator(*h, ImitatorConfig{});
  const Motion standing = testing::standing(150, skeleton());
  const auto still = imitator.imitate(standing);
  ASSERT_TRUE(still.has_value()) << still.error().message;
  EXPECT_FALSE(still->failed);
  EXPECT_LT(max_of(still->body_distance_m), 0.005);
  EXPECT_LT(still->max_residual_force_bw(), 0.05);
  EXPECT_GT(r_imit(standing, *still), 0.99);
  const Motion dance = testing::squat_dance(skeleton());
  const auto danced = imitator.imitate(dance);
  ASSERT_TRUE(danced.has_value()) << danced.error().message;
  EXPECT_FALSE(danced->failed);
  EXPECT_LT(max_of(danced->body_distance_m), 0.05);
  EXPECT_LT(danced->mean_residual_force_bw(), 0.1);
  EXPECT_GT(r_imit(dance, *danced), 0.97);
  RecordProperty("armature_standing_mm", std::to_string(1e3 * max_of(still->body_distance_m)));
  RecordProperty("armature_squat_r_imit", std::to_string(r_imit(dance, *danced)));
  // Without the net torque limit the controller applies -kd qdot outside the motor's budget.
  ImitatorConfig gross;
  gross.limit_net_torque = false;
  const auto held = TrackingImitator(*h, gross).imitate(standing);
  ASSERT_TRUE(held.has_value()) << held.error().message;
  EXPECT_FALSE(held->failed);
  EXPECT_LT(max_of(held->body_distance_m), 0.005);
  const auto plain = TrackingImitator(humanoid_, gross).imitate(standing);
  ASSERT_TRUE(plain.has_value()) << plain.error().message;
  EXPECT_NEAR(max_of(held->body_distance_m), max_of(plain->body_distance_m), 0.002);
}

// Floating: 0.3 m above the floor for 1 s. The body stays on the floor (the
// residual cannot lift it), is left behind upright, and the rewards drop: a little for eq. 5
// (its position term alone), a lot for eq. 1 (residual at its bound, failed frames at 0).
TEST_F(Imitate, FloatingReferenceIsLeftBehindAndScoresLower) {
  const Motion clean = testing::squat_dance(skeleton());
  const Motion floating = testing::floating(clean, 60, 30, 0.3);
  const Imitation a = run(clean), b = run(floating);
  EXPECT_TRUE(b.failed);
  EXPECT_EQ(b.failure, Failure::kLeftBehind);
  EXPECT_GE(b.first_failed_frame, 60);
  EXPECT_LE(b.first_failed_frame, 70);
  // The pelvis never rises more than a few cm while the reference is up.
  EXPECT_LT(b.imitated.root_position.col(2).maxCoeff(),
            clean.root_position.col(2).maxCoeff() + 0.05);
  EXPECT_GT(b.max_residual_force_bw(), 0.19);
  EXPECT_LE(b.max_residual_force_bw(), 0.2 + 1e-9);
  const double clean_imit = r_imit(clean, a), float_imit = r_imit(floating, b);
  const double clean_policy = r_policy(clean, a), float_policy = r_policy(floating, b);
  RecordProperty("r_imit_clean", std::to_string(clean_imit));
  RecordProperty("r_imit_floating", std::to_string(float_imit));
  RecordProperty("r_policy_clean", std::to_string(clean_policy));
  RecordProperty("r_policy_floating", std::to_string(float_policy));
  EXPECT_LT(float_imit, clean_imit - 0.02);
  EXPECT_LT(float_policy, clean_policy - 0.3);
}

// Arm through the torso for 1 s: contacts and limits stop the arm, so the
// rotation terms drop.
TEST_F(Imitate, ArmThroughTorsoIsStoppedAndScoresLower) {
  const Motion clean = testing::squat_dance(skeleton());
  const Motion through = testing::arm_through_torso(clean, 60, 30);
  const Imitation a = run(clean), b = run(through);
  const auto ra = imitation_reward(clean, a.imitated, skeleton());
  const auto rb = imitation_reward(through, b.imitated, skeleton());
  RecordProperty("r_imit_arm_through_torso", std::to_string(rb->total));
  EXPECT_LT(rb->total, ra->total - 0.1);
  EXPECT_LT(rb->terms[kLocalRotation], ra->terms[kLocalRotation] - 0.05);
  // Mid-artifact, the simulated shoulder is far from the reference's.
  const Quat want = axis_angle_to_quat(through.rotation(75, kLeftShoulder));
  const Quat got = axis_angle_to_quat(b.imitated.rotation(75, kLeftShoulder));
  EXPECT_GT(want.angularDistance(got), 0.5);
}

// The self-contact force is what the body does to stop the arm: during the artifact
// (frames 60-90) the torso pushes the arm back far harder than the clean dance's parts
// ever push each other; standing still, nothing touches.
TEST_F(Imitate, ArmThroughTorsoIsPushedBackBySelfContact) {
  const Motion clean = testing::squat_dance(skeleton());
  const Imitation a = run(clean), b = run(testing::arm_through_torso(clean, 60, 30));
  ASSERT_EQ(b.self_contact_force_bw.size(), static_cast<size_t>(clean.frames()));
  double clean_max = 0, artifact_mean = 0;
  for (const double f : a.self_contact_force_bw) {
    EXPECT_GE(f, 0.0);
    clean_max = std::max(clean_max, f);
  }
  for (int k = 60; k < 90; ++k) artifact_mean += b.self_contact_force_bw[k] / 30.0;
  RecordProperty("self_contact_force_arm_through_torso", std::to_string(artifact_mean));
  EXPECT_GT(artifact_mean, 0.05);  // x body weight
  EXPECT_GT(artifact_mean, 3 * clean_max + 0.01);
  EXPECT_GT(b.mean_self_contact_force_bw(), 2 * a.mean_self_contact_force_bw());
  const Imitation still = run(testing::standing(30, skeleton()));
  EXPECT_EQ(still.mean_self_contact_force_bw(), 0.0);
}

TEST_F(Imitate, LeaningOnNothingFalls) {
  const Motion reference = testing::leaning(skeleton(), 150, 30, 0.6);
  const Imitation im = run(reference);
  EXPECT_TRUE(im.failed);
  EXPECT_EQ(im.failure, Failure::kFell) << failure_name(im.failure);
  EXPECT_GT(im.first_failed_frame, 30);
}

TEST_F(Imitate, StopAtFailureHoldsTheLastPose) {
  const Motion clean = testing::squat_dance(skeleton());
  const Motion floating = testing::floating(clean, 60, 30, 0.3);
  ImitatorConfig config;
  config.stop_at_failure = true;
  const Imitation im = run(floating, config);
  ASSERT_TRUE(im.failed);
  const int k = im.first_failed_frame;
  for (int f = k + 1; f < im.imitated.frames(); ++f) {
    EXPECT_EQ(im.imitated.root_position.row(f), im.imitated.root_position.row(k));
    EXPECT_EQ(im.imitated.local_rotation.row(f), im.imitated.local_rotation.row(k));
  }
  EXPECT_LT(im.physics_steps, (k + 1) * 8);
}

TEST_F(Imitate, BadInputIsAClearError) {
  const TrackingImitator imitator(humanoid_);
  Motion nan = testing::standing(10, skeleton());
  nan.local_rotation(4, 7) = std::numeric_limits<double>::quiet_NaN();
  auto r = imitator.imitate(nan);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("frame 4"), std::string::npos) << r.error().message;

  Motion wrong = testing::standing(10, skeleton());
  wrong.local_rotation.conservativeResize(10, 69);
  r = imitator.imitate(wrong);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("72"), std::string::npos) << r.error().message;

  r = imitator.imitate(testing::standing(0, skeleton()));
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("empty"), std::string::npos);

  Motion zero_fps = testing::standing(10, skeleton());
  zero_fps.fps = 0;
  EXPECT_FALSE(imitator.imitate(zero_fps).has_value());
}

// A stiff controller at a coarse step goes unstable: reported as a failure, never as NaN.
TEST_F(Imitate, UnstableSimulationIsAFailedImitation) {
  HumanoidConfig config;
  config.timestep_s = 1.0 / 60.0;
  config.armature = 0;  // the gimbal-lock regularization would hide the blow-up
  for (auto& g : config.gains) g = {g.kp * 200, 0.0};
  for (auto& t : config.torque_limit_nm) t *= 1e4;
  auto h = make_humanoid(make_skeleton(1.70), config);
  ASSERT_TRUE(h.has_value());
  const TrackingImitator imitator(*h);
  const Motion reference = testing::squat_dance(make_skeleton(1.70), 60);
  const auto im = imitator.imitate(reference);
  ASSERT_TRUE(im.has_value());
  EXPECT_TRUE(im->failed);
  EXPECT_EQ(im->failure, Failure::kUnstable) << failure_name(im->failure);
  EXPECT_TRUE(im->imitated.root_position.allFinite());
  EXPECT_TRUE(im->imitated.local_rotation.allFinite());
  EXPECT_TRUE(im->residual_wrench.allFinite());
  const auto r = policy_reward(reference, *im, make_skeleton(1.70));
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(std::isfinite(r->total));
}

// One const imitator used from two threads at once gives exactly the serial results.
TEST_F(Imitate, ConcurrentCallsMatchSerialOnes) {
  const TrackingImitator imitator(humanoid_);
  const Motion clean = testing::squat_dance(skeleton());
  const Motion floating = testing::floating(clean, 60, 30, 0.3);
  const Imitation serial_a = *imitator.imitate(clean), serial_b = *imitator.imitate(floating);
  Imitation parallel_a, parallel_b;
  std::thread t1([&] { parallel_a = *imitator.imitate(clean); });
  std::thread t2([&] { parallel_b = *imitator.imitate(floating); });
  t1.join();
  t2.join();
  EXPECT_EQ(parallel_a.imitated.local_rotation, serial_a.imitated.local_rotation);
  EXPECT_EQ(parallel_b.imitated.root_position, serial_b.imitated.root_position);
  EXPECT_EQ(parallel_b.residual_wrench, serial_b.residual_wrench);
  // And with explicit per-thread workspaces.
  ImitationWorkspace w;
  EXPECT_EQ(imitator.imitate(clean, w)->imitated.local_rotation, serial_a.imitated.local_rotation);
}

// Speed: simulated seconds per CPU second of this thread, for a 5 s reference at 240 Hz.
TEST_F(Imitate, Speed) {
  const TrackingImitator imitator(humanoid_);
  const Motion reference = testing::squat_dance(skeleton());
  ImitationWorkspace workspace;
  (void)imitator.imitate(reference, workspace);  // warm up: the mjData is made once
  timespec start, end;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &start);
  const int runs = 3;
  long steps = 0;
  for (int i = 0; i < runs; ++i) steps += imitator.imitate(reference, workspace)->physics_steps;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &end);
  const double cpu_s = (end.tv_sec - start.tv_sec) + 1e-9 * (end.tv_nsec - start.tv_nsec);
  const double per_clip_ms = 1e3 * cpu_s / runs;
  const double speed = runs * reference.duration_s() / cpu_s;
  RecordProperty("ms_per_5s_clip", std::to_string(per_clip_ms));
  RecordProperty("sim_s_per_cpu_s", std::to_string(speed));
  RecordProperty("us_per_step", std::to_string(1e6 * cpu_s / steps));
  std::printf(
      "imitation of a 5 s clip at 240 Hz: %.1f ms CPU, %.1f simulated s per CPU s, "
      "%.1f us per physics step\n",
      per_clip_ms, speed, 1e6 * cpu_s / steps);
  EXPECT_GT(speed, 3.0);  // loose: the machine is shared; measured 30-35 under load
}

}  // namespace
}  // namespace dancerl::physics
