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

namespace {

// The numerators of the statistics' means over a block of rows.
struct DiscSums {
  double real_sum = 0, fake_sum = 0, real_squares = 0, fake_squares = 0, correct = 0;
  double penalty = 0;  // sum_i ||dD_i/dx_i||^2
};

// Fake rows: E_fake[(D + 1)^2], dL/dD = 2 (D + 1) / N_f (N_f the whole batch's count).
template <class T>
void fake_terms(const Discriminator<T>& disc, nn::ParamsView<T> params, const Matrix<T>& fake,
                double nf, nn::GradsView<T> grads, typename Discriminator<T>::Workspace& ws,
                DiscSums& sums) {
  const Matrix<T>& d = disc.forward(params, fake, ws);
  Matrix<T> dd(d.rows(), 1);
  for (Index i = 0; i < d.rows(); ++i) {
    const double v = static_cast<double>(d(i, 0));
    sums.fake_sum += v;
    sums.fake_squares += (v + 1) * (v + 1);
    sums.correct += v < 0 ? 1 : 0;
    dd(i, 0) = static_cast<T>(2.0 * (v + 1) / nf);
  }
  disc.mlp().backward(params, dd, ws, grads, false);
}

// Real rows: E_real[(D - 1)^2] + w_gp/2 E_real ||g||^2 with g = dD/dx:
// dL/dD = 2 (D - 1) / N_r and dL/dg = w_gp g / N_r.
template <class T>
void real_terms(const DiscriminatorConfig& config, const Discriminator<T>& disc,
                nn::ParamsView<T> params, const Matrix<T>& real, double nr, nn::GradsView<T> grads,
                typename Discriminator<T>::Workspace& ws, DiscSums& sums) {
  const Matrix<T>& d = disc.forward(params, real, ws);
  Matrix<T> dd(d.rows(), 1);
  for (Index i = 0; i < d.rows(); ++i) {
    const double v = static_cast<double>(d(i, 0));
    sums.real_sum += v;
    sums.real_squares += (v - 1) * (v - 1);
    sums.correct += v > 0 ? 1 : 0;
    dd(i, 0) = static_cast<T>(2.0 * (v - 1) / nr);
  }
  const Matrix<T>& g = disc.mlp().input_gradient(params, ws);
  sums.penalty += g.template cast<double>().squaredNorm();
  const Matrix<T> g_bar = g * static_cast<T>(config.gradient_penalty / nr);
  disc.mlp().backward_with_input_gradient(params, dd, g_bar, ws, grads);
}

}  // namespace

template <class T>
DiscStats discriminator_loss(const DiscriminatorConfig& config, const Discriminator<T>& disc,
                             nn::ParamsView<T> params, const Matrix<T>& real, const Matrix<T>& fake,
                             nn::GradsView<T> grads, nn::ThreadPool* pool) {
  DANCERL_NN_CHECK(real.rows() > 0 && fake.rows() > 0 && real.cols() == fake.cols(),
                   "discriminator_loss: empty or mismatched batches");
  const auto nr = static_cast<double>(real.rows()), nf = static_cast<double>(fake.rows());
  const int workers = pool != nullptr ? pool->size() : 1;
  std::vector<DiscSums> sums(static_cast<size_t>(workers));
  if (pool == nullptr) {
    typename Discriminator<T>::Workspace ws;
    fake_terms(disc, params, fake, nf, grads, ws, sums[0]);
    real_terms(config, disc, params, real, nr, grads, ws, sums[0]);
  } else {
    // Each worker takes its static shard of the fake and of the real rows into its own
    // gradient buffer; the buffers are reduced in worker order.
    nn::WorkerGradients<T> worker_grads(workers, disc.layout().size());
    pool->run([&](int w) {
      const nn::Shard f = nn::shard_of(fake.rows(), workers, w);
      const nn::Shard r = nn::shard_of(real.rows(), workers, w);
      typename Discriminator<T>::Workspace ws;
      auto& mine = sums[static_cast<size_t>(w)];
      if (f.size() > 0) {
        const Matrix<T> rows = fake.middleRows(f.begin, f.size());
        fake_terms(disc, params, rows, nf, worker_grads[w], ws, mine);
      }
      if (r.size() > 0) {
        const Matrix<T> rows = real.middleRows(r.begin, r.size());
        real_terms(config, disc, params, rows, nr, worker_grads[w], ws, mine);
      }
    });
    nn::Buffer<T> total = disc.layout().template zeros<T>();
    worker_grads.reduce(std::span<T>(total), pool);
    for (size_t i = 0; i < total.size(); ++i) grads[i] += total[i];
  }
  DiscSums all;
  for (const DiscSums& s : sums) {
    all.real_sum += s.real_sum;
    all.fake_sum += s.fake_sum;
    all.real_squares += s.real_squares;
    all.fake_squares += s.fake_squares;
    all.correct += s.correct;
    all.penalty += s.penalty;
  }
  DiscStats stats;
  stats.real_mean = all.real_sum / nr;
  stats.fake_mean = all.fake_sum / nf;
  stats.least_squares = all.real_squares / nr + all.fake_squares / nf;
  stats.gradient_penalty = 0.5 * config.gradient_penalty * all.penalty / nr;
  stats.accuracy = all.correct / (nr + nf);
  stats.loss = stats.least_squares + stats.gradient_penalty;
  return stats;
}

template <class T>
DiscStats discriminator_update(const DiscriminatorConfig& config, const Discriminator<T>& disc,
                               std::span<T> params, nn::AdamState<T>& adam, const Matrix<T>& real,
                               const Matrix<T>& fake, nn::ThreadPool* pool) {
  nn::Buffer<T> grads = disc.layout().template zeros<T>();
  DiscStats stats = discriminator_loss<T>(config, disc, params, real, fake, grads, pool);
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
                                           nn::GradsView<T>, nn::ThreadPool*);                    \
  template DiscStats discriminator_update<T>(const DiscriminatorConfig&, const Discriminator<T>&, \
                                             std::span<T>, nn::AdamState<T>&, const Matrix<T>&,   \
                                             const Matrix<T>&, nn::ThreadPool*);                  \
  template std::vector<double> style_rewards<T>(const Discriminator<T>&, nn::ParamsView<T>,       \
                                                const Matrix<T>&);

DANCERL_CONTROL_DISC(float)
DANCERL_CONTROL_DISC(double)

}  // namespace dancerl::control
