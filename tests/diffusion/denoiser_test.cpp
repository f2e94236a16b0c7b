// The whole EDGE denoiser: parameter gradients against central differences in double
// (every tensor sampled, dropout on with its masks fixed by the seed, one sequence with its
// music dropped so the null embeddings are reached), float against double, the music
// dropout semantics, and the thread-pool run: bit-identical for a fixed thread count,
// equal to the single-workspace run for any thread count.

#include "core/diffusion/denoiser.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "core/diffusion/parallel_denoiser.hpp"
#include "tests/diffusion/diffusion_test_util.hpp"

namespace dancerl::diffusion {
namespace {

using nn::Buffer;
using testing::jittered_params;
using testing::Md;
using testing::Mf;
using testing::random_matrix;
using testing::relative_difference;
using testing::tiny_config;

constexpr Index kFrames = 8;

struct Inputs {
  Md x_t;
  Md music;
  std::vector<int> timesteps;
  std::vector<uint8_t> keep;
  Md weights;  // L = sum(x0_hat o weights)
};

Inputs make_inputs(Index sequences, uint64_t seed) {
  Inputs in;
  in.x_t = random_matrix(sequences * kFrames, kMotionChannels, seed);
  in.music = random_matrix(sequences * kFrames, kMusicChannels, seed + 1);
  in.weights = random_matrix(sequences * kFrames, kMotionChannels, seed + 2);
  const int t[] = {17, 512, 999, 0, 250};
  for (Index s = 0; s < sequences; ++s) {
    in.timesteps.push_back(t[s % 5]);
    in.keep.push_back(s % 3 == 1 ? 0 : 1);
  }
  return in;
}

TEST(Denoiser, PresetsHaveTheDocumentedSizes) {
  EXPECT_EQ(DenoiserConfig::tiny().width, 64);
  EXPECT_EQ(DenoiserConfig::small().layers, 4);
  EXPECT_EQ(DenoiserConfig::edge().feedforward, 1024);
  EXPECT_TRUE(DenoiserConfig::preset("small").has_value());
  EXPECT_FALSE(DenoiserConfig::preset("huge").has_value());
  DenoiserConfig bad = DenoiserConfig::tiny();
  bad.heads = 3;
  EXPECT_FALSE(bad.validate().has_value());
  bad.heads = 32;  // head width 2 is fine, 64 / 64 = 1 is odd
  EXPECT_TRUE(bad.validate().has_value());
  bad.heads = 64;
  EXPECT_FALSE(bad.validate().has_value());
  auto count = [](const DenoiserConfig& c) {
    return static_cast<long>(Denoiser<float>(c).parameter_count());
  };
  std::printf("  parameters: tiny %ld, small %ld, edge %ld\n", count(DenoiserConfig::tiny()),
              count(DenoiserConfig::small()), count(DenoiserConfig::edge()));
  EXPECT_LT(count(DenoiserConfig::tiny()), count(DenoiserConfig::small()));
}

TEST(Denoiser, SinusoidalEmbeddingIsEdges) {
  Md e;
  const std::vector<int> t = {0, 37};
  sinusoidal_embedding<double>(t, 8, e);
  ASSERT_EQ(e.rows(), 2);
  ASSERT_EQ(e.cols(), 8);
  for (Index i = 0; i < 4; ++i) {
    const double f = std::exp(-i * std::log(10000.0) / 3.0);
    EXPECT_DOUBLE_EQ(e(0, i), 0.0);
    EXPECT_DOUBLE_EQ(e(0, 4 + i), 1.0);
    EXPECT_NEAR(e(1, i), std::sin(37 * f), 1e-15);
    EXPECT_NEAR(e(1, 4 + i), std::cos(37 * f), 1e-15);
  }
}

TEST(Denoiser, BackwardMatchesFiniteDifferences) {
  const Denoiser<double> model(tiny_config(kFrames, 0.1));
  Buffer<double> params = jittered_params<double>(model.layout(), 3);
  const Inputs in = make_inputs(3, 10);
  const nn::Pass pass{true, 1234, 0};
  auto loss = [&] {
    Denoiser<double>::Workspace ws;
    const Md& y = model.forward(params, in.x_t, in.timesteps, in.music, in.keep, pass, ws);
    return y.cwiseProduct(in.weights).sum();
  };
  Denoiser<double>::Workspace ws;
  model.forward(params, in.x_t, in.timesteps, in.music, in.keep, pass, ws);
  Buffer<double> grads = model.layout().zeros<double>();
  model.backward(params, in.weights, ws, grads);
  // Every tensor is connected to the output.
  for (const nn::ParamEntry& entry : model.layout().entries()) {
    const auto g = nn::view<double>(nn::GradsView<double>(grads), entry.span);
    EXPECT_GT(g.cwiseAbs().maxCoeff(), 0.0) << entry.name;
  }
  const auto worst = testing::check_sampled_gradient(model.layout(), params, grads, loss,
                                                     /*per_tensor=*/6, /*tolerance=*/1e-6);
  std::printf("  worst tensor %s: relative error %.2e\n", worst.name.c_str(), worst.error);
}

TEST(Denoiser, FloatMatchesDouble) {
  const Denoiser<double> model(tiny_config(kFrames));
  const Denoiser<float> model_f(tiny_config(kFrames));
  ASSERT_EQ(model.layout().fingerprint(), model_f.layout().fingerprint());
  const Buffer<double> params = jittered_params<double>(model.layout(), 5);
  const Buffer<float> params_f(params.begin(), params.end());
  const Inputs in = make_inputs(3, 20);
  const Mf x_f = in.x_t.cast<float>(), music_f = in.music.cast<float>();
  const Mf weights_f = in.weights.cast<float>();
  Denoiser<double>::Workspace ws;
  Denoiser<float>::Workspace ws_f;
  const Md y = model.forward(params, in.x_t, in.timesteps, in.music, in.keep, {}, ws);
  const Mf y_f = model_f.forward(params_f, x_f, in.timesteps, music_f, in.keep, {}, ws_f);
  Buffer<double> grads = model.layout().zeros<double>();
  Buffer<float> grads_f = model_f.layout().zeros<float>();
  model.backward(params, in.weights, ws, grads);
  model_f.backward(params_f, weights_f, ws_f, grads_f);
  const double output_error = relative_difference(y_f, y);
  const double grad_error = relative_difference(grads_f, grads);
  std::printf("  float vs double: output %.2e, gradient %.2e\n", output_error, grad_error);
  EXPECT_LT(output_error, 1e-5);
  EXPECT_LT(grad_error, 1e-4);
}

TEST(Denoiser, DroppedMusicIsIgnoredAndKeptMusicIsUsed) {
  const Denoiser<double> model(tiny_config(kFrames));
  const Buffer<double> params = jittered_params<double>(model.layout(), 7);
  Inputs in = make_inputs(3, 30);  // keep = {1, 0, 1}
  Denoiser<double>::Workspace ws;
  const Md before = model.forward(params, in.x_t, in.timesteps, in.music, in.keep, {}, ws);
  in.music.middleRows(kFrames, kFrames).setRandom();  // sequence 1, dropped
  const Md dropped_changed = model.forward(params, in.x_t, in.timesteps, in.music, in.keep, {}, ws);
  EXPECT_EQ(dropped_changed, before);
  in.music.middleRows(0, kFrames).setRandom();  // sequence 0, kept
  const Md kept_changed = model.forward(params, in.x_t, in.timesteps, in.music, in.keep, {}, ws);
  EXPECT_GT((kept_changed.topRows(kFrames) - before.topRows(kFrames)).cwiseAbs().maxCoeff(), 1e-3);
  // Sequences do not see each other.
  EXPECT_EQ(kept_changed.bottomRows(2 * kFrames), before.bottomRows(2 * kFrames));
  // The timestep matters.
  in.timesteps[2] += 100;
  const Md time_changed = model.forward(params, in.x_t, in.timesteps, in.music, in.keep, {}, ws);
  EXPECT_GT((time_changed - kept_changed).bottomRows(kFrames).cwiseAbs().maxCoeff(), 1e-3);
}

// Forward and backward of a batch of 5 on a pool: returns (x0_hat, gradient).
template <class T>
std::pair<Matrix<T>, Buffer<T>> run_on_pool(const Denoiser<T>& model, const Buffer<T>& params,
                                            const Inputs& in, int threads, const nn::Pass& pass) {
  nn::ThreadPool pool(threads);
  ParallelDenoiser<T> runner(model, pool);
  const Matrix<T> x = in.x_t.cast<T>(), music = in.music.cast<T>(), w = in.weights.cast<T>();
  runner.encode_music(params, music, in.keep, pass);
  Matrix<T> y = runner.denoise(params, x, in.timesteps, pass);
  nn::WorkerGradients<T> worker_grads(threads, model.layout().size());
  runner.backward_denoise(params, w, worker_grads);
  runner.backward_music(params, worker_grads);
  Buffer<T> grads = model.layout().template zeros<T>();
  worker_grads.reduce(grads, &pool);
  return {std::move(y), std::move(grads)};
}

TEST(ParallelDenoiser, BitIdenticalForAFixedThreadCount) {
  const Denoiser<float> model(tiny_config(kFrames, 0.1));
  const Buffer<float> params = jittered_params<float>(model.layout(), 9);
  const Inputs in = make_inputs(5, 40);
  const nn::Pass pass{true, 99, 0};
  const auto [y1, g1] = run_on_pool(model, params, in, 2, pass);
  const auto [y2, g2] = run_on_pool(model, params, in, 2, pass);
  EXPECT_EQ(y1, y2);
  EXPECT_TRUE(g1 == g2);
}

TEST(ParallelDenoiser, MatchesOneWorkspaceForAnyThreadCount) {
  const Denoiser<double> model(tiny_config(kFrames, 0.1));
  const Buffer<double> params = jittered_params<double>(model.layout(), 11);
  const Inputs in = make_inputs(5, 50);
  const nn::Pass pass{true, 7, 0};  // dropout on: masks follow the global sequence
  Denoiser<double>::Workspace ws;
  const Md y = model.forward(params, in.x_t, in.timesteps, in.music, in.keep, pass, ws);
  Buffer<double> grads = model.layout().zeros<double>();
  model.backward(params, in.weights, ws, grads);
  for (const int threads : {1, 2, 3}) {
    const auto [y_pool, g_pool] = run_on_pool(model, params, in, threads, pass);
    EXPECT_LT(relative_difference(y_pool, y), 1e-12) << threads << " threads";
    EXPECT_LT(relative_difference(g_pool, grads), 1e-12) << threads << " threads";
  }
}

}  // namespace
// Guidance's two passes share x_t and t (copies): the shared input projection and first
// self-attention give what the plain pass on x_t repeated gives, output and gradient, for
// any thread count (a worker takes the same sequences of both groups).
TEST(ParallelDenoiser, SharedCopiesMatchTheRepeatedInput) {
  const Denoiser<double> model(tiny_config(kFrames, 0.1));
  const Buffer<double> params = jittered_params<double>(model.layout(), 13);
  constexpr Index kShared = 3, kCopies = 2;
  Inputs in = make_inputs(kShared * kCopies, 60);
  const Md x_shared = in.x_t.topRows(kShared * kFrames);
  in.x_t = x_shared.replicate(kCopies, 1);
  for (Index s = kShared; s < kShared * kCopies; ++s)
    in.timesteps[static_cast<size_t>(s)] = in.timesteps[static_cast<size_t>(s % kShared)];
  for (Index s = 0; s < kShared * kCopies; ++s) in.keep[static_cast<size_t>(s)] = s < kShared;
  const nn::Pass pass{};  // dropout off, as sharing needs
  Denoiser<double>::Workspace ws;
  const Md y = model.forward(params, in.x_t, in.timesteps, in.music, in.keep, pass, ws);
  Buffer<double> grads = model.layout().zeros<double>();
  model.backward(params, in.weights, ws, grads);
  for (const int threads : {1, 2, 3}) {
    nn::ThreadPool pool(threads);
    ParallelDenoiser<double> runner(model, pool);
    runner.encode_music(params, in.music, in.keep, pass, kCopies);
    const Md y_shared = runner.denoise(params, x_shared, in.timesteps, pass);
    nn::WorkerGradients<double> worker_grads(threads, model.layout().size());
    runner.backward_denoise(params, in.weights, worker_grads);
    runner.backward_music(params, worker_grads);
    Buffer<double> g_shared = model.layout().zeros<double>();
    worker_grads.reduce(g_shared, &pool);
    EXPECT_LT(relative_difference(y_shared, y), 1e-12) << threads << " threads";
    EXPECT_LT(relative_difference(g_shared, grads), 1e-12) << threads << " threads";
  }
  // Copies must share the timestep, and sharing needs dropout off.
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  Denoiser<double>::MusicWorkspace music;
  Denoiser<double>::DenoiseWorkspace denoise;
  model.encode_music(params, in.music, in.keep, pass, music);
  std::vector<int> other_t = in.timesteps;
  other_t.back() += 1;
  EXPECT_DEATH(model.denoise(params, x_shared, other_t, music, pass, denoise, kCopies),
               "must share the timestep");
  EXPECT_DEATH(model.denoise(params, x_shared, in.timesteps, music, nn::Pass{true, 1, 0}, denoise,
                             kCopies),
               "needs dropout off");
}

}  // namespace dancerl::diffusion
