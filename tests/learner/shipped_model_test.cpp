// models/base-small.ckpt, the base model the RL loop starts from, is in the repository:
// it loads, checksum and all, is the `small` preset with both normalizers, and is the
// weights-only form (the training run's EMA weights as its parameters, 7 MB; the Adam state
// and the raw weights would make it 29 MB).

#include <gtest/gtest.h>

#include "core/diffusion/checkpoint.hpp"

namespace dancerl::diffusion {
namespace {

TEST(ShippedModel, BaseSmallLoadsAndIsTheSmallPreset) {
  const auto ck = load_checkpoint(std::string(DANCERL_SOURCE_DIR) + "/models/base-small.ckpt");
  ASSERT_TRUE(ck.has_value()) << ck.error().message;
  EXPECT_EQ(ck->config, DenoiserConfig::small());
  EXPECT_EQ(ck->normalizer.channels(), 151);
  EXPECT_EQ(ck->music_normalizer.channels(), 35);
  EXPECT_TRUE(ck->state.adam.m.empty());
  EXPECT_TRUE(ck->state.ema.empty());
  EXPECT_GE(ck->state.step, 16000);  // 16000 steps on corpus generator 2
}

}  // namespace
}  // namespace dancerl::diffusion
