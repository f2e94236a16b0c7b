#include "learner/rl_update.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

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
                       double* max_log_prob_diff, int skip_final_steps, GradientChecks* checks) {
  grads.assign(static_cast<size_t>(model.parameter_count()), T(0));
  if (checks != nullptr) *checks = GradientChecks{.verify = checks->verify};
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

  // Replays the chains of samples[which] (one batch) with their advantages into `into`: J's
  // terms from the recomputed log-probabilities, and each step's difference from the recorded.
  auto replay_into = [&](std::span<const size_t> which, std::span<const double> chain_advantages,
                         nn::Buffer<T>& into) {
    const auto s_count = static_cast<Index>(which.size());
    diffusion::Chain<T> chain;
    chain.sequences = s_count;
    chain.frames = frames;
    chain.timesteps = grid;
    chain.latents.assign(steps + 1, Matrix<T>(s_count * frames, model.config().motion_channels));
    chain.log_probs.assign(steps * static_cast<size_t>(s_count), 0.0);
    // A guided sample's chain replays with its mean shifts (the others' are 0).
    const bool guided = std::any_of(which.begin(), which.end(),
                                    [&](size_t i) { return !samples[i].mean_shifts.empty(); });
    if (guided)
      chain.mean_shifts.assign(steps,
                               Matrix<T>::Zero(s_count * frames, model.config().motion_channels));
    Matrix<T> music(s_count * frames, model.config().music_channels);
    for (size_t r = 0; r < which.size(); ++r) {
      const Sample& s = samples[which[r]];
      const auto row = static_cast<Index>(r) * frames;
      for (size_t k = 0; k <= steps; ++k)
        chain.latents[k].middleRows(row, frames) = s.latents[k].template cast<T>();
      for (size_t k = 0; k < steps; ++k)
        chain.log_probs[k * static_cast<size_t>(s_count) + r] = s.log_probs[k];
      for (size_t k = 0; k < s.mean_shifts.size() && guided; ++k)
        chain.mean_shifts[k].middleRows(row, frames) = s.mean_shifts[k].template cast<T>();
      music.middleRows(row, frames) = s.music.template cast<T>();
    }
    const std::vector<double> recomputed =
        sampler.log_prob_gradient(params, chain, music, chain_advantages, into,
                                  {.begin = 0, .end = static_cast<int>(summed)});
    double terms = 0, off = 0;
    for (size_t k = 0; k < summed; ++k)
      for (Index s = 0; s < s_count; ++s) {
        const size_t at = k * static_cast<size_t>(s_count) + static_cast<size_t>(s);
        terms += chain_advantages[static_cast<size_t>(s)] * recomputed[at];
        off = std::max(off, std::abs(recomputed[at] - chain.log_probs[at]));
      }
    return std::pair{terms, off};
  };

  // grads += a * g (g of T or of float, the actor's).
  auto add_weighted = [&grads](double a, const auto& g) {
    const auto w = static_cast<T>(a);
    for (size_t j = 0; j < grads.size(); ++j) grads[j] += w * static_cast<T>(g[j]);
  };

  std::vector<size_t> replay, with_gradient;
  for (size_t i = 0; i < n; ++i) {
    if (samples[i].score_gradient.empty()) {
      replay.push_back(i);
    } else {
      DANCERL_NN_CHECK(samples[i].score_gradient.size() == grads.size(), "score gradient size");
      with_gradient.push_back(i);
    }
  }
  // The checks: the first `verify` samples with a score gradient are replayed alone for
  // advantage 1 and their gradient compared with the actor's; the replay's stands in for it.
  const size_t verify =
      std::min(with_gradient.size(), static_cast<size_t>(checks == nullptr ? 0 : checks->verify));
  double gradient_diff = 0;
  nn::Buffer<T> alone;
  for (size_t v = 0; v < verify; ++v) {
    const size_t i = with_gradient[v];
    alone.assign(grads.size(), T(0));
    const double one = 1.0;
    const auto [terms, off] =
        replay_into(std::span<const size_t>(&i, 1), std::span<const double>(&one, 1), alone);
    double scale = 0, diff = 0;
    for (size_t j = 0; j < alone.size(); ++j) {
      scale = std::max(scale, std::abs(static_cast<double>(alone[j])));
      diff = std::max(diff, std::abs(static_cast<double>(alone[j]) -
                                     static_cast<double>(samples[i].score_gradient[j])));
    }
    gradient_diff = std::max(gradient_diff, scale > 0 ? diff / scale : diff);
    worst = std::max(worst, off);
    add_weighted(advantages[i], alone);
    objective += advantages[i] * terms;
  }
  const bool mismatch =
      verify > 0 && !(gradient_diff <= kScoreGradientTolerance && worst <= kLogProbTolerance);
  // The rest: A_s times the actor's score gradient, J from the recorded log-probabilities; or,
  // after a mismatch, replayed like the samples without one.
  for (size_t v = verify; v < with_gradient.size(); ++v) {
    const size_t i = with_gradient[v];
    if (mismatch) {
      replay.push_back(i);
      continue;
    }
    add_weighted(advantages[i], samples[i].score_gradient);
    for (size_t k = 0; k < summed; ++k) objective += advantages[i] * samples[i].log_probs[k];
  }
  std::sort(replay.begin(), replay.end());
  if (checks != nullptr) {
    checks->replayed = static_cast<int>(replay.size());
    checks->verified = static_cast<int>(verify);
    checks->score_gradient_diff = verify > 0 ? gradient_diff : std::nan("");
    checks->mismatch = mismatch;
  }
  const size_t per = static_cast<size_t>(std::max(1, chunk));
  std::vector<double> chunk_advantages;
  for (size_t begin = 0; begin < replay.size(); begin += per) {
    const size_t end = std::min(replay.size(), begin + per);
    chunk_advantages.clear();
    for (size_t r = begin; r < end; ++r) chunk_advantages.push_back(advantages[replay[r]]);
    const auto [terms, off] = replay_into(
        std::span<const size_t>(replay.data() + begin, end - begin), chunk_advantages, grads);
    objective += terms;
    worst = std::max(worst, off);
  }
  const auto scale = static_cast<T>(1.0 / static_cast<double>(n));
  for (T& g : grads) g *= scale;
  if (max_log_prob_diff != nullptr) *max_log_prob_diff = worst;
  return objective / static_cast<double>(n);
}

template double policy_gradient<float>(const diffusion::Denoiser<float>&, const diffusion::SamplerConfig&,
                                       nn::ThreadPool&, int, std::span<const Sample>,
                                       std::span<const double>, std::span<const float>,
                                       nn::Buffer<float>&, double*, int, GradientChecks*);
template double policy_gradient<double>(const diffusion::Denoiser<double>&, const diffusion::SamplerConfig&,
                                        nn::ThreadPool&, int, std::span<const Sample>,
                                        std::span<const double>, std::span<const double>,
                                        nn::Buffer<double>&, double*, int, GradientChecks*);

UpdateReport policy_gradient_step(const diffusion::Denoiser<float>& model,
                                  const diffusion::SamplerConfig& sampler_config,
                                  nn::ThreadPool& pool, const UpdateConfig& config,
                                  std::span<const Sample> samples,
                                  std::span<const double> advantages, nn::Buffer<float>& params,
                                  nn::AdamState<float>& adam) {
  UpdateReport report;
  report.checks.verify = config.verify;
  nn::Buffer<float> grads;
  report.objective = policy_gradient<float>(model, sampler_config, pool, config.chunk, samples,
                                     advantages, std::span<const float>(params), grads,
                                     &report.max_log_prob_diff, config.skip_final_steps,
                                     &report.checks);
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
