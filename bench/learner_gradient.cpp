// The learner's policy gradient (learner/rl_update.hpp, eq. 4 of the paper) for the small
// preset: seconds per sample of policy_gradient<float> over chains of 50 guided DDIM steps
// (w = 2, eta = 1, 150 frames), the C++ half of bench/learner_gradient.sh (whose other half,
// bench/learner_gradient_torch.py, computes the same gradient with torch.autograd).
//
//   learner_gradient [--samples N] [--threads N] [--chunk N] [--steps N] [--reps N] [--dump DIR]
//   (--chunk: chains replayed together, by default the learner's UpdateConfig::chunk)
//
// The chains are sampled first from the model's default initialization (not timed); then the
// gradient over all of them is timed (best of --reps after one warm-up). Prints "cpp KEY
// VALUE" lines: s_per_sample (wall), cpu_s_per_sample (CPU time of the whole process, all
// threads), objective and gradient_norm (what the torch side must reproduce), and the peak
// resident memory (getrusage) after the gradient. --dump DIR writes what the torch side
// needs to compute the same gradient, and the C++ gradient to compare it with: manifest.txt
// (ParamLayout::manifest), params.f32, latents.f32 (samples x (steps+1) x F x 151),
// music.f32 (samples x F x 35), advantages.f64, steps.txt (per step: t c_x0 c_xt sigma),
// config.txt (samples steps guidance chunk) and grads.f32 (dJ/dtheta).
//
// Then the same gradient as the actors compute it: each chain sampled again on the same pool
// with and without its score gradient (Sampler's score_gradient over every step; best of --reps
// after a warm-up), so score_s_per_sample (and its CPU time) is what the gradient adds to
// sampling; score_max_rel_diff compares (1/B) sum_s A_s g_s with the replayed gradient above
// (the largest difference over the largest magnitude). score_parallel_s_per_sample: the same
// with --threads chains sampled at once, a chain per worker, as that many actors side by side.

#include <sys/resource.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <string>
#include <vector>

#include "core/diffusion/denoiser.hpp"
#include "core/diffusion/sampler.hpp"
#include "core/nn/random.hpp"
#include "core/nn/thread_pool.hpp"
#include "learner/rl_update.hpp"

namespace {

using dancerl::diffusion::Denoiser;
using dancerl::diffusion::DenoiserConfig;
using dancerl::nn::Index;
using Mf = dancerl::nn::Matrix<float>;

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

// Music features in [-1, 1], counter-based so that the torch side could draw the same.
Mf music_of(Index frames, Index channels, uint64_t seed) {
  Mf m(frames, channels);
  for (Index i = 0; i < m.size(); ++i)
    m.data()[i] =
        static_cast<float>(dancerl::nn::standard_normal(seed, 0, static_cast<uint64_t>(i)));
  return m;
}

template <class T>
void write_raw(const std::filesystem::path& path, const T* data, size_t n) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * sizeof(T)));
}

void dump(const std::filesystem::path& dir, const Denoiser<float>& model,
          const dancerl::diffusion::SamplerConfig& sc, int chunk, std::span<const float> params,
          std::span<const dancerl::learner::Sample> batch, std::span<const double> advantages,
          std::span<const float> grads) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "manifest.txt") << model.layout().manifest();
  std::ofstream(dir / "config.txt")
      << batch.size() << " " << sc.steps << " " << sc.guidance << " " << chunk << "\n";
  write_raw(dir / "params.f32", params.data(), params.size());
  write_raw(dir / "grads.f32", grads.data(), grads.size());
  write_raw(dir / "advantages.f64", advantages.data(), advantages.size());
  std::ofstream latents(dir / "latents.f32", std::ios::binary),
      music(dir / "music.f32", std::ios::binary);
  for (const auto& s : batch) {
    for (const Mf& x : s.latents)
      latents.write(reinterpret_cast<const char*>(x.data()),
                    static_cast<std::streamsize>(x.size() * 4));
    music.write(reinterpret_cast<const char*>(s.music.data()),
                static_cast<std::streamsize>(s.music.size() * 4));
  }
  const auto schedule = dancerl::diffusion::cosine_schedule(sc.train_steps);
  const auto grid = dancerl::diffusion::ddim_timesteps(sc.train_steps, sc.steps);
  std::ofstream steps(dir / "steps.txt");
  steps.precision(17);
  for (int k = 0; k < sc.steps; ++k) {
    const int t = grid[static_cast<size_t>(k)], t_prev = grid[static_cast<size_t>(k) + 1];
    const auto c = dancerl::diffusion::ddim_coefficients(
        schedule.alpha_bar[static_cast<size_t>(t)], schedule.alpha_bar[static_cast<size_t>(t_prev)],
        sc.eta);
    steps << t << " " << c.c_x0 << " " << c.c_xt << " " << c.sigma << "\n";
  }
}

int int_arg(const char* value, const char* name) {
  char* end = nullptr;
  const long v = std::strtol(value, &end, 10);
  if (end == value || *end != '\0' || v < 1 || v > 100000) {
    std::fprintf(stderr, "learner_gradient: %s must be a positive integer, got '%s'\n", name,
                 value);
    std::exit(2);
  }
  return static_cast<int>(v);
}

}  // namespace

int main(int argc, char** argv) {
  int samples = 8, threads = 2, chunk = dancerl::learner::UpdateConfig{}.chunk, steps = 50,
      reps = 2;
  std::string dump_dir;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "learner_gradient: %s needs a value\n", a.c_str());
      return 2;
    }
    const char* v = argv[++i];
    if (a == "--samples") {
      samples = int_arg(v, "--samples");
    } else if (a == "--threads") {
      threads = int_arg(v, "--threads");
    } else if (a == "--chunk") {
      chunk = int_arg(v, "--chunk");
    } else if (a == "--steps") {
      steps = int_arg(v, "--steps");
    } else if (a == "--reps") {
      reps = int_arg(v, "--reps");
    } else if (a == "--dump") {
      dump_dir = v;
    } else {
      std::fprintf(stderr,
                   "usage: learner_gradient [--samples N] [--threads N] [--chunk N] [--steps N] "
                   "[--reps N] [--dump DIR]\n");
      return 2;
    }
  }
  const DenoiserConfig config = DenoiserConfig::small();
  const Denoiser<float> model(config);
  dancerl::nn::Buffer<float> params = model.layout().zeros<float>();
  model.layout().initialize(std::span<float>(params), 1);
  dancerl::nn::ThreadPool pool(threads);
  const dancerl::diffusion::SamplerConfig sampler_config{
      .steps = steps, .eta = 1.0, .guidance = 2.0};
  dancerl::diffusion::Sampler<float> sampler(model, pool, sampler_config);
  std::vector<dancerl::learner::Sample> batch;
  std::vector<double> advantages;
  for (int s = 0; s < samples; ++s) {
    dancerl::learner::Sample sample;
    sample.track_id = "t" + std::to_string(s);
    sample.music = music_of(config.frames, config.music_channels, 100 + static_cast<uint64_t>(s));
    const auto chain = sampler.sample(params, sample.music, 40 + static_cast<uint64_t>(s));
    sample.latents = chain.latents;
    sample.log_probs = chain.log_probs;
    batch.push_back(std::move(sample));
    advantages.push_back(0.5 * s - 0.25 * samples);  // spread about zero, as normalized ones
  }
  std::printf("cpp samples %d\ncpp threads %d\ncpp chunk %d\ncpp steps %d\n", samples, threads,
              chunk, steps);
  std::printf("cpp rss_before_gradient_mb %.1f\n", peak_rss_mb());
  std::fflush(stdout);
  // The best wall and CPU times of each pass over --reps rounds after a warm-up round, the
  // passes alternating within a round.
  struct Timing {
    double wall = 1e30, cpu = 1e30;
  };
  auto best_of = [&](std::initializer_list<std::function<void()>> passes) {
    std::vector<Timing> best(passes.size());
    for (int r = 0; r <= reps; ++r) {
      size_t i = 0;
      for (const auto& pass : passes) {
        const auto t0 = std::chrono::steady_clock::now();
        const double c0 = process_cpu_seconds();
        pass();
        const double cpu = process_cpu_seconds() - c0;
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (r > 0) best[i] = {std::min(best[i].wall, wall), std::min(best[i].cpu, cpu)};
        ++i;
      }
    }
    return best;
  };

  double objective = 0;
  dancerl::nn::Buffer<float> grads;
  const Timing replay = best_of({[&] {
    objective = dancerl::learner::policy_gradient<float>(model, sampler_config, pool, chunk, batch,
                                                         advantages, params, grads);
  }})[0];
  double squared = 0;
  for (const float g : grads) squared += static_cast<double>(g) * static_cast<double>(g);
  const double norm = std::sqrt(squared);
  std::printf("cpp s_per_sample %.4f\n", replay.wall / samples);
  std::printf("cpp cpu_s_per_sample %.4f\n", replay.cpu / samples);
  std::printf("cpp objective %.6g\ncpp gradient_norm %.6g\n", objective, norm);
  std::printf("cpp peak_rss_mb %.1f\n", peak_rss_mb());
  std::fflush(stdout);

  // The actors' way: the score gradient back-propagated while each chain is sampled, one
  // chain at a time, and `per_call` chains at once (one sampler call, a chain per worker),
  // as --threads actors side by side would sample them: seconds per sample on the whole pool.
  dancerl::nn::Buffer<float> score(grads.size(), 0.0F), weighted(grads.size(), 0.0F);
  auto options_of = [&](bool with_score) {
    dancerl::diffusion::SampleOptions<float> options;
    if (with_score) {
      std::fill(score.begin(), score.end(), 0.0F);
      options.score_gradient = score;
      options.score_steps = steps;
    }
    return options;
  };
  auto one_at_a_time = [&](bool with_score) {
    if (with_score) std::fill(weighted.begin(), weighted.end(), 0.0F);
    for (int s = 0; s < samples; ++s) {
      (void)sampler.sample(params, batch[static_cast<size_t>(s)].music,
                           40 + static_cast<uint64_t>(s), options_of(with_score));
      const auto a = static_cast<float>(advantages[static_cast<size_t>(s)] / samples);
      if (with_score)
        for (size_t i = 0; i < score.size(); ++i) weighted[i] += a * score[i];
    }
  };
  const int per_call = std::min(threads, samples);
  Mf stacked(per_call * config.frames, config.music_channels);
  for (int c = 0; c < per_call; ++c)
    stacked.middleRows(c * config.frames, config.frames) = batch[static_cast<size_t>(c)].music;
  auto at_once = [&](bool with_score) {
    for (int s = 0; s + per_call <= samples; s += per_call)
      (void)sampler.sample(params, stacked, 40 + static_cast<uint64_t>(s), options_of(with_score));
  };
  const std::vector<Timing> single =
      best_of({[&] { one_at_a_time(false); }, [&] { one_at_a_time(true); }});
  const std::vector<Timing> parallel = best_of({[&] { at_once(false); }, [&] { at_once(true); }});
  const double plain_wall = single[0].wall, scored_wall = single[1].wall;
  const double plain_cpu = single[0].cpu, scored_cpu = single[1].cpu;
  const double batched_plain = parallel[0].wall, batched_scored = parallel[1].wall;
  const int batched_samples = samples / per_call * per_call;
  double scale = 0, worst = 0;
  for (size_t i = 0; i < grads.size(); ++i) {
    scale = std::max(scale, static_cast<double>(std::abs(grads[i])));
    worst = std::max(worst, static_cast<double>(std::abs(weighted[i] - grads[i])));
  }
  std::printf("cpp score_parallel_s_per_sample %.4f\n",
              (batched_scored - batched_plain) / batched_samples);
  std::printf("cpp sample_s_per_sample %.4f\n", plain_wall / samples);
  std::printf("cpp sample_with_score_s_per_sample %.4f\n", scored_wall / samples);
  std::printf("cpp score_s_per_sample %.4f\n", (scored_wall - plain_wall) / samples);
  std::printf("cpp score_cpu_s_per_sample %.4f\n", (scored_cpu - plain_cpu) / samples);
  std::printf("cpp score_max_rel_diff %.3g\n", scale > 0 ? worst / scale : 0.0);
  std::printf("cpp peak_rss_after_score_mb %.1f\n", peak_rss_mb());
  if (!dump_dir.empty())
    dump(dump_dir, model, sampler_config, chunk, params, batch, advantages, grads);
  return std::isfinite(norm) ? 0 : 1;
}
