// Every analytic gradient of core/control against central differences in double (step 1e-5,
// sup-norm relative error <= 1e-6, as tests/nn): the policy's log-probability, PPO's clipped
// surrogate with the entropy bonus, the clipped value loss, the discriminator's loss with its
// gradient penalty, and the discriminator's input gradient itself.

#include <gtest/gtest.h>

#include "tests/control/control_test_util.hpp"

namespace dancerl::control {
namespace {

using nn::testing::gradients_match;
using nn::testing::numeric_gradient;
using testing::Evaluation;
using testing::Problem;

constexpr double kTolerance = 1e-6;

std::span<const double> span_of(const nn::Buffer<double>& b) {
  return {b.data(), b.size()};
}

class GradientTest : public ::testing::TestWithParam<MlpActivation> {};

TEST_P(GradientTest, EveryLossAgainstCentralDifferences) {
  Problem p = testing::make_problem(GetParam(), 7);
  const Evaluation<double> e = testing::evaluate<double>(p);
  auto at = [&] { return testing::evaluate<double>(p).scalars; };
  const double c_h = p.ppo.entropy_coefficient, c_v = p.ppo.value_coefficient;
  EXPECT_TRUE(gradients_match(span_of(e.logp_grads),
                              numeric_gradient(p.policy_params, [&] { return at()[0]; }),
                              kTolerance))
      << "log-prob";
  EXPECT_TRUE(gradients_match(span_of(e.ppo_grads),
                              numeric_gradient(p.policy_params,
                                               [&] {
                                                 const auto s = at();
                                                 return s[1] - c_h * s[2];
                                               }),
                              kTolerance))
      << "PPO surrogate";
  EXPECT_TRUE(gradients_match(span_of(e.value_grads),
                              numeric_gradient(p.value_params, [&] { return c_v * at()[3]; }),
                              kTolerance))
      << "value loss";
  EXPECT_TRUE(gradients_match(span_of(e.disc_grads),
                              numeric_gradient(p.disc_params, [&] { return at()[4]; }), kTolerance))
      << "discriminator loss with gradient penalty";
  // The penalty is a real part of the loss here (not vanishing next to least squares).
  EXPECT_GT(e.scalars[6], 0.05 * e.scalars[5]);
}

TEST_P(GradientTest, DiscriminatorInputGradient) {
  const Problem p = testing::make_problem(GetParam(), 9);
  const Discriminator<double> disc(p.disc_config);
  Matrix<double> x = p.real;
  typename Discriminator<double>::Workspace ws;
  disc.forward(p.disc_params, x, ws);
  const Matrix<double> g = disc.mlp().input_gradient(p.disc_params, ws);
  // d(sum_i D_i)/dx, row i holds dD_i/dx_i.
  const std::vector<double> numeric = numeric_gradient(nn::testing::span_of(x), [&] {
    typename Discriminator<double>::Workspace w;
    return disc.forward(p.disc_params, x, w).sum();
  });
  EXPECT_TRUE(gradients_match(nn::testing::span_of(g), numeric, kTolerance));
}

TEST_P(GradientTest, DiscriminatorOnTwoThreadsEqualsOne) {
  const Problem p = testing::make_problem(GetParam(), 11);
  const Discriminator<double> disc(p.disc_config);
  nn::Buffer<double> serial = disc.layout().zeros<double>(), split = serial;
  nn::ThreadPool pool(2);
  const DiscStats a =
      discriminator_loss<double>(p.disc, disc, p.disc_params, p.real, p.fake, serial);
  const DiscStats b =
      discriminator_loss<double>(p.disc, disc, p.disc_params, p.real, p.fake, split, &pool);
  EXPECT_LT(nn::testing::relative_error(span_of(split), span_of(serial)), 1e-14);
  EXPECT_NEAR(a.loss, b.loss, 1e-14);
  EXPECT_NEAR(a.gradient_penalty, b.gradient_penalty, 1e-14);
  EXPECT_EQ(a.accuracy, b.accuracy);
  EXPECT_NEAR(a.real_mean, b.real_mean, 1e-14);
  EXPECT_NEAR(a.fake_mean, b.fake_mean, 1e-14);
}

INSTANTIATE_TEST_SUITE_P(Activations, GradientTest,
                         ::testing::Values(MlpActivation::relu, MlpActivation::elu,
                                           MlpActivation::tanh),
                         [](const auto& info) { return std::string(activation_name(info.param)); });

TEST(Policy, FixedLogStdGetsNoGradientAndSamplesAreSeeded) {
  PolicyConfig config{
      .observations = 3, .actions = 2, .hidden = {8}, .log_std_init = -2.9, .learn_log_std = false};
  const GaussianPolicy<double> policy(config);
  const nn::Buffer<double> params = policy.initial_params(5);
  const auto log_std = *policy.layout().find("log_std");
  EXPECT_EQ(params[static_cast<size_t>(log_std.offset)], -2.9);
  const Matrix<double> obs = nn::testing::random_matrix(50, 3, 1);
  typename GaussianPolicy<double>::Workspace ws;
  Rng a{42, 0}, b{42, 0}, c{43, 0};
  const Matrix<double> sa = policy.sample(params, obs, a, ws);
  EXPECT_EQ(sa, policy.sample(params, obs, b, ws));
  EXPECT_NE(sa, policy.sample(params, obs, c, ws));
  EXPECT_EQ(a.counter, 100u);
  // The noise has the policy's sigma: exp(-2.9) = 0.055.
  const Matrix<double> noise = sa - policy.mean(params, obs, ws);
  const double sd = std::sqrt(noise.squaredNorm() / static_cast<double>(noise.size()));
  EXPECT_NEAR(sd, std::exp(-2.9), 0.012);
  nn::Buffer<double> grads = policy.layout().zeros<double>();
  const Vector<double> logp = policy.log_prob(params, obs, sa, ws);
  policy.backward(params, sa, Vector<double>::Ones(50), 1.0, ws, grads);
  EXPECT_EQ(grads[static_cast<size_t>(log_std.offset)], 0.0);
  EXPECT_NE(grads[0], 0.0);
}

TEST(Amp, StyleAndCombinedRewards) {
  // r_S = max(0, 1 - 0.25 (D - 1)^2); r = 0.5 r_G + 0.5 r_S.
  EXPECT_EQ(style_reward(1.0), 1.0);
  EXPECT_NEAR(style_reward(0.0), 0.75, 1e-15);
  EXPECT_NEAR(style_reward(2.5), 0.4375, 1e-15);
  EXPECT_EQ(style_reward(-1.5), 0.0);
  EXPECT_NEAR(combined_reward(0.8, 0.4), 0.6, 1e-15);
}

}  // namespace
}  // namespace dancerl::control
