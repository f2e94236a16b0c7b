#pragma once
// The actor and the critic of PPO (PHC, AMP):
//   GaussianPolicy  pi(a | s) = N(mu(s), diag(sigma^2)), mu = Mlp(s), log sigma a
//                   state-independent parameter vector "log_std" (1 x A), learned or fixed
//                   (PHC fixes it at -2.9);
//   ValueFunction   V(s) = Mlp(s) -> 1.
// Each owns its ParamLayout (its own parameter buffer and Adam state). Names: "mu.0.weight",
// ..., "log_std" and "value.0.weight", ... (a PyTorch module with nn.Sequential members
// `mu` / `value` and an nn.Parameter `log_std`).
//
//   log pi(a | s) = sum_j [ -(a_j - mu_j)^2 / (2 sigma_j^2) - log sigma_j - log(2 pi) / 2 ]
//   H = sum_j [ 1/2 + log(2 pi) / 2 + log sigma_j ]

#include <span>
#include <string>

#include "core/control/mlp.hpp"
#include "core/control/rng.hpp"

namespace dancerl::control {

template <class T>
using Vector = nn::ColVector<T>;

struct PolicyConfig {
  Index observations = 0;
  Index actions = 0;
  std::vector<Index> hidden = {1024, 512};
  MlpActivation activation = MlpActivation::relu;
  double output_init_scale = 1.0;  // the mean layer's initial weights (MlpConfig)
  double log_std_init = -1.0;
  bool learn_log_std = true;  // false: log_std keeps its initial value (no gradient)

  MlpConfig mlp() const;
  Status validate() const;
  bool operator==(const PolicyConfig&) const = default;
};

template <class T>
class GaussianPolicy {
 public:
  using Workspace = typename Mlp<T>::Workspace;

  GaussianPolicy() = default;
  explicit GaussianPolicy(const PolicyConfig& config);

  const nn::ParamLayout& layout() const { return layout_; }
  const PolicyConfig& config() const { return config_; }
  // Fresh parameters: the Mlp as PyTorch initializes it, log_std = log_std_init.
  nn::Buffer<T> initial_params(uint64_t seed) const;

  // (rows x A) the mean action; lives in ws.
  const Matrix<T>& mean(nn::ParamsView<T> params, const Matrix<T>& obs, Workspace& ws) const;
  // a = mu + sigma o eps, eps drawn row by row from rng (rows x A).
  Matrix<T> sample(nn::ParamsView<T> params, const Matrix<T>& obs, Rng& rng, Workspace& ws) const;
  // (rows) log pi(a | s) summed over action dimensions.
  // The same two from a mean already computed (mean(): one forward pass serves an actor's
  // sample and its log-probability).
  Matrix<T> sample_around(nn::ParamsView<T> params, const Matrix<T>& mean, Rng& rng) const;
  Vector<T> log_prob_around(nn::ParamsView<T> params, const Matrix<T>& mean,
                            const Matrix<T>& actions) const;
  Vector<T> log_prob(nn::ParamsView<T> params, const Matrix<T>& obs, const Matrix<T>& actions,
                     Workspace& ws) const;
  T entropy(nn::ParamsView<T> params) const;

  // After log_prob(params, obs, actions, ws): grads += dL/dparams for the loss
  // L = sum_i dlogp_i log pi(a_i | s_i) + d_entropy * H.
  void backward(nn::ParamsView<T> params, const Matrix<T>& actions, const Vector<T>& dlogp,
                T d_entropy, Workspace& ws, nn::GradsView<T> grads) const;

  const nn::ParamSpan& log_std() const { return log_std_; }

 private:
  PolicyConfig config_;
  nn::ParamLayout layout_;
  Mlp<T> mu_;
  nn::ParamSpan log_std_;
};

template <class T>
class ValueFunction {
 public:
  using Workspace = typename Mlp<T>::Workspace;

  ValueFunction() = default;
  // config.out is set to 1.
  explicit ValueFunction(MlpConfig config);

  const nn::ParamLayout& layout() const { return layout_; }
  const MlpConfig& config() const { return mlp_.config(); }
  nn::Buffer<T> initial_params(uint64_t seed) const;

  // (rows x 1), lives in ws.
  const Matrix<T>& forward(nn::ParamsView<T> params, const Matrix<T>& obs, Workspace& ws) const {
    return mlp_.forward(params, obs, ws);
  }
  // grads += dL/dparams for dL/dV = dv (rows x 1).
  void backward(nn::ParamsView<T> params, const Matrix<T>& dv, Workspace& ws,
                nn::GradsView<T> grads) const {
    mlp_.backward(params, dv, ws, grads, false);
  }

 private:
  nn::ParamLayout layout_;
  Mlp<T> mlp_;
};

}  // namespace dancerl::control
