#pragma once
// Linear layer y = x W^T + b, PyTorch's nn.Linear (W is (out x in)).
//
// The module pattern of core/nn, shared by every layer:
//   - the module object holds only shapes and ParamSpans; it is const and shared by threads;
//   - each thread owns a Workspace with the outputs and everything backward needs;
//   - forward(params, x, ..., ws) returns a reference to the output inside ws;
//   - backward(params, dy, ws, grads) accumulates (+=) parameter gradients into grads and
//     returns the input gradient inside ws.
// forward remembers where its input is (a pointer, not a copy): the input must stay alive
// and unchanged until backward. Inputs are therefore taken as lvalue Matrix references
// (module outputs live in workspaces, so this holds when modules are chained); passing a
// temporary does not compile.

#include <string>

#include "core/nn/gemm.hpp"
#include "core/nn/param_layout.hpp"
#include "core/nn/tensor.hpp"

namespace dancerl::nn {

template <class T>
class Linear {
 public:
  struct Workspace {
    const Matrix<T>* x = nullptr;  // (rows x in) forward's input
    Matrix<T> y;                   // (rows x out)
    Matrix<T> dx;                  // (rows x in)
  };

  Linear() = default;
  // Registers "<name>.weight" (out x in) and, with bias, "<name>.bias" (1 x out), both
  // initialized as PyTorch does: U(-1/sqrt(in), 1/sqrt(in)).
  Linear(ParamLayout& layout, const std::string& name, Index in, Index out, bool bias = true);
  // The same with explicit initializers (nn.MultiheadAttention's projections, zero biases).
  Linear(ParamLayout& layout, const std::string& name, Index in, Index out, InitSpec weight_init,
         InitSpec bias_init);

  const Matrix<T>& forward(ParamsView<T> params, const Matrix<T>& x, Workspace& ws) const;
  const Matrix<T>& forward(ParamsView<T> params, Matrix<T>&& x, Workspace& ws) const = delete;

  // With input_gradient = false the product for dx is skipped (a first layer) and the
  // returned matrix is empty.
  const Matrix<T>& backward(ParamsView<T> params, const Matrix<T>& dy, Workspace& ws,
                            GradsView<T> grads, bool input_gradient = true) const;

  // y = x W^T + b without a workspace (inference, or callers that keep their own buffers).
  void apply(ParamsView<T> params, const ConstMatrixRef<T>& x, MatrixRef<T> y) const {
    // With a bias, start from the broadcast bias and accumulate the product (beta = 1).
    if (bias_.empty()) {
      gemm<T>(T(1), x, Op::none, view(params, weight_), Op::transpose, T(0), y);
    } else {
      y.rowwise() = row_view(params, bias_);
      gemm<T>(T(1), x, Op::none, view(params, weight_), Op::transpose, T(1), y);
    }
  }

  Index in() const { return in_; }
  Index out() const { return out_; }
  const ParamSpan& weight() const { return weight_; }
  const ParamSpan& bias() const { return bias_; }

 private:
  Index in_ = 0;
  Index out_ = 0;
  ParamSpan weight_;
  ParamSpan bias_;
};

}  // namespace dancerl::nn
