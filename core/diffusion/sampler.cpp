#include "core/diffusion/sampler.hpp"

#include <cmath>
#include <numbers>
#include <string>
#include <type_traits>

#include "core/common/number.hpp"
#include "core/nn/random.hpp"

namespace dancerl::diffusion {

namespace {

constexpr uint64_t kInitialNoiseStream = 1;
constexpr uint64_t kFirstStepStream = 2;

template <class T>
std::span<const T> span_of(const Matrix<T>& m, Index first_row = 0, Index rows = -1) {
  const Index n = rows < 0 ? m.rows() - first_row : rows;
  return {m.data() + first_row * m.cols(), static_cast<size_t>(n * m.cols())};
}

template <class T>
std::span<T> span_of(Matrix<T>& m, Index first_row = 0, Index rows = -1) {
  const Index n = rows < 0 ? m.rows() - first_row : rows;
  return {m.data() + first_row * m.cols(), static_cast<size_t>(n * m.cols())};
}

template <class T>
void fill_normal(Matrix<T>& m, uint64_t seed, uint64_t stream) {
  for (Index i = 0; i < m.size(); ++i)
    m.data()[i] = static_cast<T>(nn::standard_normal(seed, stream, static_cast<uint64_t>(i)));
}

}  // namespace

Status check_sampler_config(const SamplerConfig& c) {
  if (c.steps < 1 || c.steps >= c.train_steps)
    return fail("DDIM steps must be 1 to " + std::to_string(c.train_steps - 1) + " (the schedule's T = " +
                std::to_string(c.train_steps) + "), got " + std::to_string(c.steps));
  // eta 1 is DDPM's variance (EDGE's); above it the step's noise would exceed what is left
  // of 1 - a_prev. Guidance far beyond EDGE's 2 only overflows the motion (1e308 did).
  if (!(c.eta >= 0 && c.eta <= 1))
    return fail("DDIM eta must be within [0, 1], got " + shortest_number(c.eta));
  if (!(c.guidance >= 0 && c.guidance <= kMaxGuidance))
    return fail("the guidance weight must be within [0, " + std::to_string(static_cast<int>(kMaxGuidance)) +
                "], got " + shortest_number(c.guidance));
  return {};
}

template <class T>
Sampler<T>::Sampler(const Denoiser<T>& denoiser, nn::ThreadPool& pool, const SamplerConfig& config)
    : denoiser_(denoiser),
      config_(config),
      schedule_(cosine_schedule(config.train_steps)),
      grid_(ddim_timesteps(config.train_steps, config.steps)),
      passes_(config.guidance == 1.0 ? 1 : 2),
      runner_(denoiser, pool),
      worker_grads_(pool.size(), denoiser.parameter_count()) {
  DANCERL_NN_CHECK(config.steps >= 1 && config.steps < config.train_steps, "DDIM steps");
  DANCERL_NN_CHECK(config.eta >= 0, "DDIM eta must be >= 0");
}

template <class T>
void Sampler<T>::encode(nn::ParamsView<T> params, const Matrix<T>& music) {
  const Index frames = denoiser_.config().frames;
  DANCERL_NN_CHECK(music.cols() == denoiser_.config().music_channels && music.rows() > 0 &&
                       music.rows() % frames == 0,
                   "sampler: music is not (sequences*frames x music channels)");
  sequences_ = music.rows() / frames;
  music_batch_.resize(passes_ * music.rows(), music.cols());
  keep_.assign(static_cast<size_t>(passes_ * sequences_), 0);
  for (int p = 0; p < passes_; ++p) music_batch_.middleRows(p * music.rows(), music.rows()) = music;
  std::fill(keep_.begin(), keep_.begin() + sequences_, 1);  // the conditional pass comes first
  // The passes share each step's latent and timestep (ParallelDenoiser's copies).
  runner_.encode_music(params, music_batch_, keep_, nn::Pass{}, passes_);
}

template <class T>
const Matrix<T>& Sampler<T>::guided_prediction(nn::ParamsView<T> params, const Matrix<T>& x_t,
                                               int t) {
  const Index rows = x_t.rows();
  batch_t_.assign(static_cast<size_t>(passes_ * sequences_), t);
  const Matrix<T>& y = runner_.denoise(params, x_t, batch_t_, nn::Pass{});
  if (passes_ == 1) {
    pre_ = y;
  } else {
    // EDGE: unc + (conditioned - unc) * guidance_weight
    const auto cond = y.topRows(rows);
    const auto uncond = y.bottomRows(rows);
    pre_ = uncond + static_cast<T>(config_.guidance) * (cond - uncond);
  }
  return pre_;
}

template <class T>
void Sampler<T>::step_mean(const DdimCoefficients& c, const Matrix<T>& x_t) {
  if (config_.clamp) {
    x0_ = pre_.cwiseMax(T(-1)).cwiseMin(T(1));
  } else {
    x0_ = pre_;
  }
  mean_.resize(x_t.rows(), x_t.cols());
  if constexpr (std::is_same_v<T, float>) {
    ddim_mean(c, span_of(x0_), span_of(x_t), span_of(mean_));
  } else {
    mean_ = static_cast<T>(c.c_x0) * x0_ + static_cast<T>(c.c_xt) * x_t;
  }
}

template <class T>
void Sampler<T>::append_log_probs(const DdimCoefficients& c, const Matrix<T>& x_prev,
                                  std::vector<double>& out) const {
  const Index frames = denoiser_.config().frames;
  for (Index s = 0; s < sequences_; ++s) {
    const auto mean = span_of(mean_, s * frames, frames);
    const auto prev = span_of(x_prev, s * frames, frames);
    if constexpr (std::is_same_v<T, float>) {
      out.push_back(ddim_log_prob(c, mean, prev));
    } else {
      double squared = 0;
      for (size_t i = 0; i < mean.size(); ++i) squared += (prev[i] - mean[i]) * (prev[i] - mean[i]);
      out.push_back(-squared / (2 * c.sigma * c.sigma) / static_cast<double>(mean.size()) -
                    std::log(c.sigma) - 0.5 * std::log(2 * std::numbers::pi));
    }
  }
}

template <class T>
Chain<T> Sampler<T>::sample(nn::ParamsView<T> params, const Matrix<T>& music, uint64_t seed,
                            const SampleOptions<T>& options) {
  encode(params, music);
  const Index frames = denoiser_.config().frames;
  const Index channels = denoiser_.config().motion_channels;
  const int scored = options.score_gradient.empty() ? 0 : options.score_steps;
  DANCERL_NN_CHECK(0 <= scored && scored <= config_.steps && (scored == 0 || config_.eta > 0),
                   "score steps must lie in 0 .. steps, with eta > 0");
  DANCERL_NN_CHECK(scored == 0 || static_cast<Index>(options.score_gradient.size()) ==
                                      denoiser_.parameter_count(),
                   "score gradient buffer size");
  const std::vector<double> ones(static_cast<size_t>(sequences_), 1.0);
  if (scored > 0) worker_grads_.zero(&runner_.pool());
  Chain<T> chain;
  chain.sequences = sequences_;
  chain.frames = frames;
  chain.timesteps = grid_;
  chain.latents.resize(options.record_latents ? grid_.size() : 2);
  chain.latents[0].resize(music.rows(), channels);
  fill_normal(chain.latents[0], seed, kInitialNoiseStream);
  Matrix<T> z(music.rows(), channels);
  Matrix<T> x_t = chain.latents[0];  // the current latent when the chain does not keep them
  for (int k = 0; k < config_.steps; ++k) {
    const int t = grid_[static_cast<size_t>(k)], t_prev = grid_[static_cast<size_t>(k) + 1];
    const DdimCoefficients c =
        ddim_coefficients(schedule_.alpha_bar[static_cast<size_t>(t)],
                          schedule_.alpha_bar[static_cast<size_t>(t_prev)], config_.eta);
    const Matrix<T>& current = options.record_latents ? chain.latents[static_cast<size_t>(k)] : x_t;
    guided_prediction(params, current, t);
    step_mean(c, current);
    if (options.guide) {
      options.guide(k, x0_, guide_step_);
      Matrix<T> shift = static_cast<T>(c.c_x0) * guide_step_;
      mean_ += shift;
      if (options.record_latents) chain.mean_shifts.push_back(std::move(shift));
      if (k + 1 == config_.steps) x0_ += guide_step_;
    }
    fill_normal(z, seed, kFirstStepStream + static_cast<uint64_t>(k));
    Matrix<T>& x_prev =
        options.record_latents ? chain.latents[static_cast<size_t>(k) + 1] : chain.latents[1];
    x_prev.resize(music.rows(), channels);
    if constexpr (std::is_same_v<T, float>) {
      ddim_sample_prev(c, span_of(mean_), span_of(z), span_of(x_prev));
    } else {
      x_prev = mean_ + static_cast<T>(c.sigma) * z;
    }
    if (options.after_step) options.after_step(k, x_prev);
    // Deterministic DDIM (eta 0) has no density: the chain keeps no log-probabilities.
    if (config_.eta > 0) append_log_probs(c, x_prev, chain.log_probs);
    if (k < scored) backward_step(params, c, x_prev, ones);
    if (!options.record_latents) x_t = x_prev;
  }
  if (scored > 0) finish_gradient(params, options.score_gradient);
  chain.x0_hat = x0_;
  return chain;
}

template <class T>
void Sampler<T>::backward_step(nn::ParamsView<T> params, const DdimCoefficients& c,
                               const Matrix<T>& x_prev, std::span<const double> advantages) {
  const Index frames = denoiser_.config().frames;
  const Index rows = x_prev.rows();
  // d(A_s log p_s)/d x0 = A_s c_x0 (x_prev - mean) / (sigma^2 n), n = F*151 per sequence.
  d_x0_.resize(rows, x_prev.cols());
  for (Index s = 0; s < sequences_; ++s) {
    const auto r = static_cast<size_t>(s);
    if constexpr (std::is_same_v<T, float>) {
      ddim_log_prob_grad_x0(c, span_of(mean_, s * frames, frames),
                            span_of(x_prev, s * frames, frames), advantages[r],
                            span_of(d_x0_, s * frames, frames));
    } else {
      const double k_s =
          advantages[r] * c.c_x0 / (c.sigma * c.sigma) / static_cast<double>(frames * x_prev.cols());
      d_x0_.middleRows(s * frames, frames) =
          k_s * (x_prev.middleRows(s * frames, frames) - mean_.middleRows(s * frames, frames));
    }
  }
  if (config_.clamp) {
    // torch.clamp's gradient: 1 where min <= x <= max.
    d_x0_ = (pre_.array().abs() <= T(1)).select(d_x0_, T(0));
  }
  d_batch_.resize(passes_ * rows, x_prev.cols());
  if (passes_ == 1) {
    d_batch_ = d_x0_;
  } else {
    const T w = static_cast<T>(config_.guidance);
    d_batch_.topRows(rows) = w * d_x0_;
    d_batch_.bottomRows(rows) = (T(1) - w) * d_x0_;
  }
  runner_.backward_denoise(params, d_batch_, worker_grads_);
}

template <class T>
void Sampler<T>::finish_gradient(nn::ParamsView<T> params, nn::GradsView<T> grads) {
  runner_.backward_music(params, worker_grads_);
  reduced_.resize(static_cast<size_t>(denoiser_.parameter_count()));
  worker_grads_.reduce(reduced_, &runner_.pool());
  for (size_t i = 0; i < reduced_.size(); ++i) grads[i] += reduced_[i];
}

template <class T>
std::vector<double> Sampler<T>::replay(nn::ParamsView<T> params, const Chain<T>& chain,
                                       const Matrix<T>& music, std::span<const double> advantages,
                                       nn::GradsView<T>* grads, StepRange steps) {
  DANCERL_NN_CHECK(config_.eta > 0, "eta must be > 0 for a log-probability");
  const int end = steps.end < 0 ? config_.steps : steps.end;
  DANCERL_NN_CHECK(0 <= steps.begin && steps.begin <= end && end <= config_.steps, "step range");
  DANCERL_NN_CHECK(chain.timesteps == grid_, "chain from another DDIM grid");
  DANCERL_NN_CHECK(chain.latents.size() == grid_.size(), "chain latents");
  DANCERL_NN_CHECK(chain.mean_shifts.empty() || chain.mean_shifts.size() + 1 == grid_.size(),
                   "chain mean shifts");
  encode(params, music);
  DANCERL_NN_CHECK(chain.sequences == sequences_ && chain.latents[0].rows() == music.rows(),
                   "chain and music of different sizes");
  if (grads != nullptr) {
    DANCERL_NN_CHECK(static_cast<Index>(advantages.size()) == sequences_, "one advantage each");
    worker_grads_.zero(&runner_.pool());
  }
  std::vector<double> log_probs;
  log_probs.reserve(static_cast<size_t>((end - steps.begin) * sequences_));
  for (int k = steps.begin; k < end; ++k) {
    const int t = grid_[static_cast<size_t>(k)], t_prev = grid_[static_cast<size_t>(k) + 1];
    const DdimCoefficients c =
        ddim_coefficients(schedule_.alpha_bar[static_cast<size_t>(t)],
                          schedule_.alpha_bar[static_cast<size_t>(t_prev)], config_.eta);
    const Matrix<T>& x_t = chain.latents[static_cast<size_t>(k)];
    const Matrix<T>& x_prev = chain.latents[static_cast<size_t>(k) + 1];
    guided_prediction(params, x_t, t);
    step_mean(c, x_t);
    if (!chain.mean_shifts.empty())
      mean_ += chain.mean_shifts[static_cast<size_t>(k)];  // the stored guidance
    append_log_probs(c, x_prev, log_probs);
    if (grads != nullptr) backward_step(params, c, x_prev, advantages);
  }
  if (grads != nullptr) finish_gradient(params, *grads);
  return log_probs;
}

template <class T>
std::vector<double> Sampler<T>::log_probs(nn::ParamsView<T> params, const Chain<T>& chain,
                                          const Matrix<T>& music) {
  return replay(params, chain, music, {}, nullptr, {});
}

template <class T>
std::vector<double> Sampler<T>::log_prob_gradient(nn::ParamsView<T> params, const Chain<T>& chain,
                                                  const Matrix<T>& music,
                                                  std::span<const double> advantages,
                                                  nn::GradsView<T> grads, StepRange steps) {
  DANCERL_NN_CHECK(static_cast<Index>(grads.size()) == denoiser_.parameter_count(),
                   "gradient buffer size");
  return replay(params, chain, music, advantages, &grads, steps);
}

template class Sampler<float>;
template class Sampler<double>;

}  // namespace dancerl::diffusion
