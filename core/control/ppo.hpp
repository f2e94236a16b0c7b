#pragma once
// Proximal policy optimization with the clipped surrogate (Schulman et al. 2017, eq. 7),
// clipped value loss and advantage normalization as rl_games and CleanRL do them:
//   r_i = exp(log pi(a_i | s_i) - log pi_old(a_i | s_i))
//   L_pi = -mean_i min(r_i A_i, clip(r_i, 1 - eps, 1 + eps) A_i)
//   V_c  = V_old + clip(V - V_old, -eps_v, eps_v)
//   L_V  = 1/2 mean_i max((V_i - R_i)^2, (V_c,i - R_i)^2)      (plain (V - R)^2 if eps_v <= 0)
//   loss = L_pi - c_H H + c_V L_V
// Actor and critic are separate networks, so the policy's parameters get the gradient of
// L_pi - c_H H and the value's of c_V L_V; each gradient is clipped to max_grad_norm by its
// own global norm (torch's clip_grad_norm_) and stepped by its own Adam.
// Statistics: approx_kl = mean((r - 1) - log r) (Schulman's k3 estimator, as CleanRL),
// clip_fraction = mean(|r - 1| > eps).

#include <cstdint>
#include <span>

#include "core/control/policy.hpp"
#include "core/nn/optimizer.hpp"
#include "core/nn/thread_pool.hpp"

namespace dancerl::control {

enum class AdvantageNormalization { none, minibatch, batch };

struct PpoConfig {
  double clip = 0.2;
  double value_clip = 0.2;  // <= 0: the value loss is not clipped
  double value_coefficient = 1.0;
  double entropy_coefficient = 0.0;
  int epochs = 5;
  Index minibatch_size = 2048;  // the last minibatch of an epoch holds the remainder
  nn::AdamConfig policy_adam{.learning_rate = 5e-5};
  nn::AdamConfig value_adam{.learning_rate = 5e-5};
  double max_grad_norm = 1.0;  // <= 0: no clipping
  // (A - mean) / (std + 1e-8), std unbiased (torch's .std()), per minibatch or whole batch.
  AdvantageNormalization advantage_normalization = AdvantageNormalization::minibatch;
  // > 0: the update stops before stepping on a minibatch whose approx_kl exceeds it.
  double target_kl = 0.0;
};

// One batch of on-policy samples (N rows). obs are already normalized.
template <class T>
struct PpoBatch {
  Matrix<T> obs;           // (N x O)
  Matrix<T> actions;       // (N x A)
  Vector<T> old_log_prob;  // (N)
  Vector<T> old_values;    // (N)
  Vector<T> advantages;    // (N), from gae()
  Vector<T> returns;       // (N), from gae()

  Index size() const { return obs.rows(); }
  // Shapes against the networks and every value finite; the message says what is wrong.
  Status validate(const PolicyConfig& policy) const;
};

struct PpoStats {
  double policy_loss = 0;  // mean over the minibatches stepped
  double value_loss = 0;   // L_V without c_V
  double entropy = 0;
  double approx_kl = 0;
  double clip_fraction = 0;
  double grad_norm = 0;  // the policy gradient's norm before clipping
  double value_grad_norm = 0;
  int minibatches = 0;         // steps taken
  bool early_stopped = false;  // by target_kl
};

struct PolicyLoss {
  double loss = 0;  // L_pi
  double entropy = 0;
  double approx_kl = 0;
  double clip_fraction = 0;
};

// (A - mean) / (std + 1e-8) with the unbiased std; unchanged when fewer than 2 values.
template <class T>
void normalize_advantages(Vector<T>& advantages);

// L_pi and H on a minibatch; grads += d(L_pi - c_H H)/dparams. `advantages` as used (already
// normalized when the config normalizes). For a shard of a minibatch, mean_over is the
// minibatch's size (the means of the shards then add up) and entropy_gradient is true in one
// shard only.
template <class T>
PolicyLoss ppo_policy_loss(const PpoConfig& config, const GaussianPolicy<T>& policy,
                           nn::ParamsView<T> params, const Matrix<T>& obs, const Matrix<T>& actions,
                           const Vector<T>& old_log_prob, const Vector<T>& advantages,
                           nn::GradsView<T> grads, typename GaussianPolicy<T>::Workspace& ws,
                           Index mean_over = 0, bool entropy_gradient = true);

// L_V on a minibatch (mean_over as above); grads += d(c_V L_V)/dparams.
template <class T>
double ppo_value_loss(const PpoConfig& config, const ValueFunction<T>& value,
                      nn::ParamsView<T> params, const Matrix<T>& obs, const Vector<T>& old_values,
                      const Vector<T>& returns, nn::GradsView<T> grads,
                      typename ValueFunction<T>::Workspace& ws, Index mean_over = 0);

// config.epochs passes over the batch in minibatches shuffled by `seed` (the same seed, the
// same update, bit for bit); one Adam step per minibatch for each network. With a pool, each
// minibatch's rows are split into the pool's static shards, each worker with its own
// gradient buffer, reduced in worker order: bit-identical for a given thread count.
template <class T>
PpoStats ppo_update(const PpoConfig& config, const GaussianPolicy<T>& policy,
                    const ValueFunction<T>& value, std::span<T> policy_params,
                    std::span<T> value_params, nn::AdamState<T>& policy_adam,
                    nn::AdamState<T>& value_adam, const PpoBatch<T>& batch, uint64_t seed,
                    nn::ThreadPool* pool = nullptr);

}  // namespace dancerl::control
