// PPO's clipped surrogate and clipped value loss against hand computation, and the update's
// determinism, early stop and batch validation.

#include "core/control/ppo.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "tests/nn/gradient_check.hpp"

namespace dancerl::control {
namespace {

using nn::testing::random_matrix;

// A policy whose MLP is all zeros (mean 0 everywhere) with log_std 0, so log pi(a) =
// -a^2/2 - log(2 pi)/2 by hand.
TEST(Ppo, ClippedSurrogateAgainstHandComputation) {
  const GaussianPolicy<double> policy(
      PolicyConfig{.observations = 2, .actions = 1, .hidden = {4}, .log_std_init = 0.0});
  const nn::Buffer<double> params = policy.layout().zeros<double>();
  const Matrix<double> obs = random_matrix(4, 2, 1);
  Matrix<double> actions(4, 1);
  actions << 0.3, -0.4, 0.5, 1.0;
  const double ratios[4] = {1.5, 0.5, 1.1, 0.7};
  Vector<double> old_log_prob(4), advantages(4);
  advantages << 1.0, 1.0, -1.0, -1.0;
  for (Index i = 0; i < 4; ++i)
    old_log_prob[i] = -0.5 * actions(i, 0) * actions(i, 0) - 0.5 * std::log(2 * std::numbers::pi) -
                      std::log(ratios[i]);
  nn::Buffer<double> grads = policy.layout().zeros<double>();
  typename GaussianPolicy<double>::Workspace ws;
  PpoConfig config;
  config.entropy_coefficient = 0.01;
  const PolicyLoss loss = ppo_policy_loss<double>(config, policy, params, obs, actions,
                                                  old_log_prob, advantages, grads, ws);
  // min(r A, clip(r) A) = min(1.5, 1.2), min(0.5, 0.8), min(-1.1, -1.1), min(-0.7, -0.8)
  //                     = 1.2, 0.5, -1.1, -0.8:  L = -(-0.2) / 4 = 0.05
  EXPECT_NEAR(loss.loss, 0.05, 1e-12);
  EXPECT_DOUBLE_EQ(loss.clip_fraction, 0.75);  // 1.5, 0.5 and 0.7 are beyond 1 +- 0.2
  double kl = 0;
  for (const double r : ratios) kl += (r - 1) - std::log(r);
  EXPECT_NEAR(loss.approx_kl, kl / 4, 1e-12);
  EXPECT_NEAR(loss.entropy, 0.5 + 0.5 * std::log(2 * std::numbers::pi), 1e-12);
  // Only samples 1 and 2 carry a gradient: dL/dlogp = -A r / 4 = -0.125 and +0.275.
  // d/dlog_std = sum dL/dlogp (a^2 - 1) = -0.125 (0.16 - 1) + 0.275 (0.25 - 1) = -0.10125,
  // minus the entropy coefficient 0.01 (dH/dlog_std = 1); d/dmu = a: 0.05 + 0.1375.
  const auto log_std = policy.layout().find("log_std");
  const auto bias = policy.layout().find("mu.2.bias");
  ASSERT_TRUE(log_std && bias);
  EXPECT_NEAR(grads[static_cast<size_t>(log_std->offset)], -0.10125 - 0.01, 1e-12);
  EXPECT_NEAR(grads[static_cast<size_t>(bias->offset)], 0.1875, 1e-12);
}

TEST(Ppo, ClippedValueLossAgainstHandComputation) {
  const ValueFunction<double> value(MlpConfig{.in = 2, .hidden = {4}});
  const nn::Buffer<double> params = value.layout().zeros<double>();  // V = 0
  const Matrix<double> obs = random_matrix(3, 2, 2);
  Vector<double> old_values(3), returns(3);
  old_values << 0.5, -0.1, 0.5;
  returns << 1.0, 0.3, -1.0;
  nn::Buffer<double> grads = value.layout().zeros<double>();
  typename ValueFunction<double>::Workspace ws;
  const double loss =
      ppo_value_loss<double>(PpoConfig{}, value, params, obs, old_values, returns, grads, ws);
  // V_c = 0.3, 0, 0.3; max((V-R)^2, (V_c-R)^2) = max(1, 0.49), max(0.09, 0.09), max(1, 1.69)
  // L_V = 0.5 (1 + 0.09 + 1.69) / 3; dL/dV = (V - R) / 3 for the first two (the third is
  // clipped, its gradient 0): (-1 - 0.3) / 3.
  EXPECT_NEAR(loss, 0.5 * 2.78 / 3, 1e-12);
  const auto bias = value.layout().find("value.2.bias");
  ASSERT_TRUE(bias);
  EXPECT_NEAR(grads[static_cast<size_t>(bias->offset)], -1.3 / 3, 1e-12);
}

struct SmallPpo {
  GaussianPolicy<float> policy{PolicyConfig{
      .observations = 4, .actions = 2, .hidden = {16, 16}, .activation = MlpActivation::tanh}};
  ValueFunction<float> value{MlpConfig{.in = 4, .hidden = {16, 16}}};
  PpoBatch<float> batch;
  SmallPpo() {
    const Index n = 100;
    batch.obs = random_matrix(n, 4, 3).cast<float>();
    typename GaussianPolicy<float>::Workspace ws;
    const nn::Buffer<float> params = policy.initial_params(1);
    Rng rng{7, 0};
    batch.actions = policy.sample(params, batch.obs, rng, ws);
    batch.old_log_prob = policy.log_prob(params, batch.obs, batch.actions, ws);
    batch.old_values = Vector<float>::Zero(n);
    batch.advantages = random_matrix(n, 1, 4).cast<float>();
    batch.returns = random_matrix(n, 1, 5).cast<float>();
  }
};

TEST(Ppo, UpdateIsDeterministicForASeed) {
  const SmallPpo s;
  ASSERT_TRUE(s.batch.validate(s.policy.config()));
  PpoConfig config;
  config.epochs = 3;
  config.minibatch_size = 32;  // 32, 32, 32, 4 per epoch
  config.policy_adam.learning_rate = 1e-3;
  auto run = [&](uint64_t seed) {
    nn::Buffer<float> pp = s.policy.initial_params(1), vp = s.value.initial_params(2);
    auto pa = nn::AdamState<float>::zeros(s.policy.layout().size());
    auto va = nn::AdamState<float>::zeros(s.value.layout().size());
    const PpoStats stats = ppo_update(config, s.policy, s.value, std::span<float>(pp),
                                      std::span<float>(vp), pa, va, s.batch, seed);
    EXPECT_EQ(stats.minibatches, 12);
    EXPECT_EQ(pa.step, 12);
    EXPECT_GT(stats.approx_kl, 0.0);
    EXPECT_GT(stats.grad_norm, 0.0);
    EXPECT_TRUE(std::isfinite(stats.value_loss));
    return std::pair{pp, vp};
  };
  const auto a = run(11), b = run(11), c = run(12);
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  EXPECT_NE(a.first, c.first);  // another shuffle
}

TEST(Ppo, TwoThreadsAgreeWithOneAndRepeatBitForBit) {
  const SmallPpo s;
  PpoConfig config;
  config.epochs = 2;
  config.minibatch_size = 50;
  config.policy_adam.learning_rate = 1e-3;
  config.entropy_coefficient = 0.01;
  nn::ThreadPool pool(2);
  auto run = [&](nn::ThreadPool* p) {
    nn::Buffer<float> pp = s.policy.initial_params(1), vp = s.value.initial_params(2);
    auto pa = nn::AdamState<float>::zeros(s.policy.layout().size());
    auto va = nn::AdamState<float>::zeros(s.value.layout().size());
    const PpoStats stats = ppo_update(config, s.policy, s.value, std::span<float>(pp),
                                      std::span<float>(vp), pa, va, s.batch, 5, p);
    return std::tuple{pp, vp, stats.policy_loss, stats.value_loss};
  };
  const auto serial = run(nullptr), a = run(&pool), b = run(&pool);
  EXPECT_EQ(std::get<0>(a), std::get<0>(b));
  EXPECT_EQ(std::get<1>(a), std::get<1>(b));
  // Another summation order only: the parameters agree to float rounding.
  double worst = 0;
  for (size_t i = 0; i < std::get<0>(a).size(); ++i)
    worst = std::max(worst, double(std::abs(std::get<0>(a)[i] - std::get<0>(serial)[i])));
  EXPECT_LT(worst, 1e-5);
  EXPECT_NEAR(std::get<2>(a), std::get<2>(serial), 1e-6);
  EXPECT_NEAR(std::get<3>(a), std::get<3>(serial), 1e-6);
}

TEST(Ppo, KlEarlyStopAndBatchValidation) {
  SmallPpo s;
  PpoConfig config;
  config.minibatch_size = 25;
  config.policy_adam.learning_rate = 1e-2;
  config.target_kl = 1e-9;  // the first minibatch is on-policy (KL 0), the second is not
  nn::Buffer<float> pp = s.policy.initial_params(1), vp = s.value.initial_params(2);
  auto pa = nn::AdamState<float>::zeros(s.policy.layout().size());
  auto va = nn::AdamState<float>::zeros(s.value.layout().size());
  const PpoStats stats = ppo_update(config, s.policy, s.value, std::span<float>(pp),
                                    std::span<float>(vp), pa, va, s.batch, 3);
  EXPECT_TRUE(stats.early_stopped);
  EXPECT_EQ(stats.minibatches, 1);

  s.batch.returns[7] = std::nanf("");
  EXPECT_FALSE(s.batch.validate(s.policy.config()));
  s.batch.returns[7] = 0;
  s.batch.actions.conservativeResize(Eigen::NoChange, 3);
  const Status wrong = s.batch.validate(s.policy.config());
  ASSERT_FALSE(wrong);
  EXPECT_NE(wrong.error().message.find("actions"), std::string::npos);
}

}  // namespace
}  // namespace dancerl::control
