#pragma once
// DDIM sampling with eta > 0 and classifier-free guidance, recording the chain the RL
// fine-tuning needs (docs/method.md "DDIM step log-probability"; DDPO), and the gradient of
// the chain's log-probability with respect to the denoiser's parameters.
//
// Step k goes from t = grid[k] to t_prev = grid[k+1] (ddim_timesteps: 999 -> ... -> 0):
//   u = denoiser(x_t, t, null music),  c = denoiser(x_t, t, music)
//   x0 = clamp(u + w (c - u), -1, 1)                       (EDGE's guided_forward, w = 2)
//   mean = c_x0 x0 + c_xt x_t,  x_prev = mean + sigma z    (ddim_step.hpp)
//   log p_k = mean over the sequence's F*151 values of the Gaussian log-density
// Both passes run as one batch of 2S sequences (the conditional ones first) on the
// ParallelDenoiser, a dance's two on one worker (they share the first layer's computation),
// so S dances keep up to S workers busy; the music encoder runs once per chain. Noise is counter-based from the seed (x_T: stream 1, z of step k: stream
// 2 + k), so a chain depends only on (params, music, seed, config) and the thread count.
//
// log_prob_gradient recomputes each step's forward pass on the recorded latents (inference
// mode: no dropout), so with the same thread count the recomputed log-probabilities equal the
// recorded ones exactly, and back-propagates advantage * d log p through the mean, the clamp
// (gradient 1 where -1 <= pre-clamp <= 1, as torch.clamp) and both passes (w for the
// conditional, 1 - w for the unconditional one). x_prev is data.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "core/common/error.hpp"
#include "core/diffusion/ddim_step.hpp"
#include "core/diffusion/parallel_denoiser.hpp"
#include "core/diffusion/schedule.hpp"

namespace dancerl::diffusion {

struct SamplerConfig {
  int steps = 50;          // DDIM steps
  double eta = 1.0;        // 0: deterministic DDIM (no log-probability); EDGE samples with 1
  double guidance = 2.0;   // w; 1 runs the conditional pass only
  int train_steps = 1000;  // T of the schedule the model was trained with
  bool clamp = true;       // x0_hat to [-1, 1] (EDGE's clip_denoised)
  bool operator==(const SamplerConfig&) const = default;
};

// Whether a sampler can be built with `config` (1 <= steps < train_steps, 0 <= eta <= 1,
// 0 <= guidance <= kMaxGuidance), as a message naming the bad value: what a command checks
// before it builds one (the constructor aborts on the steps and a negative eta, as on any
// broken invariant).
inline constexpr double kMaxGuidance = 100.0;
Status check_sampler_config(const SamplerConfig& config);

template <class T>
struct SampleOptions {
  // Called on x_prev (S*F x 151) after step k (0-based) drew it and before its log-prob is
  // taken (long dances copy window overlaps here); the chain records the modified latent.
  std::function<void(int step, Matrix<T>& x_prev)> after_step;
  // false keeps only x_T and x_0 in Chain::latents (long dances: the chain of a 3-minute
  // dance would be hundreds of MB); such a chain cannot be replayed.
  bool record_latents = true;
  // Guidance of the prediction (foot_guidance.hpp): given step k's clamped x0 (S*F x 151),
  // writes the prediction's step dx0 (same shape). The mean becomes mean + c_x0 dx0 (the DDIM
  // mean of x0 + dx0), x_prev is drawn around it and its log-probability taken under it; the
  // shift is kept in Chain::mean_shifts (with record_latents) so the chain replays exactly,
  // and Chain::x0_hat is the last step's x0 + dx0.
  std::function<void(int step, const Matrix<T>& x0, Matrix<T>& dx0)> guide;
  // A buffer of Denoiser::parameter_count() values (empty: none): score_gradient += sum_s sum_k
  // d log p_k,s / d params over steps 0 .. score_steps - 1, back-propagated from each step's
  // own forward pass as soon as the step is drawn. It is log_prob_gradient's sum for
  // advantages 1 and StepRange{0, score_steps} without the replay's forward passes: a
  // learner weights each sample's by its advantage (eq. 4 is linear in them).
  nn::GradsView<T> score_gradient;
  int score_steps = 0;
};

// Steps begin .. end - 1 of a chain (end -1: to its last step). The learner's gradient may
// leave out a chain's last steps (LearnerOptions::skip_final_steps): there sigma is tiny
// and d log p / d x0 = c_x0 z / sigma is mostly noise.
struct StepRange {
  int begin = 0;
  int end = -1;
};

template <class T>
struct Chain {
  Index sequences = 0;
  Index frames = 0;
  std::vector<int> timesteps;      // (steps + 1): latents[k] is the latent at timesteps[k]
  std::vector<Matrix<T>> latents;  // (steps + 1) of (S*F x 151): x_T .. x_0 (only x_T, x_0
                                   // without SampleOptions::record_latents)
  std::vector<double> log_probs;   // (steps * S): log p(latents[k+1] | latents[k]) of
                                   // sequence s at [k * S + s]; empty when eta = 0
  Matrix<T> x0_hat;                // (S*F x 151) the last step's clamped guided prediction
                                   // (plus SampleOptions::guide's step when guided)
  // (steps) of (S*F x 151): c_x0 dx0 that SampleOptions::guide added to step k's mean, or
  // empty (no guidance). Replaying a chain adds them to the recomputed means: the policy of
  // a guided chain is N(mean_theta(x_t) + shift_k, sigma_k^2 I), the shift being data.
  std::vector<Matrix<T>> mean_shifts;

  int steps() const { return static_cast<int>(timesteps.size()) - 1; }
  double log_prob(int step, Index sequence) const {
    return log_probs[static_cast<size_t>(step * sequences + sequence)];
  }
  const Matrix<T>& sample() const { return latents.back(); }  // x_0, (S*F x 151)
};

template <class T>
class Sampler {
 public:
  // The denoiser and the pool must outlive the sampler.
  Sampler(const Denoiser<T>& denoiser, nn::ThreadPool& pool, const SamplerConfig& config = {});

  const SamplerConfig& config() const { return config_; }
  const Denoiser<T>& denoiser() const { return denoiser_; }

  // music (S*F x 35) -> a chain of S dances.
  Chain<T> sample(nn::ParamsView<T> params, const Matrix<T>& music, uint64_t seed,
                  const SampleOptions<T>& options = {});

  // The log-probabilities of a recorded chain under params (steps * S, as Chain::log_probs).
  std::vector<double> log_probs(nn::ParamsView<T> params, const Chain<T>& chain,
                                const Matrix<T>& music);

  // grads += sum_s advantages[s] * sum_k d log p_k,s / d params, k in `steps` (a gradient
  // of the objective to maximize: a learner minimizing -A log p negates). Returns the
  // recomputed log-probabilities of those steps (their count * S, ordered as
  // Chain::log_probs); only those steps are replayed.
  std::vector<double> log_prob_gradient(nn::ParamsView<T> params, const Chain<T>& chain,
                                        const Matrix<T>& music, std::span<const double> advantages,
                                        nn::GradsView<T> grads, StepRange steps = {});

 private:
  // The guided batch's music (passes * S sequences) and the pre-clamp guided x0 of x_t.
  void encode(nn::ParamsView<T> params, const Matrix<T>& music);
  const Matrix<T>& guided_prediction(nn::ParamsView<T> params, const Matrix<T>& x_t, int t);
  // x0_ = clamp(pre_), mean_ from x_t; log p per sequence of x_prev appended to out.
  void step_mean(const DdimCoefficients& c, const Matrix<T>& x_t);
  void append_log_probs(const DdimCoefficients& c, const Matrix<T>& x_prev,
                        std::vector<double>& out) const;
  // The worker gradients += advantages[s] * d log p_s / d params of the step whose forward
  // pass and mean (with any mean shift) are the current ones, x_prev the step's draw.
  void backward_step(nn::ParamsView<T> params, const DdimCoefficients& c, const Matrix<T>& x_prev,
                     std::span<const double> advantages);
  // Back-propagates the music encoder's share and adds the reduced worker gradients to grads.
  void finish_gradient(nn::ParamsView<T> params, nn::GradsView<T> grads);
  std::vector<double> replay(nn::ParamsView<T> params, const Chain<T>& chain,
                             const Matrix<T>& music, std::span<const double> advantages,
                             nn::GradsView<T>* grads, StepRange steps);

  const Denoiser<T>& denoiser_;
  SamplerConfig config_;
  NoiseSchedule schedule_;
  std::vector<int> grid_;
  int passes_ = 2;  // 1 when guidance == 1
  ParallelDenoiser<T> runner_;
  Index sequences_ = 0;
  Matrix<T> music_batch_;      // (passes*S*F x 35)
  std::vector<uint8_t> keep_;  // (passes*S)
  std::vector<int> batch_t_;   // (passes*S)
  Matrix<T> pre_;              // (S*F x 151) guided, before the clamp
  Matrix<T> x0_;               // (S*F x 151) clamped
  Matrix<T> mean_;             // (S*F x 151)
  Matrix<T> d_x0_;             // (S*F x 151)
  Matrix<T> guide_step_;       // (S*F x 151) SampleOptions::guide's dx0
  Matrix<T> d_batch_;          // (passes*S*F x 151)
  nn::WorkerGradients<T> worker_grads_;
  nn::Buffer<T> reduced_;
};

}  // namespace dancerl::diffusion
