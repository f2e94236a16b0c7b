#include "core/policy/acting_policy.hpp"

#include <string>

namespace dancerl::policy {

std::unique_ptr<const SingleRowMean> SingleRowMean::make(const control::PolicyConfig& config,
                                                         const nn::ParamLayout& layout) {
  auto out = std::unique_ptr<SingleRowMean>(new SingleRowMean);
  const size_t layers = config.hidden.size() + 1;
  for (size_t k = 0; k < layers; ++k) {
    const std::string name = "mu." + std::to_string(2 * k);
    auto w = layout.find(name + ".weight");
    auto b = layout.find(name + ".bias");
    if (!w || !b || b->size() != w->rows) return nullptr;
    out->weights_.push_back(*w);
    out->biases_.push_back(*b);
  }
  out->activation_ = config.activation;
  return out;
}

Matrix<float> SingleRowMean::operator()(nn::ParamsView<float> params,
                                        const Matrix<float>& x) const {
  Matrix<float> h = x.transpose(), z;  // (width x 1)
  for (size_t k = 0; k < weights_.size(); ++k) {
    const auto w = nn::view(params, weights_[k]);
    const auto b = nn::row_view(params, biases_[k]);
    z = w * h + b.transpose();
    if (k + 1 < weights_.size())
      control::activation_apply(activation_, z, h);  // the network's own hidden activation
    else
      h = std::move(z);
  }
  return h.transpose();
}

ActingPolicy::ActingPolicy(control::PolicyModel m)
    : model(std::move(m)),
      network(model.config),
      single(SingleRowMean::make(model.config, network.layout())) {}

Matrix<float> ActingPolicy::mean_of_one(const Matrix<float>& normalized,
                                        control::GaussianPolicy<float>::Workspace& ws) const {
  const std::span<const float> params(model.params);
  if (single) return (*single)(params, normalized);
  return network.mean(params, normalized, ws);
}

}  // namespace dancerl::policy
