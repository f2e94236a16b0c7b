// learner::pretrain through its API: a run stopped after 3 steps and resumed equals the
// uninterrupted 6-step run bit for bit (parameters, Adam moments, EMA, step), and the
// options' errors.

#include "learner/pretrain.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <span>

#include "learner/rl_state.hpp"
#include "tests/learner/learner_test_util.hpp"

namespace dancerl::learner {
namespace {

using testing::small_corpus;
using testing::temp_dir;

PretrainOptions tiny_run(const std::string& out) {
  PretrainOptions o;
  o.corpus_dir = small_corpus();
  o.out = out;
  o.preset = "tiny";
  o.steps = 6;
  o.batch = 2;
  o.threads = 1;
  o.checkpoint_every = 100;  // only at the stop and at the end
  o.warmup_steps = 2;
  o.validation_windows = 2;
  return o;
}

bool same_bits(const nn::Buffer<float>& a, const nn::Buffer<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

TEST(Pretrain, LearningRateWarmsUpThenDecays) {
  PretrainOptions o;
  o.learning_rate = 1e-3;
  o.warmup_steps = 10;
  o.steps = 110;
  o.final_lr_fraction = 0.1;
  EXPECT_DOUBLE_EQ(pretrain_learning_rate(o, 0), 1e-4);
  EXPECT_DOUBLE_EQ(pretrain_learning_rate(o, 9), 1e-3);
  EXPECT_NEAR(pretrain_learning_rate(o, 60), 1e-3 * (0.1 + 0.9 * 0.5), 1e-15);
  EXPECT_NEAR(pretrain_learning_rate(o, 110), 1e-4, 1e-15);
}

TEST(Pretrain, ResumedRunEqualsUninterruptedRunBitForBit) {
  ASSERT_FALSE(small_corpus().empty());
  const auto dir = temp_dir("resume");
  const PretrainOptions whole = tiny_run((dir / "whole.ckpt").string());
  const auto a = pretrain(whole);
  ASSERT_TRUE(a.has_value()) << a.error().message;
  EXPECT_EQ(a->step, 6);
  EXPECT_FALSE(a->interrupted);
  EXPECT_TRUE(std::isfinite(a->train.total));

  // Stopped after step 3 (as Ctrl-C does, through the stop flag), then resumed.
  PretrainOptions parts = tiny_run((dir / "parts.ckpt").string());
  std::atomic<bool> stop{false};
  const auto first = pretrain(parts, &stop, [&](int64_t step, int64_t, const auto&, double) {
    if (step == 3) stop.store(true);
  });
  ASSERT_TRUE(first.has_value()) << first.error().message;
  EXPECT_TRUE(first->interrupted);
  EXPECT_EQ(first->step, 3);
  const auto middle = diffusion::load_checkpoint(parts.out);
  ASSERT_TRUE(middle.has_value()) << middle.error().message;
  EXPECT_EQ(middle->state.step, 3);

  parts.resume = true;
  const auto second = pretrain(parts);
  ASSERT_TRUE(second.has_value()) << second.error().message;
  EXPECT_EQ(second->step, 6);

  const auto ca = diffusion::load_checkpoint(whole.out);
  const auto cb = diffusion::load_checkpoint(parts.out);
  ASSERT_TRUE(ca.has_value() && cb.has_value());
  EXPECT_EQ(ca->state.step, 6);
  EXPECT_EQ(cb->state.step, 6);
  EXPECT_EQ(ca->state.adam.step, cb->state.adam.step);
  EXPECT_TRUE(same_bits(ca->state.params, cb->state.params));
  EXPECT_TRUE(same_bits(ca->state.adam.m, cb->state.adam.m));
  EXPECT_TRUE(same_bits(ca->state.adam.v, cb->state.adam.v));
  EXPECT_TRUE(same_bits(ca->state.ema, cb->state.ema));
  // Not vacuous: the three resumed steps moved the parameters.
  EXPECT_FALSE(same_bits(middle->state.params, cb->state.params));
  // Another seed is another run.
  PretrainOptions other = tiny_run((dir / "other.ckpt").string());
  other.seed = 2;
  ASSERT_TRUE(pretrain(other).has_value());
  EXPECT_FALSE(same_bits(diffusion::load_checkpoint(other.out)->state.params, ca->state.params));
  std::filesystem::remove_all(dir);
}

// --init: a weights-only export of a run seeds a new run (fresh optimizer, EMA = those
// weights), which trains on from them; wrong preset and --init with --resume are errors.
TEST(Pretrain, InitStartsANewRunFromAWeightsOnlyModel) {
  ASSERT_FALSE(small_corpus().empty());
  const auto dir = temp_dir("init");
  const PretrainOptions first = tiny_run((dir / "first.ckpt").string());
  ASSERT_TRUE(pretrain(first).has_value());
  const auto trained = diffusion::load_checkpoint(first.out);
  ASSERT_TRUE(trained.has_value());
  const diffusion::Checkpoint exported = weights_only(*trained);
  EXPECT_TRUE(exported.state.adam.m.empty());
  EXPECT_TRUE(exported.state.ema.empty());
  const std::span<const float> sampled = trained->inference_params();
  EXPECT_TRUE(same_bits(exported.state.params, nn::Buffer<float>(sampled.begin(), sampled.end())));
  ASSERT_TRUE(diffusion::save_checkpoint((dir / "weights.ckpt").string(), exported).has_value());

  PretrainOptions next = tiny_run((dir / "next.ckpt").string());
  next.init = (dir / "weights.ckpt").string();
  next.steps = 2;
  const auto r = pretrain(next);
  ASSERT_TRUE(r.has_value()) << r.error().message;
  const auto continued = diffusion::load_checkpoint(next.out);
  ASSERT_TRUE(continued.has_value());
  EXPECT_EQ(continued->state.step, 2);
  EXPECT_EQ(continued->state.adam.step, 2);
  EXPECT_EQ(continued->normalizer.to_bytes(), trained->normalizer.to_bytes());
  // Trained on from the exported weights: moved, but not far (2 steps at a warm-up rate).
  EXPECT_FALSE(same_bits(continued->state.params, exported.state.params));
  double moved = 0, size = 0;
  for (size_t i = 0; i < exported.state.params.size(); ++i) {
    moved += std::abs(continued->state.params[i] - exported.state.params[i]);
    size += std::abs(exported.state.params[i]);
  }
  EXPECT_LT(moved, 0.05 * size);

  PretrainOptions both = tiny_run((dir / "both.ckpt").string());
  both.init = next.init;
  both.resume = true;
  EXPECT_FALSE(pretrain(both).has_value());
  PretrainOptions other_preset = tiny_run((dir / "preset.ckpt").string());
  other_preset.init = next.init;
  other_preset.preset = "small";
  const auto mismatch = pretrain(other_preset);
  ASSERT_FALSE(mismatch.has_value());
  EXPECT_FALSE(std::filesystem::exists(other_preset.out));
  std::filesystem::remove_all(dir);
}

TEST(Pretrain, RejectsBadOptions) {
  ASSERT_FALSE(small_corpus().empty());
  const auto dir = temp_dir("options");
  PretrainOptions o = tiny_run((dir / "x.ckpt").string());
  o.preset = "huge";
  auto r = pretrain(o);
  ASSERT_FALSE(r.has_value());
  EXPECT_NE(r.error().message.find("huge"), std::string::npos) << r.error().message;
  o = tiny_run((dir / "x.ckpt").string());
  o.batch = 0;
  EXPECT_FALSE(pretrain(o).has_value());
  o = tiny_run((dir / "x.ckpt").string());
  o.corpus_dir = (dir / "no_corpus").string();
  EXPECT_FALSE(pretrain(o).has_value());
  EXPECT_FALSE(std::filesystem::exists(dir / "x.ckpt"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace dancerl::learner
