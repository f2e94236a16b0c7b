// DDIM sampling with guidance: the chain's shape and grid, determinism, the recorded
// log-probabilities against a recomputation (exactly equal) and against a Gaussian density
// computed independently from plain Denoiser calls, and the parameter gradient of
// sum_s A_s sum_k log p_k,s against central differences (double, through the clamp and
// both guidance passes).

#include "core/diffusion/sampler.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "core/nn/optimizer.hpp"
#include "tests/diffusion/diffusion_test_util.hpp"

namespace dancerl::diffusion {
namespace {

using nn::Buffer;
using testing::jittered_params;
using testing::Md;
using testing::Mf;
using testing::random_matrix;
using testing::tiny_config;

constexpr Index kFrames = 8;

// The checks a command runs before it builds a sampler (whose constructor aborts on them).
TEST(Sampler, ConfigCheckNamesWhatIsWrong) {
  EXPECT_TRUE(check_sampler_config({}).has_value());
  EXPECT_TRUE(check_sampler_config({.steps = 999}).has_value());
  EXPECT_TRUE(check_sampler_config({.steps = 1, .eta = 0, .guidance = 0}).has_value());
  const auto too_many = check_sampler_config({.steps = 1000});
  ASSERT_FALSE(too_many.has_value());
  EXPECT_NE(too_many.error().message.find("1 to 999"), std::string::npos) << too_many.error().message;
  EXPECT_FALSE(check_sampler_config({.steps = 0}).has_value());
  EXPECT_FALSE(check_sampler_config({.eta = -0.5}).has_value());
  EXPECT_FALSE(check_sampler_config({.eta = std::nan("")}).has_value());
  EXPECT_FALSE(check_sampler_config({.guidance = std::numeric_limits<double>::infinity()}).has_value());
  EXPECT_TRUE(check_sampler_config({.eta = 1, .guidance = kMaxGuidance}).has_value());
  EXPECT_FALSE(check_sampler_config({.eta = 1.5}).has_value());
  EXPECT_FALSE(check_sampler_config({.guidance = 101}).has_value());
  const auto huge = check_sampler_config({.guidance = 1e308});
  ASSERT_FALSE(huge.has_value());
  EXPECT_NE(huge.error().message.find("guidance weight must be within [0, 100]"), std::string::npos)
      << huge.error().message;
}

TEST(Sampler, ChainHasEveryLatentAndLogProb) {
  const Denoiser<float> model(tiny_config(kFrames));
  const Buffer<float> params = jittered_params<float>(model.layout(), 1);
  nn::ThreadPool pool(2);
  Sampler<float> sampler(model, pool);  // 50 steps, eta 1, w = 2
  const Mf music = random_matrix(2 * kFrames, kMusicChannels, 2).cast<float>();
  const Chain<float> chain = sampler.sample(params, music, 7);
  EXPECT_EQ(chain.steps(), 50);
  EXPECT_EQ(chain.timesteps.front(), 999);
  EXPECT_EQ(chain.timesteps.back(), 0);
  ASSERT_EQ(chain.latents.size(), 51u);
  ASSERT_EQ(chain.log_probs.size(), 100u);
  EXPECT_EQ(chain.sample().rows(), 2 * kFrames);
  EXPECT_EQ(chain.sample().cols(), kMotionChannels);
  for (const double lp : chain.log_probs) EXPECT_TRUE(std::isfinite(lp));
  EXPECT_LE(chain.x0_hat.cwiseAbs().maxCoeff(), 1.0f);
  // x_T is standard normal; x_0 is close to the (clamped) prediction.
  EXPECT_NEAR(chain.latents[0].squaredNorm() / chain.latents[0].size(), 1.0, 0.1);
  EXPECT_LT((chain.sample() - chain.x0_hat).cwiseAbs().maxCoeff(), 0.1f);
  // Same seed: the same chain; another seed: another one.
  const Chain<float> again = sampler.sample(params, music, 7);
  EXPECT_EQ(again.sample(), chain.sample());
  EXPECT_EQ(again.log_probs, chain.log_probs);
  const Chain<float> other = sampler.sample(params, music, 8);
  EXPECT_GT((other.sample() - chain.sample()).cwiseAbs().maxCoeff(), 1e-2f);
}

TEST(Sampler, DeterministicDdimSamplesWithoutLogProbs) {
  const Denoiser<float> model(tiny_config(kFrames));
  const Buffer<float> params = jittered_params<float>(model.layout(), 1);
  nn::ThreadPool pool(2);
  Sampler<float> sampler(model, pool, {.steps = 10, .eta = 0.0});
  const Mf music = random_matrix(kFrames, kMusicChannels, 2).cast<float>();
  const Chain<float> chain = sampler.sample(params, music, 7);
  EXPECT_TRUE(chain.log_probs.empty());
  ASSERT_EQ(chain.latents.size(), 11u);
  EXPECT_EQ(sampler.sample(params, music, 7).sample(), chain.sample());
  EXPECT_GT((sampler.sample(params, music, 8).sample() - chain.sample()).cwiseAbs().maxCoeff(),
            1e-2f);
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH((void)sampler.log_probs(params, chain, music), "eta must be > 0");
}

TEST(Sampler, RecomputedLogProbsEqualTheRecordedOnes) {
  const Denoiser<float> model(tiny_config(kFrames));
  const Buffer<float> params = jittered_params<float>(model.layout(), 3);
  nn::ThreadPool pool(2);
  Sampler<float> sampler(model, pool, SamplerConfig{.steps = 20});
  const Mf music = random_matrix(3 * kFrames, kMusicChannels, 4).cast<float>();
  const Chain<float> chain = sampler.sample(params, music, 11);
  EXPECT_EQ(sampler.log_probs(params, chain, music), chain.log_probs);
  Buffer<float> grads = model.layout().zeros<float>();
  const std::vector<double> advantages = {1.0, -0.5, 2.0};
  EXPECT_EQ(sampler.log_prob_gradient(params, chain, music, advantages, grads), chain.log_probs);
  EXPECT_GT(nn::global_norm<float>(grads), 0.0);
  // Other weights give other log-probabilities.
  Buffer<float> moved = params;
  for (float& p : moved) p *= 1.01f;
  EXPECT_NE(sampler.log_probs(moved, chain, music), chain.log_probs);
}

// The score gradient back-propagated while a chain is sampled is the replay's gradient for
// advantages 1 over the same first steps (a guided chain, double and float), and sampling
// with it draws the same chain.
template <class T>
void expect_score_gradient_is_the_replays(double tolerance) {
  const Denoiser<T> model(tiny_config(kFrames));
  const Buffer<T> params = jittered_params<T>(model.layout(), 5);
  nn::ThreadPool pool(2);
  Sampler<T> sampler(model, pool, SamplerConfig{.steps = 5});
  const Matrix<T> music = random_matrix(2 * kFrames, kMusicChannels, 7).cast<T>();
  SampleOptions<T> options;
  options.guide = [](int step, const Matrix<T>& x0, Matrix<T>& dx0) {
    dx0 = static_cast<T>(0.01 * (step + 1)) * x0;
  };
  const Chain<T> plain = sampler.sample(params, music, 9, options);
  Buffer<T> scored = model.layout().template zeros<T>();
  options.score_gradient = scored;
  options.score_steps = 3;
  const Chain<T> chain = sampler.sample(params, music, 9, options);
  EXPECT_EQ(chain.log_probs, plain.log_probs);
  EXPECT_EQ(chain.latents.back(), plain.latents.back());
  ASSERT_EQ(chain.mean_shifts.size(), 5u);
  Buffer<T> replayed = model.layout().template zeros<T>();
  const std::vector<double> ones = {1.0, 1.0};
  sampler.log_prob_gradient(params, chain, music, ones, replayed, {.begin = 0, .end = 3});
  double scale = 0, worst = 0;
  for (size_t i = 0; i < replayed.size(); ++i) {
    scale = std::max(scale, std::abs(static_cast<double>(replayed[i])));
    worst = std::max(worst, std::abs(static_cast<double>(scored[i] - replayed[i])));
  }
  EXPECT_GT(scale, 0.0);
  EXPECT_LE(worst, tolerance * scale);
  // Three steps are not five: the range is the one asked for.
  Buffer<T> whole = model.layout().template zeros<T>();
  sampler.log_prob_gradient(params, chain, music, ones, whole);
  double off = 0;
  for (size_t i = 0; i < whole.size(); ++i)
    off = std::max(off, std::abs(static_cast<double>(whole[i] - scored[i])));
  EXPECT_GT(off, 1e-3 * scale);
  options.score_steps = 6;
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(sampler.sample(params, music, 9, options), "score steps");
}

TEST(Sampler, TheScoreGradientWhileSamplingIsTheReplaysForAdvantagesOne) {
  expect_score_gradient_is_the_replays<double>(1e-12);
  expect_score_gradient_is_the_replays<float>(1e-5);
}

// A step range replays only its steps: the gradients of two ranges that split the chain
// add up to the whole chain's (in double, to rounding), and each returns its steps'
// log-probabilities in Chain::log_probs' order.
TEST(Sampler, GradientsOfStepRangesAddUpToTheWholeChain) {
  const Denoiser<double> model(tiny_config(kFrames));
  const Buffer<double> params = jittered_params<double>(model.layout(), 4);
  nn::ThreadPool pool(2);
  Sampler<double> sampler(model, pool, SamplerConfig{.steps = 5});
  const Md music = random_matrix(2 * kFrames, kMusicChannels, 6);
  const Chain<double> chain = sampler.sample(params, music, 8);
  const std::vector<double> advantages = {0.8, -1.3};
  Buffer<double> whole = model.layout().zeros<double>();
  Buffer<double> split = model.layout().zeros<double>();
  Buffer<double> head = model.layout().zeros<double>();
  sampler.log_prob_gradient(params, chain, music, advantages, whole);
  const std::vector<double> first = sampler.log_prob_gradient(params, chain, music, advantages, head, {.begin = 0, .end = 3});
  split = head;
  const std::vector<double> rest = sampler.log_prob_gradient(params, chain, music, advantages, split, {.begin = 3});
  ASSERT_EQ(first.size(), 3u * 2u);
  ASSERT_EQ(rest.size(), 2u * 2u);
  for (size_t i = 0; i < first.size(); ++i) EXPECT_DOUBLE_EQ(first[i], chain.log_probs[i]);
  for (size_t i = 0; i < rest.size(); ++i) EXPECT_DOUBLE_EQ(rest[i], chain.log_probs[first.size() + i]);
  double scale = 0, worst = 0, head_off = 0;
  for (size_t i = 0; i < whole.size(); ++i) {
    scale = std::max(scale, std::abs(whole[i]));
    worst = std::max(worst, std::abs(split[i] - whole[i]));
    head_off = std::max(head_off, std::abs(head[i] - whole[i]));
  }
  EXPECT_GT(scale, 0.0);
  EXPECT_LE(worst, 1e-10 * scale);
  EXPECT_GT(head_off, 1e-3 * scale);  // the last two steps do contribute
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(sampler.log_prob_gradient(params, chain, music, advantages, head, {.begin = 4, .end = 6}), "step range");
}

TEST(Sampler, LogProbIsTheGaussianDensityOfTheGuidedStep) {
  // Everything recomputed by hand for step k from plain single-workspace Denoiser calls and
  // the eps formulation of docs/method.md.
  const DenoiserConfig config = tiny_config(kFrames);
  const Denoiser<double> model(config);
  const Buffer<double> params = jittered_params<double>(model.layout(), 5);
  nn::ThreadPool pool(2);
  const SamplerConfig sampler_config{.steps = 10, .eta = 1.0, .guidance = 2.0};
  Sampler<double> sampler(model, pool, sampler_config);
  const Md music = random_matrix(2 * kFrames, kMusicChannels, 6);
  const Chain<double> chain = sampler.sample(params, music, 3);
  const NoiseSchedule schedule = cosine_schedule();
  for (const int k : {0, 4, 9}) {
    const int t = chain.timesteps[k], t_prev = chain.timesteps[k + 1];
    const Md& x_t = chain.latents[k];
    const std::vector<int> ts = {t, t};
    Denoiser<double>::Workspace ws;
    const std::vector<uint8_t> keep = {1, 1}, drop = {0, 0};
    const Md cond = model.forward(params, x_t, ts, music, keep, {}, ws);
    const Md uncond = model.forward(params, x_t, ts, music, drop, {}, ws);
    const Md x0 = (uncond + 2.0 * (cond - uncond)).cwiseMax(-1.0).cwiseMin(1.0);
    const double a_t = schedule.alpha_bar[t], a_prev = schedule.alpha_bar[t_prev];
    const double sigma2 = (1 - a_prev) / (1 - a_t) * (1 - a_t / a_prev);
    const Md eps = (x_t - std::sqrt(a_t) * x0) / std::sqrt(1 - a_t);
    const Md mean = std::sqrt(a_prev) * x0 + std::sqrt(1 - a_prev - sigma2) * eps;
    for (Index s = 0; s < 2; ++s) {
      const Md d = chain.latents[k + 1].middleRows(s * kFrames, kFrames) -
                   mean.middleRows(s * kFrames, kFrames);
      double density = 0;
      for (Index i = 0; i < d.size(); ++i)
        density += -d.data()[i] * d.data()[i] / (2 * sigma2) - 0.5 * std::log(sigma2) -
                   0.5 * std::log(2 * std::numbers::pi);
      EXPECT_NEAR(chain.log_prob(k, s), density / static_cast<double>(d.size()), 1e-9)
          << "step " << k << " sequence " << s;
    }
  }
}

TEST(Sampler, LogProbGradientMatchesFiniteDifferences) {
  const Denoiser<double> model(tiny_config(kFrames));
  Buffer<double> params = jittered_params<double>(model.layout(), 9);
  nn::ThreadPool pool(2);
  Sampler<double> sampler(model, pool, SamplerConfig{.steps = 3});
  const Md music = random_matrix(2 * kFrames, kMusicChannels, 10);
  const Chain<double> chain = sampler.sample(params, music, 5);
  const std::vector<double> advantages = {1.5, -0.7};
  // Many predictions are clamped and many are not: the check covers both sides of the clamp.
  Index clamped = 0;
  for (Index i = 0; i < chain.x0_hat.size(); ++i)
    clamped += std::abs(chain.x0_hat.data()[i]) == 1.0;
  std::printf("  clamped at the last step: %ld of %ld\n", static_cast<long>(clamped),
              static_cast<long>(chain.x0_hat.size()));
  EXPECT_GT(clamped, chain.x0_hat.size() / 10);
  EXPECT_LT(clamped, 9 * chain.x0_hat.size() / 10);
  testing::check_chain_gradient(sampler, model.layout(), params, chain, music, advantages);
}

}  // namespace
}  // namespace dancerl::diffusion
