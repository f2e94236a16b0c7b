#include "core/control/mlp.hpp"

#include <cmath>

namespace dancerl::control {

const char* activation_name(MlpActivation activation) {
  switch (activation) {
    case MlpActivation::relu:
      return "relu";
    case MlpActivation::elu:
      return "elu";
    case MlpActivation::tanh:
      return "tanh";
  }
  return "?";
}

Result<MlpActivation> parse_activation(const std::string& name) {
  for (const MlpActivation a : {MlpActivation::relu, MlpActivation::elu, MlpActivation::tanh})
    if (name == activation_name(a)) return a;
  return fail("unknown activation '" + name + "' (relu, elu or tanh)");
}

Status MlpConfig::validate() const {
  constexpr Index kMaxWidth = Index{1} << 16;
  if (in <= 0 || out <= 0 || in > kMaxWidth || out > kMaxWidth)
    return fail("MLP widths " + std::to_string(in) + " -> " + std::to_string(out) +
                " out of range");
  if (hidden.size() > 16) return fail("MLP has more than 16 hidden layers");
  for (const Index h : hidden)
    if (h <= 0 || h > kMaxWidth) return fail("MLP hidden width " + std::to_string(h));
  if (!(output_init_scale >= 0.0) || !std::isfinite(output_init_scale))
    return fail("MLP output_init_scale must be >= 0");
  return {};
}

template <class T>
void activation_apply(MlpActivation a, const Matrix<T>& z, Matrix<T>& y) {
  y.resize(z.rows(), z.cols());
  const auto x = z.array();
  switch (a) {
    case MlpActivation::relu:
      y.array() = x.max(T(0));
      break;
    case MlpActivation::elu:  // x > 0 ? x : exp(x) - 1
      y.array() = (x > T(0)).select(x, x.exp() - T(1));
      break;
    case MlpActivation::tanh:
      y.array() = x.tanh();
      break;
  }
}

template <class T>
void activation_derivative(MlpActivation a, const Matrix<T>& z, Matrix<T>& d) {
  d.resize(z.rows(), z.cols());
  const auto x = z.array();
  switch (a) {
    case MlpActivation::relu:  // 0 at 0, as torch
      d.array() = (x > T(0)).template cast<T>();
      break;
    case MlpActivation::elu:
      d.array() = (x > T(0)).select(T(1), x.exp());
      break;
    case MlpActivation::tanh:
      d.array() = T(1) - x.tanh().square();
      break;
  }
}

template <class T>
void activation_second_derivative(MlpActivation a, const Matrix<T>& z, Matrix<T>& d) {
  d.resize(z.rows(), z.cols());
  const auto x = z.array();
  switch (a) {
    case MlpActivation::relu:
      d.setZero();
      break;
    case MlpActivation::elu:
      d.array() = (x > T(0)).select(T(0), x.exp());
      break;
    case MlpActivation::tanh:  // d/dx (1 - t^2) = -2 t (1 - t^2)
      d.array() = x.tanh();
      d.array() = T(-2) * d.array() * (T(1) - d.array().square());
      break;
  }
}

template <class T>
Mlp<T>::Mlp(nn::ParamLayout& layout, const std::string& prefix, const MlpConfig& config)
    : config_(config) {
  DANCERL_NN_CHECK(config.validate().has_value(), "invalid MlpConfig");
  Index in = config.in;
  const auto n = static_cast<Index>(config.hidden.size());
  for (Index k = 0; k <= n; ++k) {
    const Index out = k < n ? config.hidden[static_cast<size_t>(k)] : config.out;
    const std::string name = nn::join_name(prefix, std::to_string(2 * k));  // Sequential index
    const double bound = 1.0 / std::sqrt(static_cast<double>(in));
    const double last = k < n ? 1.0 : config.output_init_scale;
    linear_.emplace_back(layout, name, in, out, nn::InitSpec::uniform(bound * last),
                         nn::InitSpec::uniform(bound * last));
    in = out;
  }
}

template <class T>
const Matrix<T>& Mlp<T>::forward(nn::ParamsView<T> params, const Matrix<T>& x,
                                 Workspace& ws) const {
  DANCERL_NN_CHECK(x.cols() == config_.in, "Mlp input width");
  const size_t n = linear_.size();
  ws.x = &x;
  ws.linear.resize(n);
  ws.h.resize(n - 1);
  const Matrix<T>* input = &x;
  for (size_t k = 0; k < n; ++k) {
    const Matrix<T>& z = linear_[k].forward(params, *input, ws.linear[k]);
    if (k + 1 == n) return z;
    activation_apply(config_.activation, z, ws.h[k]);
    input = &ws.h[k];
  }
  return ws.linear.back().y;
}

template <class T>
const Matrix<T>& Mlp<T>::backward_impl(nn::ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                                       nn::GradsView<T> grads, bool input_gradient,
                                       bool with_extra) const {
  const size_t n = linear_.size();
  DANCERL_NN_CHECK(
      ws.linear.size() == n && dy.rows() == ws.linear.back().y.rows() && dy.cols() == config_.out,
      "Mlp backward shape (forward not run?)");
  ws.dz.resize(n - 1);
  const Matrix<T>* d = &dy;
  Matrix<T> fprime;
  for (size_t k = n; k-- > 0;) {
    const Matrix<T>& dx =
        linear_[k].backward(params, *d, ws.linear[k], grads, k > 0 || input_gradient);
    if (k == 0) return dx;
    // dL/dz_{k-1} = dL/dh_{k-1} o f'(z_{k-1}) (+ the double backward's term)
    activation_derivative(config_.activation, ws.linear[k - 1].y, fprime);
    ws.dz[k - 1].noalias() = dx.cwiseProduct(fprime);
    if (with_extra) ws.dz[k - 1] += ws.extra_dz[k - 1];
    d = &ws.dz[k - 1];
  }
  return ws.linear.front().dx;
}

template <class T>
const Matrix<T>& Mlp<T>::backward(nn::ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                                  nn::GradsView<T> grads, bool input_gradient) const {
  return backward_impl(params, dy, ws, grads, input_gradient, false);
}

template <class T>
const Matrix<T>& Mlp<T>::input_gradient(nn::ParamsView<T> params, Workspace& ws) const {
  DANCERL_NN_CHECK(config_.out == 1, "input_gradient needs a scalar output");
  const size_t n = linear_.size();
  DANCERL_NN_CHECK(ws.linear.size() == n, "input_gradient before forward");
  const Index rows = ws.linear.back().y.rows();
  ws.g.resize(n);
  ws.delta.resize(n - 1);
  ws.fprime.resize(n - 1);
  // G_{n-1} = W_{n-1} on every row (W_{n-1} is (1 x in_{n-1})).
  ws.g[n - 1] = view(params, linear_[n - 1].weight()).replicate(rows, 1);
  for (size_t k = n - 1; k-- > 0;) {
    activation_derivative(config_.activation, ws.linear[k].y, ws.fprime[k]);
    ws.delta[k] = ws.g[k + 1].cwiseProduct(ws.fprime[k]);                 // (rows x out_k)
    ws.g[k].noalias() = ws.delta[k] * view(params, linear_[k].weight());  // (rows x in_k)
  }
  return ws.g[0];
}

template <class T>
void Mlp<T>::backward_with_input_gradient(nn::ParamsView<T> params, const Matrix<T>& dy,
                                          const Matrix<T>& g_bar, Workspace& ws,
                                          nn::GradsView<T> grads) const {
  const size_t n = linear_.size();
  DANCERL_NN_CHECK(ws.g.size() == n && g_bar.rows() == ws.g[0].rows() && g_bar.cols() == config_.in,
                   "backward_with_input_gradient shape (input_gradient not run?)");
  ws.g_bar.resize(n);
  ws.extra_dz.resize(n - 1);
  ws.g_bar[0] = g_bar;
  Matrix<T> delta_bar, second;
  for (size_t k = 0; k + 1 < n; ++k) {
    const auto w = view(params, linear_[k].weight());  // (out_k x in_k)
    view(grads, linear_[k].weight()).noalias() += ws.delta[k].transpose() * ws.g_bar[k];
    delta_bar.noalias() = ws.g_bar[k] * w.transpose();  // (rows x out_k)
    ws.g_bar[k + 1] = delta_bar.cwiseProduct(ws.fprime[k]);
    activation_second_derivative(config_.activation, ws.linear[k].y, second);
    ws.extra_dz[k] = delta_bar.cwiseProduct(ws.g[k + 1]).cwiseProduct(second);
  }
  nn::add_column_sums<T>(ws.g_bar[n - 1], nn::row_view(grads, linear_[n - 1].weight()));
  backward_impl(params, dy, ws, grads, false, true);
}

#define DANCERL_CONTROL_INSTANTIATE(T)                                                        \
  template void activation_apply<T>(MlpActivation, const Matrix<T>&, Matrix<T>&);             \
  template void activation_derivative<T>(MlpActivation, const Matrix<T>&, Matrix<T>&);        \
  template void activation_second_derivative<T>(MlpActivation, const Matrix<T>&, Matrix<T>&); \
  template class Mlp<T>;

DANCERL_CONTROL_INSTANTIATE(float)
DANCERL_CONTROL_INSTANTIATE(double)

}  // namespace dancerl::control
