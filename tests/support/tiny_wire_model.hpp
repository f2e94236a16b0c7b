#pragma once
// A model the weights topic can carry, for tests of what receives it: the tiny preset with
// every parameter 0.01, a [-1, 1] motion normalizer and `steps` DDIM steps.

#include "core/diffusion/denoiser.hpp"
#include "idl/wire/wire.hpp"

namespace dancerl::testing {

inline wire::WireModel tiny_wire_model(int steps) {
  wire::WireModel model;
  model.config = diffusion::DenoiserConfig::tiny();
  model.motion_normalizer =
      motion::MinMaxNormalizer(Eigen::VectorXd::Constant(model.config.motion_channels, -1.0),
                               Eigen::VectorXd::Constant(model.config.motion_channels, 1.0));
  model.params.assign(
      static_cast<size_t>(diffusion::Denoiser<float>(model.config).parameter_count()), 0.01f);
  model.sampler = {.steps = steps, .eta = 1.0, .guidance = 2.0};
  return model;
}

}  // namespace dancerl::testing
