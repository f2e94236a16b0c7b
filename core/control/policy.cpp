#include "core/control/policy.hpp"

#include <cmath>
#include <numbers>

namespace dancerl::control {

namespace {

const double kHalfLog2Pi = 0.5 * std::log(2.0 * std::numbers::pi);

}  // namespace

MlpConfig PolicyConfig::mlp() const {
  return MlpConfig{.in = observations,
                   .out = actions,
                   .hidden = hidden,
                   .activation = activation,
                   .output_init_scale = output_init_scale};
}

Status PolicyConfig::validate() const {
  if (auto valid = mlp().validate(); !valid) return valid;
  if (!std::isfinite(log_std_init) || std::abs(log_std_init) > 20)
    return fail("policy log_std_init " + std::to_string(log_std_init) + " out of range");
  return {};
}

template <class T>
GaussianPolicy<T>::GaussianPolicy(const PolicyConfig& config)
    : config_(config), mu_(layout_, "mu", config.mlp()) {
  log_std_ = layout_.add("log_std", 1, config.actions, nn::InitSpec::zeros());
}

template <class T>
nn::Buffer<T> GaussianPolicy<T>::initial_params(uint64_t seed) const {
  nn::Buffer<T> params = layout_.zeros<T>();
  layout_.initialize(std::span<T>(params), seed);
  nn::row_view(nn::GradsView<T>(params), log_std_)
      .setConstant(static_cast<T>(config_.log_std_init));
  return params;
}

template <class T>
const Matrix<T>& GaussianPolicy<T>::mean(nn::ParamsView<T> params, const Matrix<T>& obs,
                                         Workspace& ws) const {
  return mu_.forward(params, obs, ws);
}

template <class T>
Matrix<T> GaussianPolicy<T>::sample(nn::ParamsView<T> params, const Matrix<T>& obs, Rng& rng,
                                    Workspace& ws) const {
  return sample_around(params, mean(params, obs, ws), rng);
}

template <class T>
Matrix<T> GaussianPolicy<T>::sample_around(nn::ParamsView<T> params, const Matrix<T>& mu,
                                           Rng& rng) const {
  Matrix<T> a = mu;
  const auto log_std = nn::row_view(params, log_std_);
  for (Index r = 0; r < a.rows(); ++r)
    for (Index j = 0; j < a.cols(); ++j)
      a(r, j) += std::exp(log_std[j]) * static_cast<T>(rng.next_normal());
  return a;
}

template <class T>
Vector<T> GaussianPolicy<T>::log_prob(nn::ParamsView<T> params, const Matrix<T>& obs,
                                      const Matrix<T>& actions, Workspace& ws) const {
  return log_prob_around(params, mean(params, obs, ws), actions);
}

template <class T>
Vector<T> GaussianPolicy<T>::log_prob_around(nn::ParamsView<T> params, const Matrix<T>& mu,
                                             const Matrix<T>& actions) const {
  DANCERL_NN_CHECK(actions.rows() == mu.rows() && actions.cols() == mu.cols(),
                   "log_prob: actions shape");
  const auto log_std = nn::row_view(params, log_std_);
  const nn::RowVector<T> inv_var = (T(-2) * log_std.array()).exp().matrix();
  const T constant = -(log_std.sum() + static_cast<T>(kHalfLog2Pi * config_.actions));
  Vector<T> logp(mu.rows());
  for (Index r = 0; r < mu.rows(); ++r)
    logp[r] = T(-0.5) * ((actions.row(r) - mu.row(r)).array().square() * inv_var.array()).sum() +
              constant;
  return logp;
}

template <class T>
T GaussianPolicy<T>::entropy(nn::ParamsView<T> params) const {
  return nn::row_view(params, log_std_).sum() +
         static_cast<T>((0.5 + kHalfLog2Pi) * config_.actions);
}

template <class T>
void GaussianPolicy<T>::backward(nn::ParamsView<T> params, const Matrix<T>& actions,
                                 const Vector<T>& dlogp, T d_entropy, Workspace& ws,
                                 nn::GradsView<T> grads) const {
  const Matrix<T>& mu = ws.linear.back().y;
  DANCERL_NN_CHECK(actions.rows() == mu.rows() && dlogp.size() == mu.rows(),
                   "policy backward shape (log_prob not run?)");
  const auto log_std = nn::row_view(params, log_std_);
  const nn::RowVector<T> inv_var = (T(-2) * log_std.array()).exp().matrix();
  // d log pi / d mu_j = (a_j - mu_j) / sigma_j^2;
  // d log pi / d log sigma_j = (a_j - mu_j)^2 / sigma_j^2 - 1;  dH / d log sigma_j = 1.
  Matrix<T> d_mu(mu.rows(), mu.cols());
  nn::RowVector<T> d_log_std = nn::RowVector<T>::Constant(mu.cols(), d_entropy);
  for (Index r = 0; r < mu.rows(); ++r) {
    const auto diff = (actions.row(r) - mu.row(r)).array();
    d_mu.row(r) = (dlogp[r] * diff * inv_var.array()).matrix();
    d_log_std.array() += dlogp[r] * (diff.square() * inv_var.array() - T(1));
  }
  mu_.backward(params, d_mu, ws, grads, false);
  if (config_.learn_log_std) nn::row_view(grads, log_std_) += d_log_std;
}

template <class T>
ValueFunction<T>::ValueFunction(MlpConfig config) {
  config.out = 1;
  mlp_ = Mlp<T>(layout_, "value", config);
}

template <class T>
nn::Buffer<T> ValueFunction<T>::initial_params(uint64_t seed) const {
  nn::Buffer<T> params = layout_.zeros<T>();
  layout_.initialize(std::span<T>(params), seed);
  return params;
}

template class GaussianPolicy<float>;
template class GaussianPolicy<double>;
template class ValueFunction<float>;
template class ValueFunction<double>;

}  // namespace dancerl::control
