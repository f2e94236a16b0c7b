// The learned policy behind the Imitator interface: what it returns, the environment read
// from the model's layout, and the files and models it refuses.

#include "core/policy/policy_imitator.hpp"

// Its header names no MuJoCo type, as the tracker's does.
#ifdef mjVERSION_HEADER
#error "policy_imitator.hpp includes mujoco.h"
#endif

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "core/physics/score.hpp"
#include "core/physics/tracking_env.hpp"
#include "tests/policy/policy_test_util.hpp"

namespace dancerl::policy {
namespace {

namespace fs = std::filesystem;

struct PolicyImitatorTest : ::testing::Test {
  ReferenceSet references = testing::small_references();
  Matrix<float> real = *reference_transitions(references);
  control::TrainingState state = testing::tiny_state(real);
  motion::Skeleton skeleton = motion::make_skeleton(1.70);
  fs::path dir = fs::temp_directory_path() / ("policy_imitator_test_" + std::to_string(getpid()));

  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
};

TEST_F(PolicyImitatorTest, ImitatesTheWholeReference) {
  auto imitator =
      PolicyImitator::create(state.policy_model(), skeleton, testing::env_config(), "model");
  ASSERT_TRUE(imitator) << imitator.error().message;
  const motion::Motion& clip = references.clips[1];
  auto imitation = (*imitator)->imitate(clip);
  ASSERT_TRUE(imitation) << imitation.error().message;
  EXPECT_EQ(imitation->imitated.frames(), clip.frames());
  EXPECT_EQ(imitation->residual_wrench.rows(), clip.frames());
  EXPECT_EQ(static_cast<int>(imitation->body_distance_m.size()), clip.frames());
  // The first frame is the reference's own pose (reference-state initialization).
  EXPECT_LT(imitation->body_distance_m[0], 1e-6);
  // Deterministic: the mean action.
  auto again = (*imitator)->imitate(clip);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->imitated.root_position, imitation->imitated.root_position);
}

TEST_F(PolicyImitatorTest, ScorerTakesIt) {
  auto imitator =
      PolicyImitator::create(state.policy_model(), skeleton, testing::env_config(), "model");
  ASSERT_TRUE(imitator);
  physics::ScoreConfig config;
  config.features = false;
  physics::Scorer scorer(config);
  scorer.set_imitator(std::shared_ptr<const physics::Imitator>(std::move(*imitator)));
  EXPECT_TRUE(scorer.external_imitator());
  auto score = scorer.score(references.clips[0]);
  ASSERT_TRUE(score) << score.error().message;
  EXPECT_GT(score->r_imit, 0.0);
  EXPECT_LE(score->r_imit, 1.0);
}

TEST_F(PolicyImitatorTest, LoadsItsEnvironmentFromTheFile) {
  const std::string path = (dir / "p.model").string();
  ASSERT_TRUE(control::save_policy_model(path, state.policy_model()));
  auto imitator = PolicyImitator::load(path, skeleton);  // root_pd from the layout string
  ASSERT_TRUE(imitator) << imitator.error().message;
  EXPECT_TRUE(imitator.value()->imitate(references.clips[0]).has_value());
}

TEST_F(PolicyImitatorTest, RefusesAModelOfAnotherEnvironment) {
  physics::TrackingEnvConfig other = testing::env_config();
  other.future_frames = 1;
  auto imitator = PolicyImitator::create(state.policy_model(), skeleton, other, "p.model");
  ASSERT_FALSE(imitator);
  EXPECT_NE(imitator.error().message.find("p.model"), std::string::npos);
}

TEST_F(PolicyImitatorTest, RefusesTruncatedCorruptAndMissingFiles) {
  const std::string path = (dir / "p.model").string();
  ASSERT_TRUE(control::save_policy_model(path, state.policy_model()));
  const auto size = fs::file_size(path);
  fs::resize_file(path, size / 2);
  auto truncated = PolicyImitator::load(path, skeleton);
  ASSERT_FALSE(truncated);
  EXPECT_EQ(truncated.error().message.rfind(path, 0), 0u) << truncated.error().message;
  ASSERT_TRUE(control::save_policy_model(path, state.policy_model()));
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(size / 3));
    f.put('\x5a');
  }
  auto corrupt = PolicyImitator::load(path, skeleton);
  ASSERT_FALSE(corrupt);
  EXPECT_NE(corrupt.error().message.find(path), std::string::npos);
  EXPECT_FALSE(PolicyImitator::load((dir / "missing.model").string(), skeleton));
}

TEST(EnvConfigFromLayout, RoundTripsAndRefusesOthers) {
  physics::TrackingEnvConfig c;
  c.root_pd = true;
  c.future_frames = 1;
  c.hinge_action_scale_rad = 0.5;
  auto env =
      physics::TrackingEnv::create(*physics::make_env_humanoid(motion::make_skeleton(1.70), c), c);
  ASSERT_TRUE(env);
  auto back = physics::env_config_from_layout(env->observation_layout());
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_TRUE(back->root_pd);
  EXPECT_EQ(back->future_frames, 1);
  EXPECT_DOUBLE_EQ(back->hinge_action_scale_rad, 0.5);
  EXPECT_FALSE(physics::env_config_from_layout("tracking-v2 bodies=24"));
  EXPECT_FALSE(physics::env_config_from_layout(env->observation_layout() + " extra"));
}

TEST(EnvConfigFromLayout, TellsALayoutThatDiffersInItsDynamicsAlone) {
  physics::TrackingEnvConfig c120, c240;
  c240.physics_hz = 240;
  auto layout = [](const physics::TrackingEnvConfig& c) {
    auto env = physics::TrackingEnv::create(
        *physics::make_env_humanoid(motion::make_skeleton(1.70), c), c);
    return env->observation_layout();
  };
  const std::string a = layout(c120), b = layout(c240);
  ASSERT_NE(a, b);
  EXPECT_TRUE(physics::layouts_differ_in_dynamics_only(a, b));
  EXPECT_TRUE(physics::layouts_differ_in_dynamics_only(b, a));
  EXPECT_FALSE(physics::layouts_differ_in_dynamics_only(a, a));  // no difference at all
  c240.root_pd = !c240.root_pd;  // another action: refused
  EXPECT_FALSE(physics::layouts_differ_in_dynamics_only(a, layout(c240)));
  c240.root_pd = c120.root_pd;
  c240.residual_force_max_bw = 0.1;  // the rate and the force bound
  EXPECT_TRUE(physics::layouts_differ_in_dynamics_only(a, layout(c240)));
  physics::TrackingEnvConfig bounded = c120;  // the torque bound alone
  bounded.residual_torque_max_bw_h = 0.1;
  EXPECT_TRUE(physics::layouts_differ_in_dynamics_only(a, layout(bounded)));
  bounded.future_frames += 1;  // another observation: refused
  EXPECT_FALSE(physics::layouts_differ_in_dynamics_only(a, layout(bounded)));
  c240.hinge_action_scale_rad *= 2;  // another action scale: refused
  EXPECT_FALSE(physics::layouts_differ_in_dynamics_only(a, layout(c240)));
  EXPECT_FALSE(physics::layouts_differ_in_dynamics_only(a, "tracking-v2 bodies=24"));
}

// A new run's dynamics are the numbers its layout records, as a resumed run and the actors
// rebuild them.
TEST(EnvConfigFromLayout, ANewRunsConfigIsTheOneItsLayoutRecords) {
  physics::TrackingEnvConfig c;
  c.physics_hz = 123.4567891;
  c.residual_force_max_bw = 0.1234567;
  const physics::TrackingEnvConfig recorded = physics::as_recorded(c);
  EXPECT_EQ(recorded.physics_hz, 123.457);
  EXPECT_EQ(recorded.residual_force_max_bw, 0.123457);
  EXPECT_EQ(recorded.residual_torque_max_bw_h, c.residual_torque_max_bw_h);
  EXPECT_EQ(recorded.root_pd, c.root_pd);
  auto back = physics::env_config_from_layout(physics::observation_layout_of(recorded));
  ASSERT_TRUE(back);
  EXPECT_EQ(back->physics_hz, recorded.physics_hz);
  EXPECT_EQ(back->residual_force_max_bw, recorded.residual_force_max_bw);
}

}  // namespace
}  // namespace dancerl::policy

namespace dancerl::policy {
namespace {

// The shipped policy (models/policy-small.model) fits this build's environment and stands a
// standing reference up: a change to the observation or the action that it no longer fits
// fails here rather than in a user's `score --imitator`.
// A shipped policy file stands a 2 s standing reference within 5 cm of every body; returns
// the loaded imitator for more checks.
std::unique_ptr<PolicyImitator> expect_stands(const std::string& file) {
  const std::string path = std::string(DANCERL_SOURCE_DIR) + "/models/" + file;
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  auto imitator = PolicyImitator::load(path, skeleton);
  if (!imitator) {
    ADD_FAILURE() << imitator.error().message;
    return nullptr;
  }
  auto imitation = (*imitator)->imitate(physics::testing::standing(60, skeleton));
  if (!imitation) {
    ADD_FAILURE() << imitation.error().message;
    return nullptr;
  }
  EXPECT_FALSE(imitation->failed);
  double worst = 0;
  for (double d : imitation->body_distance_m) worst = std::max(worst, d);
  EXPECT_LT(worst, 0.05);
  return std::move(*imitator);
}

TEST(ShippedPolicy, LoadsAndTracksAStandingBody) {
  expect_stands("policy-small.model");
}

// The policy trained on 240 Hz physics scores on its own rate (the layout's) and stands.
TEST(ShippedPolicy, The240HzPolicyScoresOnItsOwnRate) {
  const auto imitator = expect_stands("policy-small-240hz.model");
  ASSERT_TRUE(imitator);
  EXPECT_EQ(imitator->config().physics_hz, 240);
}

// The imitator's one-row mean (matrix-vector products) acts as the network's forward does:
// the same squat danced step by step with GaussianPolicy::mean in a TrackingEnv of the same
// configuration ends in the same place.
TEST(ShippedPolicy, ActsWithTheNetworksMean) {
  const std::string path = std::string(DANCERL_SOURCE_DIR) + "/models/policy-small.model";
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  auto imitator = PolicyImitator::load(path, skeleton);
  ASSERT_TRUE(imitator) << imitator.error().message;
  const motion::Motion clip = physics::testing::squat_dance(skeleton, 60);
  auto imitation = (*imitator)->imitate(clip);
  ASSERT_TRUE(imitation) << imitation.error().message;

  const ActingPolicy acting((*imitator)->model());
  auto env = physics::TrackingEnv::create(
      *physics::make_env_humanoid(skeleton, (*imitator)->config()), (*imitator)->config());
  ASSERT_TRUE(env);
  ASSERT_TRUE(env->reset(clip, 0));
  control::GaussianPolicy<float>::Workspace ws;
  Matrix<float> raw(1, env->observation_size());
  std::vector<double> action(env->action_size());
  double largest_action = 0;
  for (;;) {
    for (Index j = 0; j < raw.cols(); ++j) raw(0, j) = static_cast<float>(env->observation()[j]);
    const Matrix<float>& mean =
        acting.network.mean(acting.model.params, acting.model.obs_normalizer.normalize(raw), ws);
    for (Index j = 0; j < mean.cols(); ++j) {
      action[j] = mean(0, j);
      largest_action = std::max(largest_action, std::abs(action[j]));
    }
    auto step = env->step(action);
    ASSERT_TRUE(step) << step.error().message;
    if (step->truncated) break;
  }
  EXPECT_GT(largest_action, 0.05);  // the policy acts: not the zero action of a fresh model
  const physics::Imitation manual = env->imitation();
  ASSERT_EQ(manual.imitated.frames(), imitation->imitated.frames());
  // Float sums in another order: the two differ in the last bits of an action, not more.
  EXPECT_LT(
      (manual.imitated.root_position - imitation->imitated.root_position).cwiseAbs().maxCoeff(),
      1e-4);
  EXPECT_LT(
      (manual.imitated.local_rotation - imitation->imitated.local_rotation).cwiseAbs().maxCoeff(),
      1e-3);
}

// PolicyActing: the environment changed after the layout check (here the physics rate), and a
// sampled action instead of the mean, repeatable by its seed.
TEST(ShippedPolicy, ActsInAChangedEnvironmentAndSamples) {
  const std::string path = std::string(DANCERL_SOURCE_DIR) + "/models/policy-small.model";
  const motion::Skeleton skeleton = motion::make_skeleton(1.70);
  const motion::Motion clip = physics::testing::squat_dance(skeleton, 30);
  PolicyActing faster;
  faster.adjust = [](physics::TrackingEnvConfig& c) { c.physics_hz = 240; };
  auto at240 = PolicyImitator::load(path, skeleton, {}, faster);
  ASSERT_TRUE(at240) << at240.error().message;
  EXPECT_EQ((*at240)->config().physics_hz, 240);
  auto steps = (*at240)->imitate(clip);
  ASSERT_TRUE(steps);
  EXPECT_EQ(steps->physics_steps, 29 * 8);  // 8 physics steps a 30 fps frame

  PolicyActing sampled;
  sampled.sample = true;
  sampled.seed = 3;
  auto mean = PolicyImitator::load(path, skeleton);
  auto drawn = PolicyImitator::load(path, skeleton, {}, sampled);
  ASSERT_TRUE(mean && drawn);
  auto a = (*mean)->imitate(clip), b = (*drawn)->imitate(clip), c = (*drawn)->imitate(clip);
  ASSERT_TRUE(a && b && c);
  EXPECT_GT((a->imitated.local_rotation - b->imitated.local_rotation).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_EQ(b->imitated.local_rotation, c->imitated.local_rotation);
}

}  // namespace
}  // namespace dancerl::policy
