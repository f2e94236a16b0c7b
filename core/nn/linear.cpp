#include "core/nn/linear.hpp"

#include <cmath>

namespace dancerl::nn {

template <class T>
Linear<T>::Linear(ParamLayout& layout, const std::string& name, Index in, Index out, bool bias)
    : in_(in), out_(out) {
  const double bound = 1.0 / std::sqrt(static_cast<double>(in));
  weight_ = layout.add(join_name(name, "weight"), out, in, InitSpec::uniform(bound));
  if (bias) bias_ = layout.add(join_name(name, "bias"), 1, out, InitSpec::uniform(bound));
}

template <class T>
Linear<T>::Linear(ParamLayout& layout, const std::string& name, Index in, Index out,
                  InitSpec weight_init, InitSpec bias_init)
    : in_(in), out_(out) {
  weight_ = layout.add(join_name(name, "weight"), out, in, weight_init);
  bias_ = layout.add(join_name(name, "bias"), 1, out, bias_init);
}

template <class T>
const Matrix<T>& Linear<T>::forward(ParamsView<T> params, const Matrix<T>& x, Workspace& ws) const {
  DANCERL_NN_CHECK(x.cols() == in_, "Linear input width");
  ws.x = &x;
  ws.y.resize(x.rows(), out_);
  apply(params, x, ws.y);
  return ws.y;
}

template <class T>
const Matrix<T>& Linear<T>::backward(ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                                     GradsView<T> grads, bool input_gradient) const {
  DANCERL_NN_CHECK(ws.x != nullptr && dy.rows() == ws.x->rows() && dy.cols() == out_,
                   "Linear backward shape (forward not run?)");
  // dW += dy^T x  (out x in)
  gemm<T>(T(1), dy, Op::transpose, *ws.x, Op::none, T(1), view(grads, weight_));
  if (!bias_.empty()) add_column_sums<T>(dy, row_view(grads, bias_));
  if (input_gradient) {
    ws.dx.resize(dy.rows(), in_);
    gemm<T>(T(1), dy, Op::none, view(params, weight_), Op::none, T(0), ws.dx);  // dy W
  } else {
    ws.dx.resize(0, in_);
  }
  return ws.dx;
}

template class Linear<float>;
template class Linear<double>;

}  // namespace dancerl::nn
