#pragma once
// Helpers shared by the core/diffusion tests: a tiny denoiser with small frame counts,
// parameters near their trained scale, and a finite-difference check that samples a few
// elements of every parameter tensor (the whole model is too large to perturb every
// element of in a unit test).

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <string>

#include "core/diffusion/denoiser.hpp"
#include "core/diffusion/sampler.hpp"
#include "core/motion/edge_frame.hpp"
#include "core/motion/normalizer.hpp"
#include "core/nn/random.hpp"
#include "tests/nn/gradient_check.hpp"

namespace dancerl::diffusion::testing {

using nn::Buffer;
using nn::testing::Md;
using nn::testing::Mf;
using nn::testing::random_matrix;

// The tiny preset on `frames`-frame sequences.
inline DenoiserConfig tiny_config(Index frames, double dropout = 0.0) {
  DenoiserConfig config = DenoiserConfig::tiny();
  config.frames = frames;
  config.dropout = dropout;
  return config;
}

// The layout's own initialization plus N(0, jitter^2) on every element, so that tensors
// initialized to zero (biases, LayerNorm shifts) also take generic values.
template <class T>
Buffer<T> jittered_params(const nn::ParamLayout& layout, uint64_t seed, double jitter = 0.05) {
  Buffer<T> params = layout.zeros<T>();
  layout.initialize(std::span<T>(params), seed);
  for (const nn::ParamEntry& entry : layout.entries()) {
    for (Index i = 0; i < entry.span.size(); ++i) {
      const auto k = static_cast<size_t>(entry.span.offset + i);
      params[k] += static_cast<T>(jitter * nn::standard_normal(seed + 1, 99, k));
    }
  }
  return params;
}

struct TensorCheck {
  std::string name;
  double error = 0;    // max |analytic - numeric| / scale over the sampled elements
  double largest = 0;  // max |numeric| over the sampled elements
};

// Central differences of loss() for `per_tensor` elements of every tensor of the layout
// (spread evenly over the tensor, always including its first and last), compared with
// `analytic`. The scale of a tensor's error is max(its largest sampled |numeric|,
// floor_fraction * the largest |numeric| of the whole model), so a tensor whose sampled
// gradient is ~0 is held to an absolute bound instead of a meaningless relative one.
// Returns the worst tensor; EXPECTs every tensor within `tolerance`.
inline TensorCheck check_sampled_gradient(const nn::ParamLayout& layout, Buffer<double>& params,
                                          const Buffer<double>& analytic,
                                          const std::function<double()>& loss, Index per_tensor,
                                          double tolerance, double step = 1e-5,
                                          double floor_fraction = 1e-3) {
  std::vector<TensorCheck> checks;
  std::vector<std::vector<std::pair<size_t, double>>> numeric;
  double global_largest = 0;
  for (const nn::ParamEntry& entry : layout.entries()) {
    TensorCheck check{entry.name};
    std::vector<std::pair<size_t, double>> samples;
    const Index n = entry.span.size();
    const Index count = std::min(n, per_tensor);
    for (Index k = 0; k < count; ++k) {
      const Index i = count == 1 ? 0 : k * (n - 1) / (count - 1);
      const auto index = static_cast<size_t>(entry.span.offset + i);
      const double saved = params[index];
      params[index] = saved + step;
      const double plus = loss();
      params[index] = saved - step;
      const double minus = loss();
      params[index] = saved;
      const double g = (plus - minus) / (2 * step);
      samples.emplace_back(index, g);
      check.largest = std::max(check.largest, std::abs(g));
    }
    global_largest = std::max(global_largest, check.largest);
    checks.push_back(check);
    numeric.push_back(std::move(samples));
  }
  EXPECT_GT(global_largest, 1e-6) << "the numeric gradient is ~0: the check proves nothing";
  TensorCheck worst;
  for (size_t t = 0; t < checks.size(); ++t) {
    const double scale = std::max(checks[t].largest, floor_fraction * global_largest);
    for (const auto& [index, g] : numeric[t])
      checks[t].error = std::max(checks[t].error, std::abs(analytic[index] - g) / scale);
    EXPECT_LE(checks[t].error, tolerance)
        << checks[t].name << " (max |g| " << checks[t].largest << ")";
    if (checks[t].error >= worst.error) worst = checks[t];
  }
  return worst;
}

// Sampler::log_prob_gradient of J = sum_i A_(i % S) log p_i (the recorded chain replayed,
// its mean shifts included) against central differences of J, `per_tensor` entries of each
// tensor; prints and returns the worst.
inline TensorCheck check_chain_gradient(Sampler<double>& sampler, const nn::ParamLayout& layout,
                                        Buffer<double>& params, const Chain<double>& chain,
                                        const Md& music, const std::vector<double>& advantages) {
  auto objective = [&] {
    const std::vector<double> lp = sampler.log_probs(params, chain, music);
    double j = 0;
    for (size_t i = 0; i < lp.size(); ++i) j += advantages[i % advantages.size()] * lp[i];
    return j;
  };
  Buffer<double> grads = layout.zeros<double>();
  sampler.log_prob_gradient(params, chain, music, advantages, grads);
  const auto worst = check_sampled_gradient(layout, params, grads, objective, /*per_tensor=*/4,
                                            /*tolerance=*/1e-5);
  std::printf("  worst tensor %s: relative error %.2e\n", worst.name.c_str(), worst.error);
  return worst;
}

// A smooth synthetic dance of `frames` frames: the pelvis sways and bobs, every joint
// swings about all three axes with its own phase (up to ~0.5 rad), reproducible from seed.
inline motion::Motion synthetic_motion(int frames, uint64_t seed) {
  motion::Motion m;
  m.fps = 30;
  m.root_position.resize(frames, 3);
  m.local_rotation.resize(frames, 3 * motion::kNumJoints);
  auto u = [&](uint64_t k) { return nn::uniform01(nn::random_bits(seed, 5, k)); };
  const double w = 0.15 + 0.1 * u(0);
  for (int f = 0; f < frames; ++f) {
    m.root_position(f, 0) = 0.3 * std::sin(w * f + 6 * u(1));
    m.root_position(f, 1) = 0.2 * std::cos(0.7 * w * f + 6 * u(2));
    m.root_position(f, 2) = 0.9 + 0.05 * std::sin(2 * w * f);
    for (Index c = 0; c < 3 * motion::kNumJoints; ++c) {
      const auto k = static_cast<uint64_t>(10 + 3 * c);
      m.local_rotation(f, c) = 0.5 * u(k) * std::sin((0.5 + u(k + 1)) * w * f + 6 * u(k + 2));
    }
  }
  return m;
}

// EDGE frames (frames x 151) of synthetic_motion, in double, on the default skeleton.
inline motion::RowMatrixXd synthetic_frames(int frames, uint64_t seed) {
  return motion::encode(synthetic_motion(frames, seed), motion::make_skeleton());
}

// A normalizer fitted on a few synthetic clips, with the contact channels' range forced to
// [0, 1] (a short synthetic clip may never touch or never leave the ground).
inline motion::MinMaxNormalizer synthetic_normalizer() {
  std::vector<motion::RowMatrixXd> clips;
  for (uint64_t s = 0; s < 4; ++s) clips.push_back(synthetic_frames(40, 100 + s));
  const motion::MinMaxNormalizer fitted = motion::MinMaxNormalizer::fit(clips).value();
  Eigen::VectorXd lo = fitted.min(), hi = fitted.max();
  lo.head(4).setZero();
  hi.head(4).setOnes();
  return motion::MinMaxNormalizer(lo, hi);
}

// max |a - b| / max |b| over two equally sized containers (anything with data() and
// size(): Eigen matrices, buffers).
template <class A, class B>
double relative_difference(const A& a, const B& b) {
  EXPECT_EQ(static_cast<Index>(a.size()), static_cast<Index>(b.size()));
  double worst = 0, scale = 0;
  for (Index i = 0; i < static_cast<Index>(b.size()); ++i) {
    const double x = static_cast<double>(a.data()[i]), y = static_cast<double>(b.data()[i]);
    worst = std::max(worst, std::abs(x - y));
    scale = std::max(scale, std::abs(y));
  }
  return scale > 0 ? worst / scale : worst;
}

}  // namespace dancerl::diffusion::testing
