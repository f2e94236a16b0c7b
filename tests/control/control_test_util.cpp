#include "tests/control/control_test_util.hpp"

namespace dancerl::control::testing {

using nn::testing::random_matrix;
using nn::testing::random_params;

Problem make_problem(MlpActivation activation, uint64_t seed) {
  Problem p;
  p.activation = activation;
  p.hidden = {9, 7};
  p.rows = 24;
  p.features = 6;
  p.policy_config = PolicyConfig{.observations = 5,
                                 .actions = 3,
                                 .hidden = p.hidden,
                                 .activation = activation,
                                 .log_std_init = -0.5};
  p.value_config = MlpConfig{.in = 5, .out = 1, .hidden = p.hidden, .activation = activation};
  p.disc_config =
      MlpConfig{.in = p.features, .out = 1, .hidden = p.hidden, .activation = activation};
  p.ppo.entropy_coefficient = 0.01;
  p.ppo.value_coefficient = 2.0;
  const GaussianPolicy<double> policy(p.policy_config);
  const ValueFunction<double> value(p.value_config);
  const Discriminator<double> disc(p.disc_config);
  p.policy_params = random_params(policy.layout(), seed, 0.5);
  p.value_params = random_params(value.layout(), seed + 1, 0.5);
  p.disc_params = random_params(disc.layout(), seed + 2, 0.5);
  p.obs = random_matrix(p.rows, 5, seed + 3);
  p.actions = random_matrix(p.rows, 3, seed + 4);
  p.real = random_matrix(10, p.features, seed + 5);
  p.fake = random_matrix(14, p.features, seed + 6, 1.5);
  p.weights = random_matrix(p.rows, 1, seed + 7);
  p.advantages = random_matrix(p.rows, 1, seed + 8, 2.0);
  p.returns = random_matrix(p.rows, 1, seed + 9);
  // Old log-probabilities within exp(+-0.5) of the current ones and old values within
  // +-0.45 of the current ones: part of the ratios and of the values move beyond the clips.
  typename GaussianPolicy<double>::Workspace ws;
  p.old_log_prob = policy.log_prob(p.policy_params, p.obs, p.actions, ws) +
                   Vd(random_matrix(p.rows, 1, seed + 10, 0.3));
  typename ValueFunction<double>::Workspace vws;
  p.old_values =
      Vd(value.forward(p.value_params, p.obs, vws)) + Vd(random_matrix(p.rows, 1, seed + 11, 0.3));
  return p;
}

template <class T>
Evaluation<T> evaluate(const Problem& p, const Buffer<double>& policy_params,
                       const Buffer<double>& value_params, const Buffer<double>& disc_params) {
  using M = Matrix<T>;
  using V = Vector<T>;
  const GaussianPolicy<T> policy(p.policy_config);
  const ValueFunction<T> value(p.value_config);
  const Discriminator<T> disc(p.disc_config);
  const Buffer<T> pp(policy_params.begin(), policy_params.end());
  const Buffer<T> vp(value_params.begin(), value_params.end());
  const Buffer<T> dp(disc_params.begin(), disc_params.end());
  const M obs = p.obs.cast<T>(), actions = p.actions.cast<T>();
  Evaluation<T> e;
  e.logp_grads = policy.layout().template zeros<T>();
  e.ppo_grads = policy.layout().template zeros<T>();
  e.value_grads = value.layout().template zeros<T>();
  e.disc_grads = disc.layout().template zeros<T>();

  typename GaussianPolicy<T>::Workspace ws;
  const V logp = policy.log_prob(pp, obs, actions, ws);
  const V weights = p.weights.cast<T>();
  e.scalars.push_back(static_cast<double>(logp.dot(weights)));
  policy.backward(pp, actions, weights, T(0), ws, e.logp_grads);

  V advantages = p.advantages.cast<T>();
  normalize_advantages(advantages);
  const PolicyLoss pl = ppo_policy_loss<T>(p.ppo, policy, pp, obs, actions,
                                           p.old_log_prob.cast<T>(), advantages, e.ppo_grads, ws);
  e.scalars.push_back(pl.loss);
  e.scalars.push_back(pl.entropy);

  typename ValueFunction<T>::Workspace vws;
  e.scalars.push_back(ppo_value_loss<T>(p.ppo, value, vp, obs, p.old_values.cast<T>(),
                                        p.returns.cast<T>(), e.value_grads, vws));

  const M real = p.real.cast<T>(), fake = p.fake.cast<T>();
  const DiscStats ds = discriminator_loss<T>(p.disc, disc, dp, real, fake, e.disc_grads);
  e.scalars.push_back(ds.loss);
  e.scalars.push_back(ds.least_squares);
  e.scalars.push_back(ds.gradient_penalty);
  return e;
}

template Evaluation<float> evaluate<float>(const Problem&, const Buffer<double>&,
                                           const Buffer<double>&, const Buffer<double>&);
template Evaluation<double> evaluate<double>(const Problem&, const Buffer<double>&,
                                             const Buffer<double>&, const Buffer<double>&);

}  // namespace dancerl::control::testing
