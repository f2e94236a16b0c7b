#include "core/control/ppo.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace dancerl::control {

namespace {

template <class T>
bool all_finite(const Eigen::DenseBase<T>& m) {
  return m.derived().array().isFinite().all();
}

template <class M>
M gather_rows(const M& source, std::span<const Index> rows) {
  M out(static_cast<Index>(rows.size()), source.cols());
  for (size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Index>(i)) = source.row(rows[i]);
  return out;
}

// A uniformly random permutation of [0, n) (Fisher–Yates).
std::vector<Index> shuffled(Index n, Rng& rng) {
  std::vector<Index> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), Index{0});
  for (Index i = n - 1; i > 0; --i) {
    const auto j = static_cast<Index>(rng.next_below(static_cast<uint64_t>(i + 1)));
    std::swap(order[static_cast<size_t>(i)], order[static_cast<size_t>(j)]);
  }
  return order;
}

}  // namespace

template <class T>
Status PpoBatch<T>::validate(const PolicyConfig& policy) const {
  const Index n = size();
  if (n == 0) return fail("PPO batch is empty");
  if (obs.cols() != policy.observations)
    return fail("PPO batch has " + std::to_string(obs.cols()) +
                " observation columns, the policy " + std::to_string(policy.observations));
  if (actions.rows() != n || actions.cols() != policy.actions)
    return fail("PPO batch actions are " + std::to_string(actions.rows()) + " x " +
                std::to_string(actions.cols()) + ", expected " + std::to_string(n) + " x " +
                std::to_string(policy.actions));
  for (const Vector<T>* v : {&old_log_prob, &old_values, &advantages, &returns})
    if (v->size() != n) return fail("PPO batch vectors differ in length from its observations");
  if (!all_finite(obs) || !all_finite(actions) || !all_finite(old_log_prob) ||
      !all_finite(old_values) || !all_finite(advantages) || !all_finite(returns))
    return fail("PPO batch holds a non-finite value");
  return {};
}

template <class T>
void normalize_advantages(Vector<T>& a) {
  if (a.size() < 2) return;
  const double mean = a.template cast<double>().mean();
  const double var =
      (a.template cast<double>().array() - mean).square().sum() / static_cast<double>(a.size() - 1);
  const double scale = 1.0 / (std::sqrt(var) + 1e-8);
  for (Index i = 0; i < a.size(); ++i)
    a[i] = static_cast<T>((static_cast<double>(a[i]) - mean) * scale);
}

template <class T>
PolicyLoss ppo_policy_loss(const PpoConfig& config, const GaussianPolicy<T>& policy,
                           nn::ParamsView<T> params, const Matrix<T>& obs, const Matrix<T>& actions,
                           const Vector<T>& old_log_prob, const Vector<T>& advantages,
                           nn::GradsView<T> grads, typename GaussianPolicy<T>::Workspace& ws,
                           Index mean_over, bool entropy_gradient) {
  const Vector<T> logp = policy.log_prob(params, obs, actions, ws);
  const Index m = mean_over > 0 ? mean_over : logp.size();
  const T low = static_cast<T>(1.0 - config.clip), high = static_cast<T>(1.0 + config.clip);
  PolicyLoss out;
  Vector<T> dlogp(logp.size());
  double surrogate = 0, kl = 0, clipped = 0;
  for (Index i = 0; i < logp.size(); ++i) {
    const T log_ratio = logp[i] - old_log_prob[i];
    const T ratio = std::exp(log_ratio);
    const T a = advantages[i];
    const T surr1 = ratio * a;
    const T surr2 = std::clamp(ratio, low, high) * a;
    surrogate += static_cast<double>(std::min(surr1, surr2));
    // The gradient flows through r A unless the clipped term is the smaller one and r is
    // outside [1 - eps, 1 + eps] (where the clipped term is constant): torch.min and clamp.
    const bool active = surr1 <= surr2 || (ratio >= low && ratio <= high);
    dlogp[i] = active ? -a * ratio / static_cast<T>(m) : T(0);
    kl += static_cast<double>((ratio - T(1)) - log_ratio);
    clipped += std::abs(static_cast<double>(ratio) - 1.0) > config.clip ? 1.0 : 0.0;
  }
  const auto md = static_cast<double>(m);
  out.loss = -surrogate / md;
  out.entropy = static_cast<double>(policy.entropy(params));
  out.approx_kl = kl / md;
  out.clip_fraction = clipped / md;
  const T d_entropy = entropy_gradient ? static_cast<T>(-config.entropy_coefficient) : T(0);
  policy.backward(params, actions, dlogp, d_entropy, ws, grads);
  return out;
}

template <class T>
double ppo_value_loss(const PpoConfig& config, const ValueFunction<T>& value,
                      nn::ParamsView<T> params, const Matrix<T>& obs, const Vector<T>& old_values,
                      const Vector<T>& returns, nn::GradsView<T> grads,
                      typename ValueFunction<T>::Workspace& ws, Index mean_over) {
  const Matrix<T>& v = value.forward(params, obs, ws);
  const Index m = mean_over > 0 ? mean_over : v.rows();
  const T eps = static_cast<T>(config.value_clip);
  const bool clip = config.value_clip > 0;
  const T scale = static_cast<T>(config.value_coefficient / static_cast<double>(m));
  Matrix<T> dv(v.rows(), 1);
  double loss = 0;
  for (Index i = 0; i < v.rows(); ++i) {
    const T vi = v(i, 0), r = returns[i];
    const T l1 = (vi - r) * (vi - r);
    const T moved = vi - old_values[i];
    const T vc = old_values[i] + std::clamp(moved, -eps, eps);
    const T l2 = (vc - r) * (vc - r);
    if (!clip || l1 >= l2) {
      loss += static_cast<double>(l1);
      dv(i, 0) = scale * (vi - r);  // d/dV of 1/2 (V - R)^2 (the 1/2 of L_V)
    } else {
      loss += static_cast<double>(l2);
      dv(i, 0) = (moved >= -eps && moved <= eps) ? scale * (vc - r) : T(0);
    }
  }
  value.backward(params, dv, ws, grads);
  return 0.5 * loss / static_cast<double>(m);
}

namespace {

// What one minibatch contributes to the statistics (each already a mean over the minibatch).
struct MinibatchTerms {
  PolicyLoss policy;
  double value_loss = 0;
};

// The minibatch `rows` of the batch: losses, and the gradients in `grads` (each worker
// computes its static shard of the rows into its own buffers, reduced in worker order).
template <class T>
MinibatchTerms minibatch_gradients(const PpoConfig& config, const GaussianPolicy<T>& policy,
                                   const ValueFunction<T>& value, nn::ParamsView<T> policy_params,
                                   nn::ParamsView<T> value_params, const PpoBatch<T>& batch,
                                   const Vector<T>& batch_advantages, std::span<const Index> rows,
                                   nn::ThreadPool* pool, nn::WorkerGradients<T>& policy_grads,
                                   nn::WorkerGradients<T>& value_grads) {
  const auto m = static_cast<Index>(rows.size());
  Vector<T> advantages = gather_rows(batch_advantages, rows);
  if (config.advantage_normalization == AdvantageNormalization::minibatch)
    normalize_advantages(advantages);
  const int workers = policy_grads.workers();
  std::vector<MinibatchTerms> terms(static_cast<size_t>(workers));
  policy_grads.zero(pool);
  value_grads.zero(pool);
  auto shard_task = [&](const nn::Shard& shard) {
    if (shard.size() == 0) return;
    const std::span<const Index> mine =
        rows.subspan(static_cast<size_t>(shard.begin), static_cast<size_t>(shard.size()));
    const Vector<T> adv = advantages.segment(shard.begin, shard.size());
    typename GaussianPolicy<T>::Workspace ws;
    typename ValueFunction<T>::Workspace vws;
    MinibatchTerms& t = terms[static_cast<size_t>(shard.worker)];
    t.policy =
        ppo_policy_loss<T>(config, policy, policy_params, gather_rows(batch.obs, mine),
                           gather_rows(batch.actions, mine), gather_rows(batch.old_log_prob, mine),
                           adv, policy_grads[shard.worker], ws, m, shard.worker == 0);
    t.value_loss =
        ppo_value_loss<T>(config, value, value_params, gather_rows(batch.obs, mine),
                          gather_rows(batch.old_values, mine), gather_rows(batch.returns, mine),
                          value_grads[shard.worker], vws, m);
  };
  if (pool != nullptr) {
    pool->for_shards(m, shard_task);
  } else {
    shard_task(nn::Shard{0, 0, m});
  }
  MinibatchTerms total;
  total.policy.entropy = terms[0].policy.entropy;
  for (const MinibatchTerms& t : terms) {
    total.policy.loss += t.policy.loss;
    total.policy.approx_kl += t.policy.approx_kl;
    total.policy.clip_fraction += t.policy.clip_fraction;
    total.value_loss += t.value_loss;
  }
  return total;
}

}  // namespace

template <class T>
PpoStats ppo_update(const PpoConfig& config, const GaussianPolicy<T>& policy,
                    const ValueFunction<T>& value, std::span<T> policy_params,
                    std::span<T> value_params, nn::AdamState<T>& policy_adam,
                    nn::AdamState<T>& value_adam, const PpoBatch<T>& batch, uint64_t seed,
                    nn::ThreadPool* pool) {
  DANCERL_NN_CHECK(config.minibatch_size > 0 && config.epochs >= 0, "PPO minibatch size");
  DANCERL_NN_CHECK(batch.size() > 0 && batch.obs.cols() == policy.config().observations,
                   "PPO batch shape (validate() it first)");
  const Index n = batch.size();
  Vector<T> batch_advantages = batch.advantages;
  if (config.advantage_normalization == AdvantageNormalization::batch)
    normalize_advantages(batch_advantages);
  const int workers = pool != nullptr ? pool->size() : 1;
  nn::WorkerGradients<T> policy_workers(workers, policy.layout().size());
  nn::WorkerGradients<T> value_workers(workers, value.layout().size());
  nn::Buffer<T> policy_grads = policy.layout().template zeros<T>();
  nn::Buffer<T> value_grads = value.layout().template zeros<T>();
  Rng rng{seed, 0};
  PpoStats stats;
  for (int epoch = 0; epoch < config.epochs && !stats.early_stopped; ++epoch) {
    const std::vector<Index> order = shuffled(n, rng);
    for (Index begin = 0; begin < n; begin += config.minibatch_size) {
      const std::span<const Index> rows(
          order.data() + begin, static_cast<size_t>(std::min(config.minibatch_size, n - begin)));
      const MinibatchTerms t =
          minibatch_gradients<T>(config, policy, value, policy_params, value_params, batch,
                                 batch_advantages, rows, pool, policy_workers, value_workers);
      if (config.target_kl > 0 && t.policy.approx_kl > config.target_kl) {
        stats.early_stopped = true;
        break;
      }
      policy_workers.reduce(std::span<T>(policy_grads), pool);
      value_workers.reduce(std::span<T>(value_grads), pool);
      const bool clip = config.max_grad_norm > 0;
      const double gp = clip ? nn::clip_grad_norm(std::span<T>(policy_grads), config.max_grad_norm)
                             : nn::global_norm(std::span<const T>(policy_grads));
      const double gv = clip ? nn::clip_grad_norm(std::span<T>(value_grads), config.max_grad_norm)
                             : nn::global_norm(std::span<const T>(value_grads));
      // A non-finite gradient skips the step (the parameters stay as they were).
      if (std::isfinite(gp))
        nn::adam_step(config.policy_adam, policy_params, std::span<const T>(policy_grads),
                      policy_adam);
      if (std::isfinite(gv))
        nn::adam_step(config.value_adam, value_params, std::span<const T>(value_grads), value_adam);
      stats.policy_loss += t.policy.loss;
      stats.value_loss += t.value_loss;
      stats.entropy += t.policy.entropy;
      stats.approx_kl += t.policy.approx_kl;
      stats.clip_fraction += t.policy.clip_fraction;
      stats.grad_norm += gp;
      stats.value_grad_norm += gv;
      stats.minibatches += 1;
    }
  }
  if (stats.minibatches > 0) {
    const double k = stats.minibatches;
    for (double* s : {&stats.policy_loss, &stats.value_loss, &stats.entropy, &stats.approx_kl,
                      &stats.clip_fraction, &stats.grad_norm, &stats.value_grad_norm})
      *s /= k;
  }
  return stats;
}

#define DANCERL_CONTROL_PPO(T)                                                                    \
  template struct PpoBatch<T>;                                                                    \
  template void normalize_advantages<T>(Vector<T>&);                                              \
  template PolicyLoss ppo_policy_loss<T>(const PpoConfig&, const GaussianPolicy<T>&,              \
                                         nn::ParamsView<T>, const Matrix<T>&, const Matrix<T>&,   \
                                         const Vector<T>&, const Vector<T>&, nn::GradsView<T>,    \
                                         typename GaussianPolicy<T>::Workspace&, Index, bool);    \
  template double ppo_value_loss<T>(const PpoConfig&, const ValueFunction<T>&, nn::ParamsView<T>, \
                                    const Matrix<T>&, const Vector<T>&, const Vector<T>&,         \
                                    nn::GradsView<T>, typename ValueFunction<T>::Workspace&,      \
                                    Index);                                                       \
  template PpoStats ppo_update<T>(const PpoConfig&, const GaussianPolicy<T>&,                     \
                                  const ValueFunction<T>&, std::span<T>, std::span<T>,            \
                                  nn::AdamState<T>&, nn::AdamState<T>&, const PpoBatch<T>&,       \
                                  uint64_t, nn::ThreadPool*);

DANCERL_CONTROL_PPO(float)
DANCERL_CONTROL_PPO(double)

}  // namespace dancerl::control
