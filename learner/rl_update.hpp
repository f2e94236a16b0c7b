#pragma once
// The learner's policy-gradient step (the paper's eq. 4; DDPO without importance ratios,
// since every sample comes from the current weights):
//   J = (1/B) sum_s A_s sum_k log p_theta(x_{k+1,s} | x_{k,s}, c_s),
//   A_s = alpha A_imit,s + beta A_anti,s (+ gamma A_FGD,s)   (per-track normalized, advantage.hpp)
// The gradient of J over every denoising step of every sample is accumulated, then one
// clipped AdamW step on L = -J. Beyond the paper, `skip_final_steps` leaves a chain's last
// steps out of the sum over k (LearnerOptions::skip_final_steps says why). A sample whose actor
// sent its score gradient (sum_k d log p_k / d theta, back-propagated while sampling) adds A_s
// times it; the others are replayed in chunks (one ParallelDenoiser batch of `chunk` chains)
// to bound memory.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/diffusion/sampler.hpp"
#include "core/nn/optimizer.hpp"
#include "core/nn/thread_pool.hpp"

namespace dancerl::learner {

using nn::Index;
using nn::Matrix;

// One accepted trajectory as the update needs it.
struct Sample {
  std::string track_id;
  std::vector<Matrix<float>> latents;      // (K+1) of (F x 151): x_T .. x_0
  std::vector<double> log_probs;           // (K) as the actor recorded them
  std::vector<Matrix<float>> mean_shifts;  // (K) of (F x 151): its guidance's, or empty
  Matrix<float> music;                     // (F x 35) the model's input (normalized)
  // sum_k d log p_k / d theta over the steps the gradient sums, as the actor back-propagated
  // it while sampling (Sampler's score_gradient), or empty: the chain is replayed.
  std::vector<float> score_gradient;
  double r_imit = 0;
  double r_anti = 0;
};

struct UpdateConfig {
  nn::AdamConfig adam{.learning_rate = 1e-5, .weight_decay = 0.0, .decoupled_weight_decay = true};
  double max_grad_norm = 1.0;  // <= 0: no clipping
  // Chains replayed together: a chunk of c chains is a batch of 2c sequences (both guidance
  // passes), c per worker on 2 threads. 2 keeps a worker's step (its activations and
  // attention weights, ~10 MB) in cache: 12-14 % less CPU time than 8 in 10-step runs of
  // bench/learner_gradient (small preset), and 224 against 510 MB peak for 8 samples.
  int chunk = 2;
  int skip_final_steps = 0;  // the sum over k stops this many steps before x_0 (0: the paper's)
  // Samples with a score gradient that the step replays as well, to check the actors' (GradientChecks).
  int verify = 0;
};

// Whether `skip_final_steps` leaves a step of a `ddim_steps` chain in the gradient (0 ..
// ddim_steps - 1), as a message naming the option: what the learner and `launch local` check
// before they start.
Status check_skip_final_steps(int skip_final_steps, int ddim_steps);

// The actors' score gradients against the learner's replay. `verify` of them (the first in
// the batch's order) are replayed alone and compared: the largest difference over the largest
// magnitude of the replayed gradient, and each step's log p against the recorded. Beyond
// kScoreGradientTolerance or kLogProbTolerance (other threads and batch shapes move float
// rounding far less) the actors' gradients are not used: every chain is replayed.
inline constexpr double kScoreGradientTolerance = 1e-2;
inline constexpr double kLogProbTolerance = 1e-3;
struct GradientChecks {
  int verify = 0;                    // in: how many to compare
  int verified = 0;                  // compared
  int replayed = 0;                  // replayed besides them (no gradient, or after a mismatch)
  double score_gradient_diff = 0;    // worst relative difference of those compared (NaN: none)
  bool mismatch = false;             // a compared one differed: the batch was replayed
};

struct UpdateReport {
  double objective = 0;          // J before the step
  double grad_norm = 0;          // of dL/dtheta, before clipping
  double max_log_prob_diff = 0;  // |recomputed - recorded| log p, worst step of those replayed
  GradientChecks checks;         // of the actors' score gradients
  bool skipped = false;          // non-finite gradient or objective: parameters unchanged
};

// advantages[s] is A_s of samples[s]. Updates params and adam in place unless skipped.
UpdateReport policy_gradient_step(const diffusion::Denoiser<float>& model,
                                  const diffusion::SamplerConfig& sampler_config,
                                  nn::ThreadPool& pool, const UpdateConfig& config,
                                  std::span<const Sample> samples,
                                  std::span<const double> advantages, nn::Buffer<float>& params,
                                  nn::AdamState<float>& adam);

// The gradient dJ/dtheta alone (grads is overwritten), and J (over the steps summed); what
// the step above uses (T = float). A sample with a score gradient adds A_s times it and its
// recorded log-probabilities to J; the others are replayed. T = double replays the same float
// chains in double (the reference tests).
template <class T>
double policy_gradient(const diffusion::Denoiser<T>& model,
                       const diffusion::SamplerConfig& sampler_config, nn::ThreadPool& pool,
                       int chunk, std::span<const Sample> samples,
                       std::span<const double> advantages, std::span<const T> params,
                       nn::Buffer<T>& grads, double* max_log_prob_diff = nullptr,
                       int skip_final_steps = 0, GradientChecks* checks = nullptr);

}  // namespace dancerl::learner
