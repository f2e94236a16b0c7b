#include "core/control/discriminator.hpp"

#include <cmath>

namespace dancerl::control {

template <class T>
Discriminator<T>::Discriminator(MlpConfig config) {
  config.out = 1;
  mlp_ = Mlp<T>(layout_, "disc", config);
}

template <class T>
nn::Buffer<T> Discriminator<T>::initial_params(uint64_t seed) const {
  nn::Buffer<T> params = layout_.zeros<T>();
  layout_.initialize(std::span<T>(params), seed);
  return params;
}

template <class T>
DiscStats discriminator_loss(const DiscriminatorConfig& config, const Discriminator<T>& disc,
                             nn::ParamsView<T> params, const Matrix<T>& real, const Matrix<T>& fake,
                             nn::GradsView<T> grads) {
  DANCERL_NN_CHECK(real.rows() > 0 && fake.rows() > 0 && real.cols() == fake.cols(),
                   "discriminator_loss: empty or mismatched batches");
  const Index nr = real.rows(), nf = fake.rows();
  const auto nrd = static_cast<double>(nr), nfd = static_cast<double>(nf);
  DiscStats stats;
  typename Discriminator<T>::Workspace ws;
  // Fake transitions: E_fake[(D + 1)^2], dL/dD = 2 (D + 1) / N_f.
  {
    const Matrix<T>& d = disc.forward(params, fake, ws);
    Matrix<T> dd(nf, 1);
    double sum = 0, squares = 0, correct = 0;
    for (Index i = 0; i < nf; ++i) {
      const double v = static_cast<double>(d(i, 0));
      sum += v;
      squares += (v + 1) * (v + 1);
      correct += v < 0 ? 1 : 0;
      dd(i, 0) = static_cast<T>(2.0 * (v + 1) / nfd);
    }
    stats.fake_mean = sum / nfd;
    stats.least_squares = squares / nfd;
    stats.accuracy = correct;
    disc.mlp().backward(params, dd, ws, grads, false);
  }
  // Real transitions: E_real[(D - 1)^2] + w_gp/2 E_real ||g||^2 with g = dD/dx:
  // dL/dD = 2 (D - 1) / N_r and dL/dg = w_gp g / N_r.
  {
    const Matrix<T>& d = disc.forward(params, real, ws);
    Matrix<T> dd(nr, 1);
    double sum = 0, squares = 0, correct = 0;
    for (Index i = 0; i < nr; ++i) {
      const double v = static_cast<double>(d(i, 0));
      sum += v;
      squares += (v - 1) * (v - 1);
      correct += v > 0 ? 1 : 0;
      dd(i, 0) = static_cast<T>(2.0 * (v - 1) / nrd);
    }
    const Matrix<T>& g = disc.mlp().input_gradient(params, ws);
    const double penalty = g.template cast<double>().squaredNorm() / nrd;
    const Matrix<T> g_bar = g * static_cast<T>(config.gradient_penalty / nrd);
    stats.real_mean = sum / nrd;
    stats.least_squares += squares / nrd;
    stats.gradient_penalty = 0.5 * config.gradient_penalty * penalty;
    stats.accuracy = (stats.accuracy + correct) / (nrd + nfd);
    disc.mlp().backward_with_input_gradient(params, dd, g_bar, ws, grads);
  }
  stats.loss = stats.least_squares + stats.gradient_penalty;
  return stats;
}

template <class T>
DiscStats discriminator_update(const DiscriminatorConfig& config, const Discriminator<T>& disc,
                               std::span<T> params, nn::AdamState<T>& adam, const Matrix<T>& real,
                               const Matrix<T>& fake) {
  nn::Buffer<T> grads = disc.layout().template zeros<T>();
  DiscStats stats = discriminator_loss<T>(config, disc, params, real, fake, grads);
  stats.grad_norm = config.max_grad_norm > 0
                        ? nn::clip_grad_norm(std::span<T>(grads), config.max_grad_norm)
                        : nn::global_norm(std::span<const T>(grads));
  if (std::isfinite(stats.grad_norm))
    nn::adam_step(config.adam, params, std::span<const T>(grads), adam);
  return stats;
}

template <class T>
std::vector<double> style_rewards(const Discriminator<T>& disc, nn::ParamsView<T> params,
                                  const Matrix<T>& x) {
  typename Discriminator<T>::Workspace ws;
  const Matrix<T>& d = disc.forward(params, x, ws);
  std::vector<double> rewards(static_cast<size_t>(d.rows()));
  for (Index i = 0; i < d.rows(); ++i)
    rewards[static_cast<size_t>(i)] = style_reward(static_cast<double>(d(i, 0)));
  return rewards;
}

#define DANCERL_CONTROL_DISC(T)                                                                   \
  template class Discriminator<T>;                                                                \
  template DiscStats discriminator_loss<T>(const DiscriminatorConfig&, const Discriminator<T>&,   \
                                           nn::ParamsView<T>, const Matrix<T>&, const Matrix<T>&, \
                                           nn::GradsView<T>);                                     \
  template DiscStats discriminator_update<T>(const DiscriminatorConfig&, const Discriminator<T>&, \
                                             std::span<T>, nn::AdamState<T>&, const Matrix<T>&,   \
                                             const Matrix<T>&);                                   \
  template std::vector<double> style_rewards<T>(const Discriminator<T>&, nn::ParamsView<T>,       \
                                                const Matrix<T>&);

DANCERL_CONTROL_DISC(float)
DANCERL_CONTROL_DISC(double)

}  // namespace dancerl::control
