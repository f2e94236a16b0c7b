// evaluator/evaluation: the fixed-seed evaluation on domain types (no bus, no database; the
// test binary links dancerl_evaluation alone, without Fast DDS). Which windows are sampled,
// what is averaged, the same numbers at every call, and the refusal of a catalog with no
// test window.

#include "evaluator/evaluation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include "core/diffusion/denoiser.hpp"

namespace dancerl::evaluator {
namespace {

constexpr long kFrames = 60;  // 2 s windows keep the scoring short

// The tiny preset with every parameter 0.01 and a [-1, 1] motion normalizer, sampled in 2
// DDIM steps.
diffusion::Checkpoint tiny_model() {
  diffusion::Checkpoint model;
  model.config = diffusion::DenoiserConfig::tiny();
  model.config.frames = kFrames;
  model.normalizer =
      motion::MinMaxNormalizer(Eigen::VectorXd::Constant(model.config.motion_channels, -1.0),
                               Eigen::VectorXd::Constant(model.config.motion_channels, 1.0));
  model.state.params.assign(
      static_cast<size_t>(diffusion::Denoiser<float>(model.config).parameter_count()), 0.01f);
  return model;
}
const diffusion::SamplerConfig kSampler{.steps = 2, .eta = 1.0, .guidance = 2.0};

EvaluationTrack track(const std::string& id, const std::string& split, long frames) {
  EvaluationTrack t{.id = id, .split = split};
  t.features = nn::Matrix<float>::Random(frames, diffusion::kMusicChannels);
  for (double b = 0.25; b < frames / 30.0; b += 0.5) t.beat_times_s.push_back(b);
  return t;
}

std::map<std::string, double> by_name(const Evaluation& e) {
  return {e.metrics.begin(), e.metrics.end()};
}

TEST(Evaluation, SamplesEveryWindowOfTheTestTracksAlone) {
  // Two test tracks of at least one window, a train track and a test track too short.
  const std::vector<EvaluationTrack> tracks = {
      track("t15", "test", 2 * kFrames), track("t01", "train", 3 * kFrames),
      track("t16", "test", kFrames), track("t17", "test", kFrames - 1)};
  nn::ThreadPool pool(1);
  auto e = evaluate(tracks, tiny_model(), kSampler, {.windows_per_track = 3}, nullptr, pool);
  ASSERT_TRUE(e) << e.error().message;
  EXPECT_EQ(e->samples, 6);  // 3 windows of t15 and of t16
  const auto m = by_name(*e);
  for (const char* name : {"mean_r_imit", "mean_r_anti", "mean_r_policy", "fall_rate",
                           "penetration_rate", "magnitude"})
    EXPECT_TRUE(m.contains(name)) << name;
  EXPECT_GE(m.at("fall_rate"), 0.0);
  EXPECT_LE(m.at("fall_rate"), 1.0);
  EXPECT_GT(m.at("mean_r_imit"), 0.0);
  EXPECT_LE(m.at("mean_r_imit"), 1.0);
  EXPECT_FALSE(m.contains("div_k"));  // no ground truth given
}

TEST(Evaluation, FixedSeedsGiveTheSameNumbersAndAnotherSeedOthers) {
  const std::vector<EvaluationTrack> tracks = {track("t15", "test", kFrames + 30)};
  nn::ThreadPool pool(1);
  const diffusion::Checkpoint model = tiny_model();
  auto a = evaluate(tracks, model, kSampler, {.windows_per_track = 2, .seed = 7}, nullptr, pool);
  auto b = evaluate(tracks, model, kSampler, {.windows_per_track = 2, .seed = 7}, nullptr, pool);
  auto c = evaluate(tracks, model, kSampler, {.windows_per_track = 2, .seed = 8}, nullptr, pool);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->metrics, b->metrics);
  EXPECT_NE(by_name(*a).at("magnitude"), by_name(*c).at("magnitude"));
}

TEST(Evaluation, RefusesACatalogWithoutATestWindow) {
  const std::vector<EvaluationTrack> tracks = {track("t01", "train", 4 * kFrames),
                                               track("t17", "test", kFrames - 1)};
  nn::ThreadPool pool(1);
  auto e = evaluate(tracks, tiny_model(), kSampler, {}, nullptr, pool);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("no test track of one window"), std::string::npos);
}

}  // namespace
}  // namespace dancerl::evaluator
