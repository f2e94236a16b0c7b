#pragma once
// The policy a version carries, ready to act on one observation at a time: the model, its
// network, and the network's mean for a single row as matrix-vector products.
#include <memory>
#include <vector>

#include "core/control/mlp.hpp"
#include "core/control/policy.hpp"
#include "core/control/policy_file.hpp"
#include "core/nn/tensor.hpp"

namespace dancerl::policy {

using nn::Index;
using nn::Matrix;

// The policy's mean for one observation, layer by layer as matrix-vector products
// (z_k = W_k h_k + b_k, h_{k+1} = f(z_k); W_k (out x in) as PyTorch's Linear stores it). The
// network's forward is a matrix product over rows; with one row OpenBLAS's sgemm copies
// (packs) every weight matrix on every call, which took a third of a clip's scoring time;
// a product with a vector reads each weight once. Same parameters, same function; only the
// order of the float sums differs from the network's forward.
class SingleRowMean {
 public:
  // Null when the layout does not hold the "mu.<2k>.weight" / ".bias" tensors of an Mlp.
  static std::unique_ptr<const SingleRowMean> make(const control::PolicyConfig& config,
                                                   const nn::ParamLayout& layout);

  // (1 x A) the mean action of the normalized observation x (1 x O).
  Matrix<float> operator()(nn::ParamsView<float> params, const Matrix<float>& x) const;

 private:
  std::vector<nn::ParamSpan> weights_, biases_;
  control::MlpActivation activation_ = control::MlpActivation::relu;
};

struct ActingPolicy {
  control::PolicyModel model;
  control::GaussianPolicy<float> network;
  std::shared_ptr<const SingleRowMean> single;  // null: the network's forward
  explicit ActingPolicy(control::PolicyModel m);

  // (1 x A) the mean action of one normalized observation (1 x O).
  Matrix<float> mean_of_one(const Matrix<float>& normalized,
                            control::GaussianPolicy<float>::Workspace& ws) const;
};

}  // namespace dancerl::policy
