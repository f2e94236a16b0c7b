#pragma once
// A multilayer perceptron in -> hidden... -> out, PyTorch's
//   nn.Sequential(Linear(in, h0), act, Linear(h0, h1), act, ..., Linear(h_last, out))
// with the parameters named as that Sequential's state_dict under a prefix
// ("<prefix>.0.weight", "<prefix>.0.bias", "<prefix>.2.weight", ...) and nn.Linear's default
// initialization U(-1/sqrt(fan_in), 1/sqrt(fan_in)). The module pattern of core/nn: the Mlp
// is const and shared, each thread owns a Workspace; rows are samples.
//
// Besides forward and backward, a scalar-output Mlp (out = 1) gives the gradient of its
// output with respect to its input, and the parameter gradient of a loss that depends on
// that input gradient (the double backward of a gradient penalty, AMP), analytically:
//   z_k = in_k W_k^T + b_k,  h_k = f(z_k),  in_0 = x,  in_{k+1} = h_k,  D = z_{n-1}
//   G_{n-1} = W_{n-1} (every row),  Delta_k = G_{k+1} o f'(z_k),  G_k = Delta_k W_k
// so dD/dx = G_0; for L = sum_i c_i D_i + sum_i <Gbar_i, G_0,i> the reverse pass through
// these equations adds dL/dW_k += Delta_k^T Gbar_k, Gbar_{k+1} = (Gbar_k W_k^T) o f'(z_k),
// a term (Gbar_k W_k^T) o G_{k+1} o f''(z_k) to dL/dz_k (zero for ReLU, whose masks are
// piecewise constant), and dL/dW_{n-1} += colsum(Gbar_{n-1}); then the ordinary backward.

#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/nn/linear.hpp"
#include "core/nn/param_layout.hpp"
#include "core/nn/tensor.hpp"

namespace dancerl::control {

using nn::Index;
using nn::Matrix;

// The hidden activation. relu: nn.ReLU; elu: nn.ELU(alpha=1); tanh: nn.Tanh.
enum class MlpActivation { relu, elu, tanh };

const char* activation_name(MlpActivation activation);
Result<MlpActivation> parse_activation(const std::string& name);

struct MlpConfig {
  Index in = 0;
  Index out = 0;
  std::vector<Index> hidden = {1024, 512};  // AMP's actor, critic and discriminator
  MlpActivation activation = MlpActivation::relu;
  // The last layer's weights and bias are drawn from U(-s/sqrt(fan_in), s/sqrt(fan_in)) with
  // this s (1 is PyTorch's default; PPO implementations often start the policy mean near 0;
  // 0 starts it at exactly 0).
  double output_init_scale = 1.0;

  Status validate() const;
  bool operator==(const MlpConfig&) const = default;
};

// Element-wise activation and its first and second derivatives (in place on matrices).
template <class T>
void activation_apply(MlpActivation a, const Matrix<T>& z, Matrix<T>& y);
template <class T>
void activation_derivative(MlpActivation a, const Matrix<T>& z, Matrix<T>& d);
template <class T>
void activation_second_derivative(MlpActivation a, const Matrix<T>& z, Matrix<T>& d);

template <class T>
class Mlp {
 public:
  struct Workspace {
    const Matrix<T>* x = nullptr;
    std::vector<typename nn::Linear<T>::Workspace> linear;  // y of layer k is z_k
    std::vector<Matrix<T>> h;                               // (rows x hidden_k) f(z_k)
    std::vector<Matrix<T>> dz;                              // (rows x width_k) dL/dz_k
    // Input gradient (out = 1): G_k (rows x in_k), Delta_k (rows x out_k), f'(z_k).
    std::vector<Matrix<T>> g, delta, fprime;
    std::vector<Matrix<T>> g_bar, extra_dz;  // the double backward's adjoints
  };

  Mlp() = default;
  Mlp(nn::ParamLayout& layout, const std::string& prefix, const MlpConfig& config);

  // (rows x out); x must stay alive until backward.
  const Matrix<T>& forward(nn::ParamsView<T> params, const Matrix<T>& x, Workspace& ws) const;
  const Matrix<T>& forward(nn::ParamsView<T> params, Matrix<T>&& x, Workspace& ws) const = delete;

  // grads += dL/dparams for dL/dy = dy; returns dL/dx (empty when input_gradient is false).
  const Matrix<T>& backward(nn::ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                            nn::GradsView<T> grads, bool input_gradient = false) const;

  // After forward, out = 1: dD_i/dx_i (rows x in).
  const Matrix<T>& input_gradient(nn::ParamsView<T> params, Workspace& ws) const;

  // After input_gradient: grads += dL/dparams for L = sum_i dy_i D_i + sum_i <g_bar_i, G_0,i>
  // (dy (rows x 1), g_bar (rows x in)).
  void backward_with_input_gradient(nn::ParamsView<T> params, const Matrix<T>& dy,
                                    const Matrix<T>& g_bar, Workspace& ws,
                                    nn::GradsView<T> grads) const;

  const MlpConfig& config() const { return config_; }
  Index layers() const { return static_cast<Index>(linear_.size()); }

 private:
  const Matrix<T>& backward_impl(nn::ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                                 nn::GradsView<T> grads, bool input_gradient,
                                 bool with_extra) const;

  MlpConfig config_;
  std::vector<nn::Linear<T>> linear_;
};

}  // namespace dancerl::control
