#pragma once
// A small problem for the gradient tests of core/control: a policy, a value function and a
// discriminator of one activation, random parameters and data (ratios that straddle the
// clip range, values that move beyond the value clip), and every loss of the library with
// its parameter gradient evaluated in scalar T. torch_reference_test.cpp compares it with
// PyTorch, gradient_test.cpp with central differences.

#include <string>
#include <vector>

#include "core/control/discriminator.hpp"
#include "core/control/policy.hpp"
#include "core/control/ppo.hpp"
#include "tests/nn/gradient_check.hpp"

namespace dancerl::control::testing {

using nn::Buffer;
using nn::testing::Md;
using Vd = Vector<double>;

struct Problem {
  MlpActivation activation = MlpActivation::relu;
  std::vector<Index> hidden;
  Index rows = 0, features = 0;
  PolicyConfig policy_config;
  MlpConfig value_config, disc_config;
  PpoConfig ppo;
  DiscriminatorConfig disc;
  Md obs, actions, real, fake;                                // (rows x O), (rows x A), (n x F)
  Vd weights, old_log_prob, advantages, old_values, returns;  // (rows), advantages raw
  Buffer<double> policy_params, value_params, disc_params;
};

Problem make_problem(MlpActivation activation, uint64_t seed);

template <class T>
struct Evaluation {
  // sum w logp, L_pi, H, L_V, L_D, least squares, penalty (the order of torch_reference.py)
  std::vector<double> scalars;
  Buffer<T> logp_grads, ppo_grads, value_grads, disc_grads;
};

// Every loss and gradient at the given parameters (cast to T), the advantages normalized as
// one minibatch.
template <class T>
Evaluation<T> evaluate(const Problem& p, const Buffer<double>& policy_params,
                       const Buffer<double>& value_params, const Buffer<double>& disc_params);

template <class T>
Evaluation<T> evaluate(const Problem& p) {
  return evaluate<T>(p, p.policy_params, p.value_params, p.disc_params);
}

}  // namespace dancerl::control::testing
