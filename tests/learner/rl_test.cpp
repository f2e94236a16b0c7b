// The learner's maths: per-track reward normalization against hand-computed statistics
// (fallback included), and the policy-gradient update against a reference computation of
// eq. 4 done sample by sample with a hand-written Adam step.

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <set>

#include "core/common/binary_io.hpp"
#include "core/common/checksum.hpp"

#include "learner/advantage.hpp"
#include "learner/learner.hpp"
#include "learner/rl_state.hpp"
#include "learner/rl_update.hpp"
#include "tests/diffusion/diffusion_test_util.hpp"

namespace dancerl::learner {
namespace {

TEST(StatTracker, FallsBackToBatchStatisticsUntilATrackHasEnough) {
  StatTracker tracker({.buffer = 4, .min_count = 3, .clip = 5.0, .epsilon = 1e-6});
  // Batch 1: track a has 2 rewards, b has 1: all use the batch's mean 2 and std sqrt(2/3).
  const std::vector<std::string> t1 = {"a", "a", "b"};
  const std::vector<double> r1 = {1, 2, 3};
  int fallbacks = 0;
  const std::vector<double> a1 = tracker.update(t1, r1, &fallbacks);
  EXPECT_EQ(fallbacks, 3);
  const double sd = std::sqrt(2.0 / 3.0);
  for (size_t i = 0; i < 3; ++i) EXPECT_NEAR(a1[i], (r1[i] - 2.0) / (sd + 1e-6), 1e-12);

  // Batch 2: a now holds {1, 2, 5} (3 >= min_count): its own mean 8/3, std sqrt(26/9);
  // b holds {3, 0}: still the batch statistics of {5, 0} (mean 2.5, std 2.5).
  const std::vector<std::string> t2 = {"a", "b"};
  const std::vector<double> r2 = {5, 0};
  const std::vector<double> a2 = tracker.update(t2, r2, &fallbacks);
  EXPECT_EQ(fallbacks, 1);
  EXPECT_NEAR(a2[0], (5 - 8.0 / 3.0) / (std::sqrt(26.0 / 9.0) + 1e-6), 1e-12);
  EXPECT_NEAR(a2[1], (0 - 2.5) / (2.5 + 1e-6), 1e-12);

  // The buffer keeps the last 4: a = {2, 5, 7, 9} after two more.
  const std::vector<std::string> t3 = {"a", "a"};
  const std::vector<double> r3 = {7, 9};
  tracker.update(t3, r3);
  const std::deque<double>& a = tracker.buffers().at("a");
  EXPECT_EQ(std::vector<double>(a.begin(), a.end()), (std::vector<double>{2, 5, 7, 9}));
}

TEST(StatTracker, ClipsAdvantagesAtFive) {
  StatTracker tracker({.buffer = 200, .min_count = 200, .clip = 5.0, .epsilon = 1e-6});
  std::vector<std::string> tracks(101, "a");
  std::vector<double> rewards(101, 0.0);
  rewards[0] = 1000.0;  // z = (1000 - 9.9) / 98.5 ~ 10
  const std::vector<double> adv = tracker.update(tracks, rewards);
  EXPECT_DOUBLE_EQ(adv[0], 5.0);
  EXPECT_LT(adv[1], 0.0);
}

TEST(StatTracker, WithRanksDependsOnlyOnTheOrderOfTheRewards) {
  const AdvantageConfig config{.buffer = 8, .min_count = 4, .clip = 5.0, .epsilon = 1e-6, .ranks = true};
  const std::vector<std::string> tracks(4, "a");
  // Mid-ranks {0.5, 0.5, 2, 3} (the two zeros tie): mean 1.5, std sqrt(1.125).
  StatTracker heavy(config), mild(config);
  const std::vector<double> a = heavy.update(tracks, std::vector<double>{0, 0, 1, 1000});
  const std::vector<double> b = mild.update(tracks, std::vector<double>{-3, -3, 1, 2});
  const double sd = std::sqrt(1.125) + 1e-6;
  const std::vector<double> expected = {-1 / sd, -1 / sd, 0.5 / sd, 1.5 / sd};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(a[i], expected[i], 1e-12) << i;
    EXPECT_NEAR(b[i], expected[i], 1e-12) << i;
  }
  // Without ranks the outlier pulls the others together: the reward 1 falls below the mean.
  StatTracker plain({.buffer = 8, .min_count = 4, .clip = 5.0, .epsilon = 1e-6});
  EXPECT_NEAR(plain.update(tracks, std::vector<double>{0, 0, 1, 1000})[2], -0.5758, 1e-3);
  // All equal: no order, no advantage.
  StatTracker same(config);
  for (const double v : same.update(tracks, std::vector<double>{2, 2, 2, 2})) EXPECT_EQ(v, 0.0);
}

TEST(MeanStd, IsThePopulationStatistic) {
  const std::vector<double> v = {2, 4, 4, 4, 5, 5, 7, 9};
  const MeanStd s = mean_std(v);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_DOUBLE_EQ(s.std, 2.0);
}

// A batch of real chains of the tiny model on 8-frame sequences.
struct Batch {
  diffusion::DenoiserConfig config = diffusion::testing::tiny_config(8);
  // No clamp: its gradient switches at |x0| = 1, where float rounding of the two
  // computations could land on either side.
  diffusion::SamplerConfig sampler{.steps = 4, .eta = 1.0, .guidance = 2.0, .clamp = false};
  std::vector<Sample> samples;
  std::vector<double> advantages;
  nn::Buffer<float> params;
};

Batch make_batch(nn::ThreadPool& pool, int count) {
  Batch b;
  const diffusion::Denoiser<float> model(b.config);
  b.params = diffusion::testing::jittered_params<float>(model.layout(), 3);
  diffusion::Sampler<float> sampler(model, pool, b.sampler);
  for (int s = 0; s < count; ++s) {
    Sample sample;
    sample.track_id = "t" + std::to_string(s % 2);
    sample.music = nn::testing::random_matrix(b.config.frames, b.config.music_channels, 100 + static_cast<uint64_t>(s)).cast<float>();
    const auto chain = sampler.sample(b.params, sample.music, 40 + static_cast<uint64_t>(s));
    sample.latents = chain.latents;
    sample.log_probs = chain.log_probs;
    b.samples.push_back(std::move(sample));
    b.advantages.push_back(0.7 * s - 1.2);
  }
  return b;
}

TEST(PolicyGradient, GradientEqualsASampleBySampleReferenceOfEquation4) {
  nn::ThreadPool pool(2);
  const Batch b = make_batch(pool, 5);
  // In double: the batched replay (chunks of 3 + 2 chains) against each sample alone.
  const diffusion::Denoiser<double> model(b.config);
  const nn::Buffer<double> params(b.params.begin(), b.params.end());
  nn::Buffer<double> reference(params.size(), 0.0);
  for (size_t s = 0; s < b.samples.size(); ++s) {
    nn::Buffer<double> g;
    const std::vector<double> one = {b.advantages[s]};
    policy_gradient<double>(model, b.sampler, pool, 1, std::span<const Sample>(&b.samples[s], 1), one,
                            params, g);
    for (size_t i = 0; i < g.size(); ++i) reference[i] += g[i] / 5.0;  // J averages over B
  }
  nn::Buffer<double> chunked;
  policy_gradient<double>(model, b.sampler, pool, 3, b.samples, b.advantages, params, chunked);
  double scale = 0, worst = 0;
  for (const double g : reference) scale = std::max(scale, std::abs(g));
  for (size_t i = 0; i < reference.size(); ++i) worst = std::max(worst, std::abs(chunked[i] - reference[i]) / scale);
  EXPECT_GT(scale, 0.0);
  EXPECT_LE(worst, 1e-10) << "worst relative difference " << worst;

  // The float gradient the learner uses is close to it: steps near t = 0 have a small
  // sigma, and 1/sigma^2 amplifies float rounding of the mean.
  const diffusion::Denoiser<float> model_f(b.config);
  nn::Buffer<float> g_float;
  policy_gradient<float>(model_f, b.sampler, pool, 3, b.samples, b.advantages, b.params, g_float);
  double worst_f = 0;
  for (size_t i = 0; i < reference.size(); ++i) worst_f = std::max(worst_f, std::abs(g_float[i] - reference[i]) / scale);
  EXPECT_LE(worst_f, 1e-2) << "float vs double " << worst_f;
}

// --skip-final-steps K: the sum over k stops K steps before x_0; the reference is the
// sampler's gradient over the leading steps of each chain, averaged over the batch.
TEST(PolicyGradient, SkippedFinalStepsAreLeftOutOfTheSum) {
  nn::ThreadPool pool(2);
  const Batch b = make_batch(pool, 3);
  const diffusion::Denoiser<double> model(b.config);
  const nn::Buffer<double> params(b.params.begin(), b.params.end());
  diffusion::Sampler<double> sampler(model, pool, b.sampler);
  nn::Buffer<double> reference(params.size(), 0.0);
  for (size_t s = 0; s < b.samples.size(); ++s) {
    diffusion::Chain<double> chain;
    chain.sequences = 1;
    chain.frames = b.config.frames;
    chain.timesteps = diffusion::ddim_timesteps(b.sampler.train_steps, b.sampler.steps);
    for (const auto& latent : b.samples[s].latents) chain.latents.push_back(latent.cast<double>());
    nn::Buffer<double> g(params.size(), 0.0);
    const std::vector<double> one = {b.advantages[s]};
    sampler.log_prob_gradient(params, chain, b.samples[s].music.cast<double>(), one, g,
                              {.begin = 0, .end = b.sampler.steps - 1});
    for (size_t i = 0; i < g.size(); ++i) reference[i] += g[i] / 3.0;
  }
  nn::Buffer<double> skipped, every;
  double worst_diff = 0;
  policy_gradient<double>(model, b.sampler, pool, 2, b.samples, b.advantages, params, skipped, &worst_diff, 1);
  policy_gradient<double>(model, b.sampler, pool, 2, b.samples, b.advantages, params, every);
  double scale = 0, worst = 0, off = 0;
  for (size_t i = 0; i < reference.size(); ++i) {
    scale = std::max(scale, std::abs(reference[i]));
    worst = std::max(worst, std::abs(skipped[i] - reference[i]));
    off = std::max(off, std::abs(every[i] - reference[i]));
  }
  EXPECT_GT(scale, 0.0);
  EXPECT_LE(worst, 1e-10 * scale);
  EXPECT_GT(off, 1e-3 * scale);
  EXPECT_LT(worst_diff, 1e-3);
}

// The actors' score gradients (back-propagated while sampling, over the steps the gradient
// sums) in place of the replay: for some of the samples, the rest replayed, the same gradient
// and objective as replaying them all, up to float rounding.
TEST(PolicyGradient, TheActorsScoreGradientsStandInForTheReplay) {
  nn::ThreadPool pool(2);
  Batch b = make_batch(pool, 5);
  const diffusion::Denoiser<float> model(b.config);
  nn::Buffer<float> replayed;
  double replay_diff = 0;
  GradientChecks all;
  const double replay_objective = policy_gradient<float>(
      model, b.sampler, pool, 2, b.samples, b.advantages, b.params, replayed, &replay_diff, 1,
      &all);
  EXPECT_EQ(all.replayed, 5);
  EXPECT_EQ(all.verified, 0);
  EXPECT_TRUE(std::isnan(all.score_gradient_diff));
  diffusion::Sampler<float> sampler(model, pool, b.sampler);
  for (size_t s = 0; s < b.samples.size(); s += 2) {
    Sample& sample = b.samples[s];
    sample.score_gradient.assign(replayed.size(), 0.0F);
    diffusion::SampleOptions<float> options;
    options.score_gradient = sample.score_gradient;
    options.score_steps = b.sampler.steps - 1;
    const auto chain = sampler.sample(b.params, sample.music, 40 + s, options);
    ASSERT_EQ(chain.log_probs, sample.log_probs);  // the same chain
  }
  auto expect_the_replays = [&](const nn::Buffer<float>& g, double objective) {
    double scale = 0, worst = 0;
    for (size_t i = 0; i < replayed.size(); ++i) {
      scale = std::max(scale, static_cast<double>(std::abs(replayed[i])));
      worst = std::max(worst, static_cast<double>(std::abs(g[i] - replayed[i])));
    }
    EXPECT_GT(scale, 0.0);
    EXPECT_LE(worst, 1e-4 * scale);
    EXPECT_NEAR(objective, replay_objective, 1e-6 * std::abs(replay_objective));
  };
  nn::Buffer<float> mixed;
  GradientChecks unchecked;
  expect_the_replays(mixed, policy_gradient<float>(model, b.sampler, pool, 2, b.samples,
                                                   b.advantages, b.params, mixed, nullptr, 1,
                                                   &unchecked));
  EXPECT_EQ(unchecked.replayed, 2);
  EXPECT_EQ(unchecked.verified, 0);

  // Checked: the first sample with a gradient is replayed alone and agrees.
  GradientChecks checked{.verify = 1};
  double checked_diff = 0;
  expect_the_replays(mixed, policy_gradient<float>(model, b.sampler, pool, 2, b.samples,
                                                   b.advantages, b.params, mixed, &checked_diff, 1,
                                                   &checked));
  EXPECT_EQ(checked.verified, 1);
  EXPECT_EQ(checked.replayed, 2);
  EXPECT_LT(checked.score_gradient_diff, 1e-4);
  EXPECT_FALSE(checked.mismatch);
  EXPECT_LT(checked_diff, kLogProbTolerance);

  // A wrong gradient from the checked sample's actor: every chain is replayed instead, so
  // the step is the replay's all the same; an unchecked wrong one would have moved it.
  for (float& g : b.samples[0].score_gradient) g = -g;
  GradientChecks caught{.verify = 1};
  expect_the_replays(mixed, policy_gradient<float>(model, b.sampler, pool, 2, b.samples,
                                                   b.advantages, b.params, mixed, nullptr, 1,
                                                   &caught));
  EXPECT_TRUE(caught.mismatch);
  EXPECT_GT(caught.score_gradient_diff, 1.0);
  EXPECT_EQ(caught.replayed, 4);
}

TEST(SkipFinalSteps, AllOrNegativeStepsAreRefusedBeforeAnythingStarts) {
  for (const int skip : {-1, 50, 60}) {
    LearnerOptions o;
    o.run = "bad-skip";
    o.skip_final_steps = skip;
    const std::atomic<bool> stop{false};
    const auto r = run_learner(o, stop);
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("--skip-final-steps must lie in 0 .. --ddim-steps - 1 (49), got " + std::to_string(skip)),
              std::string::npos) << r.error().message;
  }
}

TEST(PolicyGradient, UpdateIsOneAdamStepOnMinusTheGradient) {
  nn::ThreadPool pool(2);
  const Batch b = make_batch(pool, 5);
  const diffusion::Denoiser<float> model(b.config);
  UpdateConfig config;
  config.max_grad_norm = 0;  // the reference below does not clip
  config.chunk = 3;
  config.adam.learning_rate = 1e-3;
  // Reference: the gradient, negated, through a hand-written first Adam step in double.
  nn::Buffer<float> g;
  policy_gradient<float>(model, b.sampler, pool, config.chunk, b.samples, b.advantages, b.params, g);
  std::vector<double> expected_delta(b.params.size());
  const double lr = config.adam.learning_rate, b1 = 0.9, b2 = 0.999, eps = config.adam.epsilon;
  for (size_t i = 0; i < g.size(); ++i) {
    const double grad = -static_cast<double>(g[i]);
    const double m_hat = (1 - b1) * grad / (1 - b1), v_hat = (1 - b2) * grad * grad / (1 - b2);
    expected_delta[i] = -lr * m_hat / (std::sqrt(v_hat) + eps);
  }
  nn::Buffer<float> params = b.params;
  nn::AdamState<float> adam;
  const UpdateReport r = policy_gradient_step(model, b.sampler, pool, config, b.samples, b.advantages, params, adam);
  ASSERT_FALSE(r.skipped);
  EXPECT_LT(r.max_log_prob_diff, 1e-3);  // the replay reproduces the recorded chain
  double worst = 0;
  for (size_t i = 0; i < params.size(); ++i) {
    const double delta = static_cast<double>(params[i]) - static_cast<double>(b.params[i]);
    // float parameters round the step to ~1e-7 of the parameter itself
    const double ulp = 2e-7 * std::max(1.0, std::abs(static_cast<double>(b.params[i])));
    worst = std::max(worst, std::max(0.0, std::abs(delta - expected_delta[i]) - ulp) / lr);
  }
  EXPECT_LE(worst, 1e-5) << "worst difference / lr " << worst;
  EXPECT_EQ(adam.step, 1);
}

// End to end, the update optimizes what it is given: a toy reward (the mean of one channel
// of x0) rises over a few on-policy iterations of sample -> batch-normalized advantage ->
// step, and falls with the advantage's sign flipped. (A sign error or a gradient through the
// wrong latent would leave it flat or move it the other way.)
TEST(PolicyGradient, OnPolicyUpdatesRaiseAToyReward) {
  nn::ThreadPool pool(2);
  const diffusion::DenoiserConfig config = diffusion::testing::tiny_config(8);
  const diffusion::SamplerConfig sampler_config{.steps = 4, .eta = 1.0, .guidance = 2.0, .clamp = false};
  const diffusion::Denoiser<float> model(config);
  const Matrix<float> music = nn::testing::random_matrix(config.frames, config.music_channels, 5).cast<float>();
  constexpr int kChannel = 5, kBatch = 16, kIterations = 8;
  auto train = [&](double sign) {
    nn::Buffer<float> params = diffusion::testing::jittered_params<float>(model.layout(), 3);
    nn::AdamState<float> adam;
    UpdateConfig update;
    update.adam.learning_rate = 5e-4;
    diffusion::Sampler<float> sampler(model, pool, sampler_config);
    std::vector<double> means;
    for (int it = 0; it < kIterations; ++it) {
      std::vector<Sample> samples(kBatch);
      std::vector<double> rewards(kBatch), advantages(kBatch);
      for (int s = 0; s < kBatch; ++s) {
        const auto chain = sampler.sample(params, music, 1000 * static_cast<uint64_t>(it) + static_cast<uint64_t>(s));
        samples[s].track_id = "toy";
        samples[s].music = music;
        samples[s].latents = chain.latents;
        samples[s].log_probs = chain.log_probs;
        rewards[s] = chain.latents.back().col(kChannel).cast<double>().mean();
      }
      const MeanStd stats = mean_std(rewards);
      for (int s = 0; s < kBatch; ++s) advantages[s] = sign * (rewards[s] - stats.mean) / (stats.std + 1e-6);
      means.push_back(stats.mean);
      const UpdateReport r = policy_gradient_step(model, sampler_config, pool, update, samples, advantages, params, adam);
      EXPECT_FALSE(r.skipped);
    }
    return means;
  };
  const std::vector<double> up = train(+1.0), down = train(-1.0);
  auto mean_of = [](const std::vector<double>& v, size_t from, size_t to) {
    double sum = 0;
    for (size_t i = from; i < to; ++i) sum += v[i];
    return sum / static_cast<double>(to - from);
  };
  const double up_gain = mean_of(up, kIterations - 3, kIterations) - mean_of(up, 0, 3);
  const double down_gain = mean_of(down, kIterations - 3, kIterations) - mean_of(down, 0, 3);
  EXPECT_GT(up_gain, 0.0);
  EXPECT_LT(down_gain, 0.0);
  EXPECT_GT(up_gain - down_gain, 0.2) << "up " << up_gain << ", down " << down_gain;
}

TEST(AntiFreezing, TheRewardComesFromTheChosenSource) {
  const std::vector<std::pair<std::string, double>> metrics = {
      {"penetration_rate", 3.0}, {"r_anti_velocity", 0.25}, {"magnitude", 0.5}};
  EXPECT_EQ(anti_freezing_reward("r_anti", 0.75, metrics), 0.75);
  EXPECT_EQ(anti_freezing_reward("r_anti_velocity", 0.75, metrics), 0.25);
  EXPECT_EQ(anti_freezing_reward("magnitude", 0.75, metrics), 0.5);
  EXPECT_FALSE(anti_freezing_reward("magnitude", 0.75, {{"pfc", 1.0}}).has_value());
  EXPECT_FALSE(anti_freezing_reward("penetration_rate", 0.75, metrics).has_value());
}

TEST(Imitation, TheRewardComesFromTheChosenSource) {
  const std::vector<std::pair<std::string, double>> metrics = {{"penetration_rate", 3.0}, {"magnitude", 0.5}};
  EXPECT_EQ(imitation_reward("r_imit", 0.75, metrics), 0.75);
  EXPECT_EQ(imitation_reward("penetration", 0.75, metrics), -3.0);
  EXPECT_FALSE(imitation_reward("penetration", 0.75, {{"magnitude", 0.5}}).has_value());
  EXPECT_FALSE(imitation_reward("magnitude", 0.75, metrics).has_value());
  EXPECT_FALSE(imitation_reward("self_contact", 0.75, metrics).has_value());
  EXPECT_EQ(imitation_reward("self_contact", 0.75, {{"self_contact_force", 0.25}}), -0.25);
}

TEST(Imitation, AnUnknownSourceIsRefusedBeforeAnythingStarts) {
  LearnerOptions o;
  o.run = "bad-imitation";
  o.imitation = "pfc";
  const std::atomic<bool> stop{false};
  const auto r = run_learner(o, stop);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("--imitation must be r_imit, penetration or self_contact, got 'pfc'"), std::string::npos)
      << r.error().message;
}

TEST(ContactWeight, ANonFiniteWeightIsRefusedBeforeAnythingStarts) {
  LearnerOptions o;
  o.run = "bad-contact-weight";
  o.contact_weight = std::nan("");
  const std::atomic<bool> stop{false};
  const auto r = run_learner(o, stop);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("--contact-weight must be finite"), std::string::npos) << r.error().message;
}

TEST(MagnitudeWeight, ANonFiniteWeightIsRefusedBeforeAnythingStarts) {
  LearnerOptions o;
  o.run = "bad-magnitude-weight";
  o.magnitude_weight = std::numeric_limits<double>::infinity();
  const std::atomic<bool> stop{false};
  const auto r = run_learner(o, stop);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("--magnitude-weight must be finite"), std::string::npos) << r.error().message;
}

TEST(MagnitudeWeight, IsRefusedBesideAnAntiFreezingAdvantageMadeOfTheMagnitude) {
  LearnerOptions o;
  o.run = "magnitude-twice";
  o.anti_freezing = "magnitude";
  o.magnitude_weight = 0.5;
  const std::atomic<bool> stop{false};
  const auto r = run_learner(o, stop);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("with --anti-freezing magnitude"), std::string::npos) << r.error().message;
}

TEST(ShuffledAdvantages, APermutationWithinEachTrackSeededAndNotTheIdentity) {
  const std::vector<std::string> tracks = {"a", "b", "a", "b", "a", "b", "a", "b"};
  const std::vector<double> adv = {1, 10, 2, 20, 3, 30, 4, 40};
  const std::vector<double> out = shuffled_within_tracks(tracks, adv, 7);
  ASSERT_EQ(out.size(), adv.size());
  std::multiset<double> a_in, a_out, b_in, b_out;
  for (size_t i = 0; i < adv.size(); ++i) {
    (tracks[i] == "a" ? a_in : b_in).insert(adv[i]);
    (tracks[i] == "a" ? a_out : b_out).insert(out[i]);
  }
  EXPECT_EQ(a_in, a_out);  // each track keeps its own advantages
  EXPECT_EQ(b_in, b_out);
  EXPECT_EQ(shuffled_within_tracks(tracks, adv, 7), out);  // seeded
  EXPECT_NE(shuffled_within_tracks(tracks, adv, 8), out);  // by the seed
  int moved_over_seeds = 0;
  for (uint64_t seed = 0; seed < 8; ++seed) moved_over_seeds += shuffled_within_tracks(tracks, adv, seed) != adv;
  EXPECT_GE(moved_over_seeds, 6);  // a 4-element shuffle is the identity with probability 1/24 per track
}

TEST(PolicyGradient, ANonFiniteAdvantageSkipsTheStepAndKeepsTheWeights) {
  nn::ThreadPool pool(1);
  Batch b = make_batch(pool, 2);
  const diffusion::Denoiser<float> model(b.config);
  b.advantages[1] = std::nan("");
  nn::Buffer<float> params = b.params;
  nn::AdamState<float> adam;
  const UpdateReport r = policy_gradient_step(model, b.sampler, pool, {}, b.samples, b.advantages, params, adam);
  EXPECT_TRUE(r.skipped);
  EXPECT_TRUE(params == b.params);
}

// States written before the learner id (format 3), the magnitude tracker (format 2: three
// trackers) and the contact tracker (format 1: two) still load, without those; an unknown
// format is refused by number.
TEST(RlState, ReadsTheFormatsBeforeTheContactAndMagnitudeTrackers) {
  const std::string path = ::testing::TempDir() + "/dancerl_rl_state_v1_" + std::to_string(getpid());
  RlState s;
  s.run_id = "old";
  s.model.config = diffusion::testing::tiny_config(8);
  s.model.normalizer = diffusion::testing::synthetic_normalizer();
  s.model.state.params.assign(static_cast<size_t>(diffusion::Denoiser<float>(s.model.config).parameter_count()), 0.5f);
  s.imit_buffers["t01"] = {0.5};
  ASSERT_TRUE(save_rl_state(path, s).has_value());
  auto bytes = read_file_bytes(path);
  ASSERT_TRUE(bytes.has_value());
  // Format 2 is format 3 without the last tracker (here an empty one: u32 0), format 1 without
  // the last two; each then its CRC.
  auto with_format_and_crc = [](std::vector<std::byte> v, uint32_t format) {
    std::memcpy(v.data() + 8, &format, 4);
    const uint32_t crc = crc32(v);
    const auto* c = reinterpret_cast<const std::byte*>(&crc);
    v.insert(v.end(), c, c + 4);
    return v;
  };
  // Format 5 is format 6 without the style tracker (u32 0) and the dance prior (u64 0), format
  // 4 without the FGD tracker either, format 3 without the learner id (u64) either.
  auto as_format = [&](uint32_t format) {
    const long trackers_cut = format >= 3 ? 0 : 3 - static_cast<long>(format);
    const long cut =
        (format >= 6 ? 0 : 12) + (format >= 5 ? 0 : 4) + (format >= 4 ? 0 : 8) + 4 * trackers_cut;
    return with_format_and_crc(std::vector<std::byte>(bytes->begin(), bytes->end() - 4 - cut),
                               format);
  };
  for (const uint32_t format : {1u, 2u, 3u, 4u, 5u}) {
    ASSERT_TRUE(write_file_atomic(path, as_format(format)).has_value());
    const auto old = load_rl_state(path);
    ASSERT_TRUE(old.has_value()) << "format " << format << ": " << old.error().message;
    EXPECT_EQ(old->run_id, "old");
    EXPECT_EQ(old->imit_buffers.at("t01"), s.imit_buffers.at("t01"));
    EXPECT_TRUE(old->contact_buffers.empty());
    EXPECT_TRUE(old->magnitude_buffers.empty());
    EXPECT_TRUE(old->fgd_buffers.empty());
    EXPECT_TRUE(old->style_buffers.empty());
    EXPECT_TRUE(old->style_prior.empty());
    if (format < 4) {
      EXPECT_EQ(old->learner_id, 0u);  // a resumed learner draws one
    }
  }
  // A format-2 file read as format 3 lacks the last tracker.
  {
    std::vector<std::byte> v = as_format(2);
    v.resize(v.size() - 4);
    ASSERT_TRUE(write_file_atomic(path, with_format_and_crc(std::move(v), 3)).has_value());
    const auto short_file = load_rl_state(path);
    ASSERT_FALSE(short_file.has_value());
    EXPECT_NE(short_file.error().message.find("truncated reward statistics"), std::string::npos)
        << short_file.error().message;
  }
  ASSERT_TRUE(write_file_atomic(path, as_format(7)).has_value());
  const auto unknown = load_rl_state(path);
  ASSERT_FALSE(unknown.has_value());
  EXPECT_NE(unknown.error().message.find("unsupported learner state format 7"), std::string::npos)
      << unknown.error().message;
  std::remove(path.c_str());
}

TEST(RlState, RoundTripsAndRefusesCorruptFiles) {
  const std::string path = ::testing::TempDir() + "/dancerl_rl_state_" + std::to_string(getpid());
  RlState s;
  s.run_id = "r1";
  s.seed = 9;
  s.version = 4;
  s.model.config = diffusion::testing::tiny_config(8);
  s.model.normalizer = diffusion::testing::synthetic_normalizer();
  const diffusion::Denoiser<float> model(s.model.config);
  s.model.state.params = diffusion::testing::jittered_params<float>(model.layout(), 1);
  s.model.state.adam = nn::AdamState<float>::zeros(model.parameter_count());
  s.model.state.adam.step = 4;
  s.imit_buffers["t01"] = {0.5, 0.25};
  s.anti_buffers["t01"] = {3.0};
  s.contact_buffers["t02"] = {-0.125, -0.5};
  s.magnitude_buffers["t03"] = {0.375};
  s.fgd_buffers["t04"] = {-2.5, -0.75};
  s.learner_id = 0xfedcba9876543210ULL;
  s.style_buffers["t05"] = {0.625};
  s.style_prior = {std::byte{1}, std::byte{2}, std::byte{3}};  // stored as is
  ASSERT_TRUE(save_rl_state(path, s).has_value());
  const auto loaded = load_rl_state(path);
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  EXPECT_EQ(loaded->run_id, "r1");
  EXPECT_EQ(loaded->version, 4u);
  EXPECT_TRUE(loaded->model.state.params == s.model.state.params);
  EXPECT_EQ(loaded->model.state.adam.step, 4);
  EXPECT_EQ(loaded->imit_buffers.at("t01"), s.imit_buffers.at("t01"));
  EXPECT_EQ(loaded->anti_buffers.at("t01"), s.anti_buffers.at("t01"));
  EXPECT_EQ(loaded->contact_buffers, s.contact_buffers);
  EXPECT_EQ(loaded->magnitude_buffers, s.magnitude_buffers);
  EXPECT_EQ(loaded->fgd_buffers, s.fgd_buffers);
  EXPECT_EQ(loaded->learner_id, s.learner_id);
  EXPECT_EQ(loaded->style_buffers, s.style_buffers);
  EXPECT_EQ(loaded->style_prior, s.style_prior);

  auto bytes = read_file_bytes(path);
  ASSERT_TRUE(bytes.has_value());
  (*bytes)[bytes->size() / 2] ^= std::byte{1};
  ASSERT_TRUE(write_file_atomic(path, *bytes).has_value());
  const auto corrupt = load_rl_state(path);
  ASSERT_FALSE(corrupt.has_value());
  EXPECT_NE(corrupt.error().message.find("bad checksum"), std::string::npos);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace dancerl::learner
