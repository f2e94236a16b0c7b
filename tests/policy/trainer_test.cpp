// The learner's step: one iteration changes what it should and is deterministic; the serial
// trainer resumed from a saved state continues bit for bit.

#include "core/policy/trainer.hpp"

#include <gtest/gtest.h>

#include <atomic>

#include "core/policy/serial_trainer.hpp"
#include "tests/policy/policy_test_util.hpp"

namespace dancerl::policy {
namespace {

struct TrainerTest : ::testing::Test {
  ReferenceSet references = testing::small_references();
  Matrix<float> real = *reference_transitions(references);
  RolloutConfig rollout{.steps = 48, .max_episode_steps = 16};
  TrainerConfig trainer = [] {
    TrainerConfig c;
    c.ppo.minibatch_size = 32;
    c.ppo.epochs = 2;
    c.disc_minibatch = 16;
    c.disc_steps = 2;
    return c;
  }();

  std::vector<Rollout> rollouts(const control::TrainingState& s) {
    const auto prepared = *prepare_references(*testing::env_humanoid(), references);
    return *collect_rollouts(s, testing::env_humanoid(), testing::env_config(), prepared, rollout,
                             2, 2);
  }
};

TEST_F(TrainerTest, ReferenceTransitionsPairConsecutiveFrames) {
  EXPECT_EQ(real.rows(), (40 - 1) + (60 - 1));
  EXPECT_EQ(real.cols(), 2 * physics::kAmpFeatureSize);
  EXPECT_EQ(real.row(0).tail(physics::kAmpFeatureSize), real.row(1).head(physics::kAmpFeatureSize));
}

TEST_F(TrainerTest, OneIterationStepsEveryNetworkAndTheNormalizers) {
  control::TrainingState s = testing::tiny_state(real);
  const control::TrainingState before = s;
  const auto batch = rollouts(s);
  auto stats = train_iteration(trainer, s, batch, real);
  ASSERT_TRUE(stats) << stats.error().message;
  EXPECT_EQ(stats->iteration, 0);
  EXPECT_EQ(s.iteration, 1);
  EXPECT_EQ(stats->steps, 96);
  EXPECT_NE(s.policy.params, before.policy.params);
  EXPECT_NE(s.value.params, before.value.params);
  EXPECT_NE(s.discriminator.params, before.discriminator.params);
  EXPECT_EQ(s.policy.adam.step, 2 * 3);  // 2 epochs x ceil(96 / 32) minibatches
  EXPECT_EQ(s.discriminator.adam.step, 2);
  EXPECT_NEAR(s.obs_normalizer.count(), before.obs_normalizer.count() + 96, 1e-6);
  ASSERT_TRUE(stats->disc.has_value());
  // r = w_G r_G + w_S r_S with 0.5 / 0.5.
  EXPECT_NEAR(stats->mean_reward, 0.5 * stats->mean_goal_reward + 0.5 * stats->mean_style_reward,
              1e-6);
  EXPECT_GT(stats->mean_goal_reward, 0.0);
  EXPECT_GE(stats->mean_style_reward, 0.0);
  EXPECT_LE(stats->mean_style_reward, 1.0);
  // Per rollout (the archive's rows): 2 rollouts of 48 steps each, whose means average to
  // the iteration's, each with r = 0.5 r_G + 0.5 r_S of its own steps.
  ASSERT_EQ(stats->rollout_style_reward.size(), 2u);
  ASSERT_EQ(stats->rollout_reward.size(), 2u);
  EXPECT_NEAR(0.5 * (stats->rollout_style_reward[0] + stats->rollout_style_reward[1]),
              stats->mean_style_reward, 1e-9);
  EXPECT_NEAR(0.5 * (stats->rollout_reward[0] + stats->rollout_reward[1]), stats->mean_reward,
              1e-6);
  for (size_t k = 0; k < 2; ++k) {
    double goal = 0;
    for (const float g : batch[k].rewards) goal += g;
    goal /= 48;
    EXPECT_NEAR(stats->rollout_reward[k], 0.5 * goal + 0.5 * stats->rollout_style_reward[k], 1e-6);
  }
  EXPECT_NE(stats->rollout_style_reward[0], stats->rollout_style_reward[1]);
}

TEST_F(TrainerTest, WithoutDiscriminatorTheRewardIsTheGoal) {
  NetworkConfig networks = testing::tiny_networks();
  networks.disc_hidden.clear();
  auto env = physics::TrackingEnv::create(testing::env_humanoid(), testing::env_config());
  auto s = initial_state(networks, env->observation_size(), env->action_size(),
                         env->amp_feature_size(), env->observation_layout(), real, 3);
  ASSERT_TRUE(s);
  EXPECT_FALSE(s->discriminator_config.has_value());
  const auto batch = rollouts(*s);
  auto stats = train_iteration(trainer, *s, batch, real);
  ASSERT_TRUE(stats) << stats.error().message;
  EXPECT_FALSE(stats->disc.has_value());
  EXPECT_DOUBLE_EQ(stats->mean_reward, stats->mean_goal_reward);
  EXPECT_EQ(stats->rollout_style_reward, (std::vector<double>{0.0, 0.0}));
}

TEST_F(TrainerTest, RefusesRolloutsThatDoNotFit) {
  control::TrainingState s = testing::tiny_state(real);
  auto batch = rollouts(s);
  batch[1].rewards.pop_back();
  auto stats = train_iteration(trainer, s, batch, real);
  ASSERT_FALSE(stats);
  EXPECT_EQ(s.iteration, 0);  // nothing changed
  EXPECT_FALSE(train_iteration(trainer, s, {}, real));
}

TEST_F(TrainerTest, ResumedTrainingContinuesBitForBit) {
  SerialTrainerOptions options;
  options.rollouts_per_iteration = 2;
  options.rollout = rollout;
  options.trainer = trainer;
  const std::atomic<bool> stop{false};
  control::TrainingState straight = testing::tiny_state(real);
  options.iterations = 3;
  ASSERT_TRUE(train_serial(options, straight, testing::env_config(), references, real, stop, {}));
  EXPECT_EQ(straight.iteration, 3);

  control::TrainingState first = testing::tiny_state(real);
  options.iterations = 1;
  ASSERT_TRUE(train_serial(options, first, testing::env_config(), references, real, stop, {}));
  auto restored =
      control::training_state_from_bytes(control::training_state_to_bytes(first), "state");
  ASSERT_TRUE(restored);
  options.iterations = 3;
  ASSERT_TRUE(train_serial(options, *restored, testing::env_config(), references, real, stop, {}));
  EXPECT_EQ(control::training_state_to_bytes(*restored),
            control::training_state_to_bytes(straight));
}

TEST_F(TrainerTest, RolloutSeedsDifferByTaskAndIteration) {
  EXPECT_NE(rollout_seed(1, 0, 0), rollout_seed(1, 0, 1));
  EXPECT_NE(rollout_seed(1, 0, 0), rollout_seed(1, 1, 0));
  EXPECT_NE(rollout_seed(1, 0, 0), rollout_seed(2, 0, 0));
  EXPECT_EQ(rollout_seed(4, 9, 3), rollout_seed(4, 9, 3));
}

}  // namespace
}  // namespace dancerl::policy

namespace dancerl::policy {
namespace {

TEST_F(TrainerTest, ANewRunStartsFromAPolicyFile) {
  control::TrainingState trained = testing::tiny_state(real);
  const auto batch = rollouts(trained);
  ASSERT_TRUE(train_iteration(trainer, trained, batch, real));
  const control::PolicyModel model = trained.policy_model();
  control::TrainingState fresh = testing::tiny_state(real, 8);
  ASSERT_TRUE(start_from_model(fresh, model, "p.model"));
  EXPECT_EQ(fresh.policy.params, trained.policy.params);
  EXPECT_EQ(fresh.obs_normalizer.mean(), trained.obs_normalizer.mean());
  EXPECT_FALSE(fresh.obs_normalizer.frozen());
  EXPECT_EQ(fresh.iteration, 0);
  EXPECT_NE(fresh.value.params, trained.value.params);

  control::PolicyModel other = model;
  other.observation_layout += " x";
  auto refused = start_from_model(fresh, other, "p.model");
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("p.model"), std::string::npos);
}

// The same layout at another physics rate or residual force bound: the observation and action
// are the same, so a policy trained at 120 Hz starts a 240 Hz run; a resumed run keeps the rate
// and the bound it was made with.
TEST_F(TrainerTest, APolicyOfOtherDynamicsStartsARunAndAResumeKeepsTheRunsDynamics) {
  const control::TrainingState trained = testing::tiny_state(real);
  control::PolicyModel model = trained.policy_model();
  const std::string at120 = model.observation_layout;
  const size_t rate = at120.find("physics_hz=120 ");
  ASSERT_NE(rate, std::string::npos) << at120;
  std::string at240 = at120;
  at240.replace(rate, 15, "physics_hz=240 ");

  control::TrainingState fresh = testing::tiny_state(real, 8);
  fresh.observation_layout = at240;
  ASSERT_TRUE(start_from_model(fresh, model, "p.model"));
  EXPECT_EQ(fresh.policy.params, trained.policy.params);
  EXPECT_EQ(fresh.observation_layout, at240);  // the run's own rate

  physics::TrackingEnvConfig env;  // 120 Hz by default
  ASSERT_TRUE(take_state_dynamics(fresh, 0, 0, env, "policy.state"));
  EXPECT_EQ(env.physics_hz, 240);
  ASSERT_TRUE(take_state_dynamics(fresh, 240, 0, env, "policy.state"));
  auto other = take_state_dynamics(fresh, 120, 0, env, "runs/p/policy.state");
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find("runs/p/policy.state"), std::string::npos);
  EXPECT_NE(other.error().message.find("240 Hz"), std::string::npos) << other.error().message;

  // A run made with a smaller residual force bound keeps it on resume, and refuses another.
  const size_t force = at240.find("force_bw=0.2 ");
  ASSERT_NE(force, std::string::npos) << at240;
  fresh.observation_layout = std::string(at240).replace(force, 13, "force_bw=0.1 ");
  ASSERT_TRUE(start_from_model(fresh, model, "p.model"));  // a 120 Hz, 0.2 policy starts it
  physics::TrackingEnvConfig resumed;
  ASSERT_TRUE(take_state_dynamics(fresh, 0, 0, resumed, "policy.state"));
  EXPECT_EQ(resumed.residual_force_max_bw, 0.1);
  EXPECT_EQ(resumed.physics_hz, 240);
  ASSERT_TRUE(take_state_dynamics(fresh, 0, 0.1, resumed, "policy.state"));
  auto bound = take_state_dynamics(fresh, 0, 0.2, resumed, "runs/p/policy.state");
  ASSERT_FALSE(bound);
  EXPECT_NE(bound.error().message.find("0.1 x body weight, not 0.2"), std::string::npos)
      << bound.error().message;
  // A bound of more digits than the layout keeps is the one the run recorded.
  fresh.observation_layout = std::string(at240).replace(force, 13, "force_bw=0.123457 ");
  ASSERT_TRUE(take_state_dynamics(fresh, 0, 0.1234567, resumed, "policy.state"));
  EXPECT_EQ(resumed.residual_force_max_bw, 0.123457);
  fresh.observation_layout = at240;

  model.observation_layout = at240 + " x";  // more than the rate differs: refused
  EXPECT_FALSE(start_from_model(fresh, model, "p.model"));
}

}  // namespace
}  // namespace dancerl::policy
