#include "learner/rl_update.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/diffusion/schedule.hpp"

namespace dancerl::learner {

Status check_skip_final_steps(int skip_final_steps, int ddim_steps) {
  if (skip_final_steps < 0 || skip_final_steps >= ddim_steps)
    return fail("--skip-final-steps must lie in 0 .. --ddim-steps - 1 (" + std::to_string(ddim_steps - 1) + "), got " +
                std::to_string(skip_final_steps));
  return {};
}

template <class T>
double policy_gradient(const diffusion::Denoiser<T>& model,
                       const diffusion::SamplerConfig& sampler_config, nn::ThreadPool& pool,
                       int chunk, std::span<const Sample> samples, std::span<const double> advantages,
                       std::span<const T> params, nn::Buffer<T>& grads,
                       double* max_log_prob_diff, int skip_final_steps, int* replayed) {
  grads.assign(static_cast<size_t>(model.parameter_count()), T(0));
  if (samples.empty()) return 0.0;
  diffusion::Sampler<T> sampler(model, pool, sampler_config);
  const std::vector<int> grid =
      diffusion::ddim_timesteps(sampler_config.train_steps, sampler_config.steps);
  const auto steps = static_cast<size_t>(sampler_config.steps);
  DANCERL_NN_CHECK(0 <= skip_final_steps && skip_final_steps < sampler_config.steps,
                   "skip_final_steps must leave at least one step");
  const auto summed = steps - static_cast<size_t>(skip_final_steps);
  const Index frames = model.config().frames;
  double objective = 0;
  double worst = 0;
  const size_t n = samples.size();
  // The samples whose actor sent their score gradient: A_s times it, J from the recorded
  // log-probabilities; the rest are replayed below.
  std::vector<size_t> replay;
  for (size_t i = 0; i < n; ++i) {
    const Sample& s = samples[i];
    if (s.score_gradient.empty()) {
      replay.push_back(i);
      continue;
    }
    DANCERL_NN_CHECK(s.score_gradient.size() == grads.size(), "score gradient size");
    const auto a = static_cast<T>(advantages[i]);
    for (size_t j = 0; j < grads.size(); ++j) grads[j] += a * static_cast<T>(s.score_gradient[j]);
    for (size_t k = 0; k < summed; ++k) objective += advantages[i] * s.log_probs[k];
  }
  if (replayed != nullptr) *replayed = static_cast<int>(replay.size());
  const size_t per = static_cast<size_t>(std::max(1, chunk));
  for (size_t begin = 0; begin < replay.size(); begin += per) {
    const size_t end = std::min(replay.size(), begin + per);
    const auto s_count = static_cast<Index>(end - begin);
    diffusion::Chain<T> chain;
    chain.sequences = s_count;
    chain.frames = frames;
    chain.timesteps = grid;
    chain.latents.assign(steps + 1, Matrix<T>(s_count * frames, model.config().motion_channels));
    chain.log_probs.assign(steps * static_cast<size_t>(s_count), 0.0);
    // A guided sample's chain replays with its mean shifts (the others' are 0).
    const bool guided = std::any_of(replay.begin() + static_cast<std::ptrdiff_t>(begin),
                                    replay.begin() + static_cast<std::ptrdiff_t>(end),
                                    [&](size_t i) { return !samples[i].mean_shifts.empty(); });
    if (guided)
      chain.mean_shifts.assign(steps,
                               Matrix<T>::Zero(s_count * frames, model.config().motion_channels));
    Matrix<T> music(s_count * frames, model.config().music_channels);
    std::vector<double> chunk_advantages;
    for (size_t r = begin; r < end; ++r) {
      const Sample& s = samples[replay[r]];
      const auto row = static_cast<Index>(r - begin) * frames;
      for (size_t k = 0; k <= steps; ++k)
        chain.latents[k].middleRows(row, frames) = s.latents[k].template cast<T>();
      for (size_t k = 0; k < steps; ++k)
        chain.log_probs[k * static_cast<size_t>(s_count) + (r - begin)] = s.log_probs[k];
      for (size_t k = 0; k < s.mean_shifts.size() && guided; ++k)
        chain.mean_shifts[k].middleRows(row, frames) = s.mean_shifts[k].template cast<T>();
      music.middleRows(row, frames) = s.music.template cast<T>();
      chunk_advantages.push_back(advantages[replay[r]]);
    }
    const std::vector<double> recomputed =
        sampler.log_prob_gradient(params, chain, music, chunk_advantages, grads,
                                  {.begin = 0, .end = static_cast<int>(summed)});
    for (size_t k = 0; k < summed; ++k)
      for (Index s = 0; s < s_count; ++s) {
        const size_t at = k * static_cast<size_t>(s_count) + static_cast<size_t>(s);
        objective += chunk_advantages[static_cast<size_t>(s)] * recomputed[at];
        worst = std::max(worst, std::abs(recomputed[at] - chain.log_probs[at]));
      }
  }
  const auto scale = static_cast<T>(1.0 / static_cast<double>(n));
  for (T& g : grads) g *= scale;
  if (max_log_prob_diff != nullptr) *max_log_prob_diff = worst;
  return objective / static_cast<double>(n);
}

template double policy_gradient<float>(const diffusion::Denoiser<float>&, const diffusion::SamplerConfig&,
                                       nn::ThreadPool&, int, std::span<const Sample>,
                                       std::span<const double>, std::span<const float>,
                                       nn::Buffer<float>&, double*, int, int*);
template double policy_gradient<double>(const diffusion::Denoiser<double>&, const diffusion::SamplerConfig&,
                                        nn::ThreadPool&, int, std::span<const Sample>,
                                        std::span<const double>, std::span<const double>,
                                        nn::Buffer<double>&, double*, int, int*);

UpdateReport policy_gradient_step(const diffusion::Denoiser<float>& model,
                                  const diffusion::SamplerConfig& sampler_config,
                                  nn::ThreadPool& pool, const UpdateConfig& config,
                                  std::span<const Sample> samples,
                                  std::span<const double> advantages, nn::Buffer<float>& params,
                                  nn::AdamState<float>& adam) {
  UpdateReport report;
  nn::Buffer<float> grads;
  report.objective = policy_gradient<float>(model, sampler_config, pool, config.chunk, samples,
                                     advantages, std::span<const float>(params), grads,
                                     &report.max_log_prob_diff, config.skip_final_steps,
                                     &report.replayed);
  for (float& g : grads) g = -g;  // minimize L = -J
  report.grad_norm = config.max_grad_norm > 0 ? nn::clip_grad_norm<float>(grads, config.max_grad_norm)
                                              : nn::global_norm<float>(grads);
  if (!std::isfinite(report.objective) || !std::isfinite(report.grad_norm)) {
    report.skipped = true;
    return report;
  }
  if (adam.m.empty()) adam = nn::AdamState<float>::zeros(model.parameter_count());
  nn::adam_step<float>(config.adam, params, grads, adam);
  return report;
}

}  // namespace dancerl::learner
