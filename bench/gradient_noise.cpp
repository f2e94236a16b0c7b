// Where the policy gradient's noise lives, step by step of the DDIM chain (what the learner's
// --skip-final-steps acts on). On the base model's dances of training music, eq. 4's gradient
//   g = (1/B) sum_s A_s sum_k d log p_k,s / d theta
// is split into bands of denoising steps, h_s,b = A_s sum_{k in b} d log p_k,s / d theta, and for
// each band and for each "skip the last K steps" prefix of the chain it prints
//   noise   tr Cov(h_s) / B: the expected squared norm the batch's sampling noise adds to g,
//   signal  |E h|^2, estimated without bias as the dot product of two independent halves'
//           means (it can come out negative when the signal is below the noise),
//   SNR     sqrt(max(signal, 0) / noise): the share of a step along g that follows the reward.
// A_s: minus the reward, z-scored within each window's group of --seeds samples (the same music,
// other noise), so the between-window variance does not enter. Rewards: self_contact (minus the
// simulation's self-contact force), penetration (minus the penetration rate), r_imit (eq. 5).
//
//   gradient_noise --ckpt FILE --corpus DIR [--windows 16] [--seeds 4] [--reward self_contact]
//                  [--threads 2] [--seed 1]
// Memory: two double accumulators of the parameters per band (one per half; ~290 MB for the
// small model's 1.8 M parameters and 10 bands). Exit code 0, or 1 on bad input.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "core/diffusion/checkpoint.hpp"
#include "core/diffusion/sampler.hpp"
#include "core/motion/edge_frame.hpp"
#include "core/nn/thread_pool.hpp"
#include "core/physics/score.hpp"
#include "storage/corpus/dataset.hpp"

namespace {

using namespace dancerl;
using nn::Index;

struct Options {
  std::string checkpoint, corpus, reward = "self_contact";
  int windows = 16, seeds = 4, threads = 2;
  uint64_t seed = 1;
};

int error_exit(const std::string& message) {
  std::fprintf(stderr, "gradient_noise: %s\n", message.c_str());
  return 1;
}

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

// The reward of one dance, larger is better.
double reward_of(const physics::Score& score, const std::string& name) {
  if (name == "r_imit") return score.r_imit;
  const double* m = score.metric(name == "penetration" ? "penetration_rate" : "self_contact_force");
  return m == nullptr ? 0.0 : -*m;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string key = argv[i];
    if (i + 1 >= argc) return error_exit("usage: see the header of bench/gradient_noise.cpp");
    const std::string value = argv[++i];
    if (key == "--ckpt") o.checkpoint = value;
    else if (key == "--corpus") o.corpus = value;
    else if (key == "--reward" && (value == "self_contact" || value == "penetration" || value == "r_imit")) o.reward = value;
    else if (key == "--windows") o.windows = std::atoi(value.c_str());
    else if (key == "--seeds") o.seeds = std::atoi(value.c_str());
    else if (key == "--threads") o.threads = std::atoi(value.c_str());
    else if (key == "--seed") o.seed = std::strtoull(value.c_str(), nullptr, 10);
    else return error_exit("unknown option or value: " + key + " " + value);
  }
  if (o.checkpoint.empty() || o.corpus.empty() || o.windows < 2 || o.seeds < 2 || o.threads < 1)
    return error_exit("usage: gradient_noise --ckpt FILE --corpus DIR [--windows 16 (>= 2)] [--seeds 4 (>= 2)] "
                      "[--reward self_contact|penetration|r_imit] [--threads 2] [--seed 1]");
  const auto start_time = std::chrono::steady_clock::now();
  const auto ck = diffusion::load_checkpoint(o.checkpoint);
  if (!ck) return error_exit(ck.error().message);
  const auto corpus = corpus::load_corpus(o.corpus);
  if (!corpus) return error_exit(corpus.error().message);
  corpus::WindowOptions window_options;
  window_options.window_frames = static_cast<int>(ck->config.frames);
  const auto train = corpus::load_dataset(*corpus, corpus::Split::kTrain, window_options);
  if (!train) return error_exit(train.error().message);
  const Index frames = ck->config.frames;

  // Windows spread evenly over the training windows, each --seeds times in one batch.
  const auto n_windows = std::min(static_cast<size_t>(o.windows), train->windows.size());
  const auto group = static_cast<size_t>(o.seeds);
  const size_t n = n_windows * group;
  nn::Matrix<float> music(static_cast<Index>(n) * frames, music::kFeatureDim);
  for (size_t w = 0; w < n_windows; ++w) {
    const corpus::DatasetWindow& win = train->windows[w * train->windows.size() / n_windows];
    const corpus::ClipData& clip = train->clips[static_cast<size_t>(win.clip)];
    const nn::Matrix<float> raw = train->tracks[static_cast<size_t>(clip.track)].features.middleRows(win.start_frame, frames);
    const nn::Matrix<float> input = diffusion::music_input(*ck, raw);
    for (size_t g = 0; g < group; ++g) music.middleRows(static_cast<Index>(w * group + g) * frames, frames) = input;
  }

  const diffusion::Denoiser<float> model(ck->config);
  nn::ThreadPool pool(o.threads);
  const diffusion::SamplerConfig sampler_config;  // what the RL loop samples with: 50 steps, eta 1, w 2
  diffusion::Sampler<float> sampler(model, pool, sampler_config);
  const std::span<const float> params = ck->inference_params();
  std::fprintf(stderr, "sampling %zu dances (%zu windows x %zu seeds)...\n", n, n_windows, group);
  const diffusion::Chain<float> chain = sampler.sample(params, music, o.seed);

  // Rewards, then advantages z-scored within each window's group.
  std::fprintf(stderr, "scoring...\n");
  physics::Scorer scorer;
  std::vector<double> rewards(n);
  for (size_t s = 0; s < n; ++s) {
    const nn::Matrix<float> x0 = chain.x0_hat.middleRows(static_cast<Index>(s) * frames, frames);
    const motion::RowMatrixXd decoded_frames = ck->normalizer.denormalize(x0.cast<double>().eval());
    const auto score = scorer.score(motion::decode(decoded_frames, 30.0).motion);
    if (!score) return error_exit("scoring failed: " + score.error().message);
    rewards[s] = reward_of(*score, o.reward);
  }
  std::vector<double> advantages(n);
  for (size_t w = 0; w < n_windows; ++w) {
    double mean = 0, var = 0;
    for (size_t g = 0; g < group; ++g) mean += rewards[w * group + g] / static_cast<double>(group);
    for (size_t g = 0; g < group; ++g) var += std::pow(rewards[w * group + g] - mean, 2) / static_cast<double>(group);
    for (size_t g = 0; g < group; ++g)
      advantages[w * group + g] = (rewards[w * group + g] - mean) / (std::sqrt(var) + 1e-6);
  }

  // Bands of steps, finer towards x_0; a prefix ending at a band edge is "skip the last K".
  const int steps = sampler_config.steps;
  const std::vector<int> edges = {0, 10, 20, 30, 35, 40, 45, 47, 48, 49, 50};
  const size_t bands = edges.size() - 1;
  const auto p = static_cast<size_t>(model.parameter_count());
  std::vector<std::vector<double>> half_sum(2 * bands, std::vector<double>(p, 0.0));  // [band * 2 + half]
  std::vector<double> band_sq(bands, 0.0), prefix_sq(bands, 0.0);  // sum over samples of |h|^2
  size_t half_count[2] = {0, 0};
  nn::Buffer<float> h;  // one sample's gradient over one band
  std::fprintf(stderr, "replaying %zu chains in %zu bands...\n", n, bands);
  for (size_t s = 0; s < n; ++s) {
    diffusion::Chain<float> one;
    one.sequences = 1;
    one.frames = frames;
    one.timesteps = chain.timesteps;
    for (const auto& latent : chain.latents) one.latents.push_back(latent.middleRows(static_cast<Index>(s) * frames, frames));
    const nn::Matrix<float> one_music = music.middleRows(static_cast<Index>(s) * frames, frames);
    const std::vector<double> a = {advantages[s]};
    // Halves by window, so the two halves' samples are independent.
    const size_t half = (s / group) % 2;
    ++half_count[half];
    std::vector<double> prefix(p, 0.0);
    for (size_t b = 0; b < bands; ++b) {
      h.assign(p, 0.0f);
      sampler.log_prob_gradient(params, one, one_music, a, h, {.begin = edges[b], .end = edges[b + 1]});
      double sq = 0, psq = 0;
      std::vector<double>& acc = half_sum[b * 2 + half];
      for (size_t i = 0; i < p; ++i) {
        const double v = h[i];
        acc[i] += v;
        sq += v * v;
        prefix[i] += v;
        psq += prefix[i] * prefix[i];
      }
      band_sq[b] += sq;
      prefix_sq[b] += psq;
    }
    if ((s + 1) % 8 == 0) std::fprintf(stderr, "  %zu of %zu\n", s + 1, n);
  }

  // Per band, and per prefix (the sum of the bands up to it).
  auto report = [&](const char* label, const std::vector<double>& a0, const std::vector<double>& a1, double sum_sq) {
    std::vector<double> m0(p), m1(p), m(p);
    for (size_t i = 0; i < p; ++i) {
      m0[i] = a0[i] / static_cast<double>(half_count[0]);
      m1[i] = a1[i] / static_cast<double>(half_count[1]);
      m[i] = (a0[i] + a1[i]) / static_cast<double>(n);
    }
    const double trace_cov = (sum_sq - static_cast<double>(n) * dot(m, m)) / static_cast<double>(n - 1);
    const double noise = trace_cov / static_cast<double>(n);
    const double signal = dot(m0, m1);
    std::printf("| %s | %.3e | %.3e | %.3f |\n", label, noise, signal, std::sqrt(std::max(signal, 0.0) / noise));
  };
  std::printf("reward %s, %zu windows x %zu seeds of the training music, %s, %d DDIM steps\n\n", o.reward.c_str(),
              n_windows, group, o.checkpoint.c_str(), steps);
  std::printf("| steps | noise tr Cov / B | signal abs(E h)^2 | SNR |\n| --- | --- | --- | --- |\n");
  for (size_t b = 0; b < bands; ++b) {
    const std::string label = "band " + std::to_string(edges[b]) + "-" + std::to_string(edges[b + 1] - 1);
    report(label.c_str(), half_sum[b * 2], half_sum[b * 2 + 1], band_sq[b]);
  }
  std::printf("\n| skip the last | noise tr Cov / B | signal abs(E h)^2 | SNR |\n| --- | --- | --- | --- |\n");
  std::vector<double> c0(p, 0.0), c1(p, 0.0);
  for (size_t b = 0; b < bands; ++b) {
    for (size_t i = 0; i < p; ++i) {
      c0[i] += half_sum[b * 2][i];
      c1[i] += half_sum[b * 2 + 1][i];
    }
    const std::string label = std::to_string(steps - edges[b + 1]) + " steps";
    report(label.c_str(), c0, c1, prefix_sq[b]);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  std::printf("\n(%.0f s)\n", wall);
  return 0;
}
