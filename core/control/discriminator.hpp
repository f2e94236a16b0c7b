#pragma once
// AMP's motion discriminator (Peng et al. 2021, eq. 6-8): D = Mlp(x) -> 1 on a transition's
// features x = [phi(s), phi(s')] (normalized by a RunningNormalizer of the caller), trained
// by the least-squares objective with a gradient penalty on the motion data:
//   L_D = E_real[(D - 1)^2] + E_fake[(D + 1)^2] + w_gp/2 E_real[||dD/dx||^2]     (eq. 8)
// x is the normalized features (the penalty is on the network input, as AMP's code does it).
// The penalty's parameter gradient needs the derivative of dD/dx with respect to the
// weights: Mlp::backward_with_input_gradient computes it analytically (see mlp.hpp).
//   style reward  r_S = max(0, 1 - 0.25 (D - 1)^2)                               (eq. 7)
//   reward        r = w_G r_G + w_S r_S   (AMP's w_G = w_S = 0.5)                (eq. 4)
// Parameter names: "disc.0.weight", ... (an nn.Sequential `disc`).

#include <span>

#include "core/control/mlp.hpp"
#include "core/nn/optimizer.hpp"
#include "core/nn/thread_pool.hpp"

namespace dancerl::control {

struct DiscriminatorConfig {
  double gradient_penalty = 10.0;  // w_gp
  nn::AdamConfig adam{.learning_rate = 1e-5};
  double max_grad_norm = 0.0;  // <= 0: no clipping
};

struct DiscStats {
  double loss = 0;              // L_D, the penalty included
  double least_squares = 0;     // E_real[(D - 1)^2] + E_fake[(D + 1)^2]
  double gradient_penalty = 0;  // w_gp/2 E_real ||dD/dx||^2
  double real_mean = 0;         // E_real D
  double fake_mean = 0;         // E_fake D
  double accuracy = 0;          // fraction of real with D > 0 and fake with D < 0
  double grad_norm = 0;         // before clipping
};

template <class T>
class Discriminator {
 public:
  using Workspace = typename Mlp<T>::Workspace;

  Discriminator() = default;
  // config.out is set to 1; config.in is the width of [phi(s), phi(s')].
  explicit Discriminator(MlpConfig config);

  const nn::ParamLayout& layout() const { return layout_; }
  const MlpConfig& config() const { return mlp_.config(); }
  nn::Buffer<T> initial_params(uint64_t seed) const;

  // (rows x 1) D of each transition, lives in ws.
  const Matrix<T>& forward(nn::ParamsView<T> params, const Matrix<T>& x, Workspace& ws) const {
    return mlp_.forward(params, x, ws);
  }
  const Mlp<T>& mlp() const { return mlp_; }

 private:
  nn::ParamLayout layout_;
  Mlp<T> mlp_;
};

// L_D and its statistics on real (N_r x F) and fake (N_f x F) transitions; grads += dL_D/d
// params (both batches must be non-empty). With a pool, each worker takes a static shard of
// both batches (bit-identical for a given thread count).
template <class T>
DiscStats discriminator_loss(const DiscriminatorConfig& config, const Discriminator<T>& disc,
                             nn::ParamsView<T> params, const Matrix<T>& real, const Matrix<T>& fake,
                             nn::GradsView<T> grads, nn::ThreadPool* pool = nullptr);

// One Adam step of L_D on the given batches (skipped when the gradient is not finite).
template <class T>
DiscStats discriminator_update(const DiscriminatorConfig& config, const Discriminator<T>& disc,
                               std::span<T> params, nn::AdamState<T>& adam, const Matrix<T>& real,
                               const Matrix<T>& fake, nn::ThreadPool* pool = nullptr);

inline double style_reward(double d) {
  const double e = d - 1.0;
  const double r = 1.0 - 0.25 * e * e;
  return r > 0.0 ? r : 0.0;
}

// r_S of every transition (rows x F) -> (rows).
template <class T>
std::vector<double> style_rewards(const Discriminator<T>& disc, nn::ParamsView<T> params,
                                  const Matrix<T>& x);

inline double combined_reward(double r_goal, double r_style, double w_goal = 0.5,
                              double w_style = 0.5) {
  return w_goal * r_goal + w_style * r_style;
}

}  // namespace dancerl::control
