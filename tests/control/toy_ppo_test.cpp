// PPO end to end on a toy problem: a point on a line moves by 0.2 clip(a, -1, 1) per step
// towards a target, reward -|x - target| per step, 16-step episodes cut by the time limit
// (bootstrapped). The observation (x, target) goes through the running normalizer, the
// rollouts through GAE and PPO. A few thousand episodes must improve the mean action's
// return clearly, and the whole run must be deterministic.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/control/gae.hpp"
#include "core/control/normalizer.hpp"
#include "core/control/ppo.hpp"

namespace dancerl::control {
namespace {

constexpr Index kEnvs = 32;
constexpr Index kSteps = 16;

struct Toy {
  GaussianPolicy<float> policy{PolicyConfig{.observations = 2,
                                            .actions = 1,
                                            .hidden = {32, 32},
                                            .activation = MlpActivation::tanh,
                                            .output_init_scale = 0.1,
                                            .log_std_init = -0.5}};
  ValueFunction<float> value{
      MlpConfig{.in = 2, .hidden = {32, 32}, .activation = MlpActivation::tanh}};
};

float step_position(float x, float action) {
  return x + 0.2f * std::clamp(action, -1.0f, 1.0f);
}

Matrix<float> observe(const std::vector<float>& x, const std::vector<float>& target) {
  Matrix<float> obs(static_cast<Index>(x.size()), 2);
  for (size_t i = 0; i < x.size(); ++i) obs.row(static_cast<Index>(i)) << x[i], target[i];
  return obs;
}

void reset(std::vector<float>& x, std::vector<float>& target, Rng& rng) {
  for (size_t i = 0; i < x.size(); ++i) {
    x[i] = static_cast<float>(2 * rng.next_uniform() - 1);
    target[i] = static_cast<float>(2 * rng.next_uniform() - 1);
  }
}

// The mean action's return over 64 fixed episodes.
double evaluate(const Toy& toy, const nn::Buffer<float>& params, const RunningNormalizer& norm) {
  Rng rng{1234, 0};
  std::vector<float> x(64), target(64);
  reset(x, target, rng);
  typename GaussianPolicy<float>::Workspace ws;
  double total = 0;
  for (Index t = 0; t < kSteps; ++t) {
    const Matrix<float> obs = norm.normalize(observe(x, target));
    const Matrix<float>& mu = toy.policy.mean(params, obs, ws);
    for (size_t i = 0; i < x.size(); ++i) {
      x[i] = step_position(x[i], mu(static_cast<Index>(i), 0));
      total -= std::abs(x[i] - target[i]);
    }
  }
  return total / 64.0;
}

struct Training {
  double before = 0, after = 0;
  nn::Buffer<float> params;
};

Training train(int iterations) {
  const Toy toy;
  nn::Buffer<float> pp = toy.policy.initial_params(3), vp = toy.value.initial_params(4);
  auto pa = nn::AdamState<float>::zeros(toy.policy.layout().size());
  auto va = nn::AdamState<float>::zeros(toy.value.layout().size());
  RunningNormalizer norm(2);
  PpoConfig config;
  config.epochs = 4;
  config.minibatch_size = 128;
  config.policy_adam.learning_rate = 3e-3;
  config.value_adam.learning_rate = 3e-3;
  Rng rng{2026, 0};
  Training run;
  run.before = evaluate(toy, pp, norm);
  typename GaussianPolicy<float>::Workspace ws;
  typename ValueFunction<float>::Workspace vws;
  for (int it = 0; it < iterations; ++it) {
    // Env-major buffer: row e*16 + t, one whole episode per env, cut at its last step.
    const Index n = kEnvs * kSteps;
    PpoBatch<float> batch{Matrix<float>(n, 2), Matrix<float>(n, 1), Vector<float>(n),
                          Vector<float>(n),    Vector<float>(n),    Vector<float>(n)};
    std::vector<float> rewards(n), bootstrap(n, 0.0f);
    std::vector<uint8_t> terminal(n, 0), truncated(n, 0);
    std::vector<float> x(kEnvs), target(kEnvs);
    reset(x, target, rng);
    Matrix<float> raw(n, 2);
    for (Index t = 0; t <= kSteps; ++t) {
      const Matrix<float> now = observe(x, target);
      const Matrix<float> obs = norm.normalize(now);
      const Matrix<float>& v = toy.value.forward(vp, obs, vws);
      if (t == kSteps) {  // the values of the states the episodes were cut before
        for (Index e = 0; e < kEnvs; ++e) bootstrap[e * kSteps + kSteps - 1] = v(e, 0);
        break;
      }
      const Matrix<float> actions = toy.policy.sample(pp, obs, rng, ws);
      const Vector<float> logp = toy.policy.log_prob(pp, obs, actions, ws);
      for (Index e = 0; e < kEnvs; ++e) {
        const Index row = e * kSteps + t;
        raw.row(row) = now.row(e);
        batch.obs.row(row) = obs.row(e);
        batch.actions(row, 0) = actions(e, 0);
        batch.old_log_prob[row] = logp[e];
        batch.old_values[row] = v(e, 0);
        x[e] = step_position(x[e], actions(e, 0));
        rewards[row] = -std::abs(x[e] - target[e]);
        truncated[row] = t + 1 == kSteps ? 1 : 0;
      }
    }
    const GaeResult g =
        gae<float>(GaeConfig{}, rewards,
                   std::span<const float>(batch.old_values.data(), static_cast<size_t>(n)),
                   terminal, truncated, bootstrap);
    for (Index i = 0; i < n; ++i) {
      batch.advantages[i] = static_cast<float>(g.advantages[i]);
      batch.returns[i] = static_cast<float>(g.returns[i]);
    }
    EXPECT_TRUE(batch.validate(toy.policy.config()));
    ppo_update(config, toy.policy, toy.value, std::span<float>(pp), std::span<float>(vp), pa, va,
               batch, rng.next_bits());
    norm.update(raw);
  }
  run.after = evaluate(toy, pp, norm);
  run.params = pp;
  return run;
}

TEST(ToyPpo, ReachingATargetImprovesClearlyAndDeterministically) {
  const Training a = train(40);
  std::printf("toy PPO: mean return %.3f -> %.3f over 40 iterations of %ld steps\n", a.before,
              a.after, static_cast<long>(kEnvs * kSteps));
  // Standing still scores about -16 E|x - target| = -10.7; moving at full speed towards the
  // target scores about -3.
  EXPECT_LT(a.before, -6.0);
  EXPECT_GT(a.after, 0.5 * a.before);
  const Training b = train(40);
  EXPECT_EQ(a.params, b.params);
  EXPECT_EQ(a.after, b.after);
}

}  // namespace
}  // namespace dancerl::control
