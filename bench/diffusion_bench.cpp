// The whole denoiser's speed, the C++ half of bench/diffusion_vs_torch.sh (whose other half
// is bench/diffusion_torch.py, PyTorch 1.13 on the same architecture):
//   - forward and forward+backward of `small` and `edge`, batch 1 and 8 (150 frames),
//   - one guided DDIM dance (50 steps, w = 2, eta = 1, 5 s) for small and edge,
//   - GFLOP/s achieved against a 1024^3 float product through core/nn's gemm (OpenBLAS)
//     measured in the same run (and Eigen's own product, for reference).
// `--memory` instead samples one 5 s small dance in a fresh process and prints its time and
// peak resident memory (getrusage), before and after.
//
//   diffusion_bench [--threads N] [--quick] [--memory]
// Times are the best of N runs after a warm-up (other processes only ever add time), both
// wall-clock and CPU time of the (only) working thread; GFLOP/s use the CPU time. Prints "cpp KEY
// VALUE" lines (keys as the torch script's) that the driver joins. FLOPs count the matrix products
// (2 per multiply-add); forward+backward counts 3x forward.

#include <sys/resource.h>
#include <time.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "core/diffusion/denoiser.hpp"
#include "core/diffusion/sampler.hpp"
#include "core/nn/gemm.hpp"
#include "core/nn/thread_pool.hpp"

namespace {

using dancerl::diffusion::Denoiser;
using dancerl::diffusion::DenoiserConfig;
using dancerl::diffusion::Sampler;
using dancerl::nn::Buffer;
using dancerl::nn::Index;
using Mf = dancerl::nn::Matrix<float>;

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Best wall-clock and best CPU time of this thread (the work runs on the calling thread
// with 1 thread), in seconds. On a shared machine the CPU time is the less disturbed one.
struct Timing {
  double wall = 1e30, cpu = 1e30;
};

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

Timing best_seconds(const std::function<void()>& f, int reps, int warmup = 2) {
  for (int i = 0; i < warmup; ++i) f();
  Timing best;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = thread_cpu_seconds();
    f();
    best.cpu = std::min(best.cpu, thread_cpu_seconds() - c0);
    best.wall = std::min(best.wall, seconds_since(t0));
  }
  return best;
}

Mf random_matrix(Index rows, Index cols, unsigned seed) {
  std::srand(seed);
  return Mf::Random(rows, cols);
}

// Matrix-product FLOPs of one forward pass over `sequences` sequences (denoiser.hpp).
double forward_flops(const DenoiserConfig& c, Index sequences) {
  const double f = static_cast<double>(c.frames), w = static_cast<double>(c.width);
  const double ff = static_cast<double>(c.feedforward), ctx = f + 2;
  const double self_attention = 2 * f * w * 3 * w + 4 * f * f * w + 2 * f * w * w;
  const double feedforward = 4 * f * w * ff;
  const double encoder = self_attention + feedforward;
  const double cross = 2 * f * w * w + 2 * ctx * w * 2 * w + 4 * f * ctx * w + 2 * f * w * w;
  const double film = 3 * 2 * w * 2 * w;
  const double decoder = self_attention + cross + feedforward + film;
  const double th = static_cast<double>(c.time_hidden());
  const double time = 2 * w * th + 2 * th * w + 2 * th * 2 * w;
  const double per_sequence = 2 * f * static_cast<double>(c.music_channels) * w +
                              static_cast<double>(c.music_encoder_layers) * encoder + 4 * w * w +
                              time + 2 * f * static_cast<double>(c.motion_channels) * w +
                              static_cast<double>(c.layers) * decoder +
                              2 * f * w * static_cast<double>(c.motion_channels);
  return per_sequence * static_cast<double>(sequences);
}

// 1024^3 float products: core/nn's gemm (OpenBLAS) and Eigen's own, GFLOP/s of CPU time.
struct GemmRates {
  double blas = 0, eigen = 0;
};

GemmRates large_gemm_gflops(int reps) {
  const Index n = 1024;
  const Mf a = random_matrix(n, n, 1), b = random_matrix(n, n, 2);
  Mf c(n, n);
  const double flops = 2.0 * n * n * n * 1e-9;
  using dancerl::nn::Op;
  GemmRates rates;
  rates.blas =
      flops /
      best_seconds([&] { dancerl::nn::gemm<float>(1, a, Op::none, b, Op::none, 0, c); }, reps).cpu;
  rates.eigen = flops / best_seconds([&] { c.noalias() = a * b; }, reps).cpu;
  return rates;
}

long peak_rss_kb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

Buffer<float> init_params(const Denoiser<float>& model) {
  Buffer<float> params = model.layout().zeros<float>();
  model.layout().initialize(std::span<float>(params), 1);
  return params;
}

void bench_preset(const std::string& name, int threads, bool quick, double gemm) {
  const DenoiserConfig config = DenoiserConfig::preset(name).value();
  const Denoiser<float> model(config);
  const Buffer<float> params = init_params(model);
  Buffer<float> grads = model.layout().zeros<float>();
  const Index frames = config.frames;
  for (const Index batch : {Index(1), Index(8)}) {
    const Mf x_t = random_matrix(batch * frames, config.motion_channels, 3);
    const Mf music = random_matrix(batch * frames, config.music_channels, 4);
    const Mf weights = random_matrix(batch * frames, config.motion_channels, 5);
    std::vector<int> t;
    for (Index i = 0; i < batch; ++i) t.push_back(static_cast<int>((97 * i + 13) % 1000));
    const std::vector<uint8_t> keep(static_cast<size_t>(batch), 1);
    Denoiser<float>::Workspace ws;
    const int reps = quick ? 2 : (name == "small" ? 10 : batch == 1 ? 3 : 2);
    const Timing fwd_t = best_seconds(
        [&] { model.forward(params, x_t, t, music, keep, dancerl::nn::Pass{}, ws); }, reps);
    const Timing fwdbwd_t = best_seconds(
        [&] {
          std::fill(grads.begin(), grads.end(), 0.0f);
          model.forward(params, x_t, t, music, keep, dancerl::nn::Pass{}, ws);
          model.backward(params, weights, ws, grads);
        },
        reps);
    const double flops = forward_flops(config, batch);
    const std::string key = name + "_b" + std::to_string(batch);
    std::printf("cpp %s_fwd_ms %.2f\n", key.c_str(), fwd_t.wall * 1e3);
    std::printf("cpp %s_fwdbwd_ms %.2f\n", key.c_str(), fwdbwd_t.wall * 1e3);
    std::printf("cpp %s_fwd_cpu_ms %.2f\n", key.c_str(), fwd_t.cpu * 1e3);
    std::printf("cpp %s_fwdbwd_cpu_ms %.2f\n", key.c_str(), fwdbwd_t.cpu * 1e3);
    // GFLOP/s from the CPU time (the rate of the core while it ran this thread).
    const double fwd = fwd_t.cpu, fwdbwd = fwdbwd_t.cpu;
    std::printf("cpp %s_fwd_gflops %.1f\n", key.c_str(), flops / fwd * 1e-9);
    std::printf("cpp %s_fwdbwd_gflops %.1f\n", key.c_str(), 3 * flops / fwdbwd * 1e-9);
    std::printf("cpp %s_fwd_gemm_pct %.0f\n", key.c_str(), 100 * flops / fwd * 1e-9 / gemm);
    std::printf("cpp %s_fwdbwd_gemm_pct %.0f\n", key.c_str(),
                100 * 3 * flops / fwdbwd * 1e-9 / gemm);
    std::fflush(stdout);
  }
  // One 5 s dance: 50 guided DDIM steps (both passes as one batch of 2), music encoded once.
  dancerl::nn::ThreadPool pool(threads);
  dancerl::diffusion::SamplerConfig sc;
  if (quick) sc.steps = 5;
  Sampler<float> sampler(model, pool, sc);
  const Mf music = random_matrix(frames, config.music_channels, 7);
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = thread_cpu_seconds();
  const auto chain = sampler.sample(params, music, 11);
  const double s = (thread_cpu_seconds() - c0) * 50.0 / sc.steps;
  std::printf("cpp %s_dance_s %.3f\n", name.c_str(), seconds_since(t0) * 50.0 / sc.steps);
  std::printf("cpp %s_dance_cpu_s %.3f\n", name.c_str(), s);
  // 2 sequences per step plus the encoder of the 2-sequence batch once.
  std::printf("cpp %s_dance_gflops %.1f\n", name.c_str(),
              50.0 * forward_flops(config, 2) / s * 1e-9);
  std::fflush(stdout);
  if (!chain.sample().allFinite()) std::printf("cpp %s_dance_finite 0\n", name.c_str());
}

int memory_mode(int threads) {
  const long before_kb = peak_rss_kb();
  const DenoiserConfig config = DenoiserConfig::small();
  const Denoiser<float> model(config);
  const Buffer<float> params = init_params(model);
  const Mf music = random_matrix(config.frames, config.music_channels, 7);
  const long model_kb = peak_rss_kb();
  dancerl::nn::ThreadPool pool(threads);
  Sampler<float> sampler(model, pool);
  const auto t0 = std::chrono::steady_clock::now();
  const auto chain = sampler.sample(params, music, 11);
  const double s = seconds_since(t0);
  std::printf("cpp memory_dance_s %.3f\n", s);
  std::printf("cpp memory_peak_rss_mb %.1f\n", static_cast<double>(peak_rss_kb()) / 1024.0);
  std::printf("cpp memory_before_model_mb %.1f\n", static_cast<double>(before_kb) / 1024.0);
  std::printf("cpp memory_with_model_mb %.1f\n", static_cast<double>(model_kb) / 1024.0);
  std::printf("cpp memory_chain_latents %zu\n", chain.latents.size());
  return chain.sample().allFinite() ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  int threads = 1;
  bool quick = false, memory = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) {
      threads = std::atoi(argv[++i]);
    } else if (!std::strcmp(argv[i], "--quick")) {
      quick = true;
    } else if (!std::strcmp(argv[i], "--memory")) {
      memory = true;
    } else {
      std::fprintf(stderr, "usage: diffusion_bench [--threads N] [--quick] [--memory]\n");
      return 2;
    }
  }
  if (threads < 1) threads = 1;
  if (memory) return memory_mode(threads);
  std::printf("cpp threads %d\n", threads);
  const GemmRates rates = large_gemm_gflops(quick ? 3 : 10);
  const double gemm = rates.blas;  // %GEMM is against OpenBLAS, the products' own back end
  std::printf("cpp blas_kernel %s\n", dancerl::nn::blas_kernel());
  std::printf("cpp gemm_gflops %.1f\n", gemm);
  std::printf("cpp eigen_gemm_gflops %.1f\n", rates.eigen);
  std::fflush(stdout);
  for (const char* preset : {"small", "edge"}) bench_preset(preset, threads, quick, gemm);
  return 0;
}
