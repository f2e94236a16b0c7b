// Rollouts: shapes and flags, the same seed giving the same rollout bit for bit, and the
// checks a learner runs on what an actor sent.

#include "core/policy/rollout.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/policy/policy_test_util.hpp"

namespace dancerl::policy {
namespace {

struct RolloutTest : ::testing::Test {
  ReferenceSet references = testing::small_references();
  Matrix<float> real = *reference_transitions(references);
  control::TrainingState state = testing::tiny_state(real);
  ActingPolicy policy{state.policy_model()};
  physics::TrackingEnv env = *physics::TrackingEnv::create(testing::env_humanoid(), testing::env_config());
  PreparedReferences prepared = *prepare_references(*testing::env_humanoid(), references);
  RolloutConfig config{.steps = 64, .max_episode_steps = 20};
};

TEST_F(RolloutTest, ShapesFlagsAndEpisodes) {
  auto r = collect_rollout(env, policy, prepared, config, 11);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->steps(), 64);
  EXPECT_EQ(r->observations.cols(), env.observation_size());
  EXPECT_EQ(r->features.cols(), 2 * physics::kAmpFeatureSize);
  ASSERT_TRUE(r->validate(env.observation_size(), env.action_size(), physics::kAmpFeatureSize));
  // Episodes of at most 20 steps: at least 4 of them in 64 steps, each ended by one flag.
  int ends = 0, truncated = 0, run = 0;
  for (uint8_t f : r->flags) {
    ++run;
    EXPECT_LE(run, 20);
    if (f) {
      ++ends;
      run = 0;
    }
    if (f & kTruncated) ++truncated;
  }
  EXPECT_EQ(ends, r->episodes);
  EXPECT_GE(r->episodes, 4);
  EXPECT_EQ(r->final_observations.rows(), truncated);
  EXPECT_NE(r->flags.back(), 0);
  // A step's second feature half is the next step's first half within an episode.
  for (Index t = 0; t + 1 < r->steps(); ++t) {
    if (r->flags[t] != 0) continue;
    EXPECT_EQ(r->features.row(t).tail(physics::kAmpFeatureSize),
              r->features.row(t + 1).head(physics::kAmpFeatureSize))
        << "step " << t;
  }
  // r_G of eq. 5 + eq. 1's residual term lies in [0, 1.1].
  for (float x : r->rewards) {
    EXPECT_GE(x, 0.f);
    EXPECT_LE(x, 1.1f);
  }
}

TEST_F(RolloutTest, SameSeedSameRolloutOtherSeedOther) {
  auto a = collect_rollout(env, policy, prepared, config, 5);
  physics::TrackingEnv other = *physics::TrackingEnv::create(testing::env_humanoid(), testing::env_config());
  auto b = collect_rollout(other, policy, prepared, config, 5);
  auto c = collect_rollout(env, policy, prepared, config, 6);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->observations, b->observations);
  EXPECT_EQ(a->actions, b->actions);
  EXPECT_EQ(a->log_probs, b->log_probs);
  EXPECT_EQ(a->rewards, b->rewards);
  EXPECT_EQ(a->flags, b->flags);
  EXPECT_NE(a->actions, c->actions);
}

TEST_F(RolloutTest, LogProbabilityIsThePolicysOfTheAction) {
  auto r = collect_rollout(env, policy, prepared, config, 3);
  ASSERT_TRUE(r);
  const Matrix<float> obs = policy.model.obs_normalizer.normalize(Matrix<float>(r->observations.topRows(4)));
  const Matrix<float> actions = r->actions.topRows(4);
  typename control::GaussianPolicy<float>::Workspace ws;
  const auto lp = policy.network.log_prob(std::span<const float>(policy.model.params), obs, actions, ws);
  for (Index i = 0; i < 4; ++i) EXPECT_NEAR(lp(i), r->log_probs[i], 1e-3 * std::abs(lp(i)) + 1e-3);
}

TEST_F(RolloutTest, ValidateRefusesWhatIsWrong) {
  auto r = collect_rollout(env, policy, prepared, config, 2);
  ASSERT_TRUE(r);
  const Index o = env.observation_size(), a = env.action_size(), f = physics::kAmpFeatureSize;
  {
    Rollout bad = *r;
    bad.observations(3, 5) = std::nanf("");
    auto v = bad.validate(o, a, f);
    ASSERT_FALSE(v);
    EXPECT_NE(v.error().message.find("not finite"), std::string::npos);
  }
  {
    Rollout bad = *r;
    bad.actions.conservativeResize(bad.actions.rows() - 1, Eigen::NoChange);
    EXPECT_FALSE(bad.validate(o, a, f));
  }
  {
    Rollout bad = *r;
    bad.flags.back() = 0;
    EXPECT_FALSE(bad.validate(o, a, f));
  }
  {
    Rollout bad = *r;
    bad.flags[0] = kTerminal | kTruncated;
    EXPECT_FALSE(bad.validate(o, a, f));
  }
  EXPECT_FALSE(r->validate(o + 1, a, f));
  EXPECT_TRUE(r->validate(o, a, f));
}

// The mean of one observation as matrix-vector products (what rollouts and the scorer act
// with) is the network's forward on that one row, up to the order of the float sums; without
// an Mlp's tensors it is the forward itself.
TEST_F(RolloutTest, TheOneRowMeanIsTheNetworksMean) {
  control::PolicyModel model = state.policy_model();
  control::Rng rng{3, 0};
  for (float& p : model.params) p = static_cast<float>(0.2 * (rng.next_uniform() - 0.5));
  const ActingPolicy acting(model);
  ASSERT_NE(acting.single, nullptr);
  control::GaussianPolicy<float>::Workspace ws;
  Matrix<float> x(1, model.config.observations);
  for (int trial = 0; trial < 4; ++trial) {
    for (Index j = 0; j < x.cols(); ++j) x(0, j) = static_cast<float>(rng.next_normal());
    const Matrix<float> one = acting.mean_of_one(x, ws);
    const Matrix<float> rows = acting.network.mean(acting.model.params, x, ws);
    ASSERT_EQ(one.rows(), 1);
    ASSERT_EQ(one.cols(), model.config.actions);
    const float scale = std::max(1.0f, rows.cwiseAbs().maxCoeff());
    EXPECT_LE((one - rows).cwiseAbs().maxCoeff(), 1e-5f * scale) << "trial " << trial;
  }
  EXPECT_EQ(SingleRowMean::make(model.config, nn::ParamLayout{}), nullptr);
  ActingPolicy forward_only(model);
  forward_only.single.reset();
  EXPECT_EQ(forward_only.mean_of_one(x, ws), acting.network.mean(acting.model.params, x, ws));
}

TEST_F(RolloutTest, PolicyOfOtherSizesIsRefused) {
  control::PolicyModel model = state.policy_model();
  model.config.observations += 1;
  model.config.hidden = {4};
  model.params = control::GaussianPolicy<float>(model.config).initial_params(1);
  model.obs_normalizer = control::RunningNormalizer(model.config.observations);
  ActingPolicy wrong(model);
  auto r = collect_rollout(env, wrong, prepared, config, 1);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("do not fit"), std::string::npos);
}

}  // namespace
}  // namespace dancerl::policy
