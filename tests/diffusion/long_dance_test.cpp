// Long dances: the window layout, cutting and padding the music, the overlap copy during
// sampling, stitching (exact on a continuous dance, cross-fade and slerp otherwise) and the
// whole generation on a tiny model, with its errors for bad music.

#include "core/diffusion/long_dance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/diffusion/diffusion_test_util.hpp"

namespace dancerl::diffusion {
namespace {

using testing::Md;
using testing::Mf;
using testing::random_matrix;

TEST(LongDance, WindowLayout) {
  EXPECT_EQ(window_layout(150, 150, 75)->windows, 1);
  EXPECT_EQ(window_layout(151, 150, 75)->windows, 2);
  EXPECT_EQ(window_layout(151, 150, 75)->padded_frames(), 225);
  EXPECT_EQ(window_layout(300, 150, 75)->windows, 3);
  EXPECT_EQ(window_layout(300, 150, 75)->padded_frames(), 300);
  EXPECT_EQ(window_layout(5400, 150, 75)->windows, 71);  // 3 minutes
  EXPECT_EQ(window_layout(300, 150, 100)->overlap(), 50);
  const auto short_music = window_layout(100, 150, 75);
  ASSERT_FALSE(short_music.has_value());
  EXPECT_NE(short_music.error().message.find("shorter than one 150-frame window"),
            std::string::npos)
      << short_music.error().message;
  EXPECT_FALSE(window_layout(300, 150, 50).has_value());  // overlap 100 > hop 50
  EXPECT_FALSE(window_layout(300, 150, 150).has_value());
}

TEST(LongDance, CutPadsWithTheLastFrameAndCopyAlignsOverlaps) {
  const WindowLayout layout = *window_layout(11, 4, 2);  // windows at 0, 2, 4, 6, 8 (padded)
  ASSERT_EQ(layout.windows, 5);
  EXPECT_EQ(window_layout(10, 4, 2)->windows, 4);  // 0, 2, 4, 6 cover 10 frames exactly
  Mf sequence(11, 1);
  for (Index r = 0; r < 11; ++r) sequence(r, 0) = static_cast<float>(r);
  const Mf windows = cut_windows(sequence, layout);
  ASSERT_EQ(windows.rows(), 20);
  const float expected[] = {0, 1, 2, 3, 2, 3, 4, 5, 4, 5, 6, 7, 6, 7, 8, 9, 8, 9, 10, 10};
  for (Index r = 0; r < 20; ++r) EXPECT_EQ(windows(r, 0), expected[r]) << r;
  Mf x = random_matrix(20, 3, 1).cast<float>();
  const Mf before = x;
  copy_overlaps(x, layout);
  EXPECT_EQ(x.topRows(4), before.topRows(4));  // the first window is untouched
  for (Index i = 0; i + 1 < layout.windows; ++i) {
    EXPECT_EQ(x.middleRows((i + 1) * 4, 2), x.middleRows(i * 4 + 2, 2)) << i;
    EXPECT_EQ(x.middleRows((i + 1) * 4 + 2, 2), before.middleRows((i + 1) * 4 + 2, 2)) << i;
  }
}

TEST(LongDance, StitchingAContinuousDanceGivesItBack) {
  const Md dance = testing::synthetic_frames(40, 3);
  const WindowLayout layout = *window_layout(40, 16, 8);
  const Mf windows = cut_windows(dance.cast<float>(), layout);
  const Md stitched = stitch_windows(windows.cast<double>(), layout);
  ASSERT_EQ(stitched.rows(), 40);
  EXPECT_LT((stitched - dance).cwiseAbs().maxCoeff(), 1e-5);  // float windows
}

TEST(LongDance, StitchingCrossFadesAndSlerps) {
  // Two windows of 6 frames, hop 3: frames 3..5 overlap. The left window stands still at
  // root x = 0 with identity rotations; the right one at x = 1 with every joint turned
  // 90 degrees about z.
  const WindowLayout layout = *window_layout(9, 6, 3);
  Md windows = Md::Zero(12, motion::kEdgeFrameSize);
  const motion::Vec6 identity = motion::matrix_to_6d(motion::Mat3::Identity());
  const motion::Vec6 turned = motion::axis_angle_to_6d(motion::Vec3(0, 0, M_PI / 2));
  for (Index r = 0; r < 12; ++r) {
    windows(r, 4) = r < 6 ? 0.0 : 1.0;
    for (int j = 0; j < motion::kNumJoints; ++j)
      windows.row(r).segment<6>(7 + 6 * j) = (r < 6 ? identity : turned).transpose();
  }
  const Md out = stitch_windows(windows, layout);
  ASSERT_EQ(out.rows(), 9);
  EXPECT_DOUBLE_EQ(out(3, 4), 0.0);  // overlap start: the left window
  EXPECT_DOUBLE_EQ(out(4, 4), 0.5);
  EXPECT_DOUBLE_EQ(out(5, 4), 1.0);  // overlap end: the right window
  const motion::Vec3 middle =
      motion::sixd_to_axis_angle(out.row(4).segment<6>(7 + 6 * 5).transpose());
  EXPECT_NEAR(middle.z(), M_PI / 4, 1e-9);  // slerp halfway, not a normalized average
  EXPECT_NEAR(middle.head<2>().norm(), 0.0, 1e-9);
  EXPECT_EQ(out.row(8), windows.row(11));
}

TEST(LongDance, SamplingKeepsOverlapsEqualUntilTheLastStep) {
  const Denoiser<float> model(testing::tiny_config(8));
  const nn::Buffer<float> params = testing::jittered_params<float>(model.layout(), 2);
  nn::ThreadPool pool(2);
  Sampler<float> sampler(model, pool, SamplerConfig{.steps = 6});
  const WindowLayout layout = *window_layout(20, 8, 4);
  const Mf music = cut_windows(random_matrix(20, kMusicChannels, 3).cast<float>(), layout);
  SampleOptions<float> options;
  options.after_step = [&](int step, Matrix<float>& x) {
    if (step + 1 < 6) copy_overlaps(x, layout);
  };
  const Chain<float> chain = sampler.sample(params, music, 4, options);
  for (int k = 1; k < 6; ++k)
    for (Index i = 0; i + 1 < layout.windows; ++i)
      EXPECT_EQ(chain.latents[k].middleRows((i + 1) * 8, 4),
                chain.latents[k].middleRows(i * 8 + 4, 4));
  EXPECT_NE(chain.latents[6].middleRows(8, 4), chain.latents[6].middleRows(4, 4));
  // The recorded log-probabilities are those of the stitched latents.
  EXPECT_EQ(sampler.log_probs(params, chain, music), chain.log_probs);
}

TEST(LongDance, GeneratesAnyLengthAndRejectsBadMusic) {
  const Denoiser<float> model(testing::tiny_config(8));
  const nn::Buffer<float> params = testing::jittered_params<float>(model.layout(), 5);
  const motion::MinMaxNormalizer normalizer = testing::synthetic_normalizer();
  nn::ThreadPool pool(2);
  Sampler<float> sampler(model, pool, SamplerConfig{.steps = 5});
  const Mf music = random_matrix(21, kMusicChannels, 6).cast<float>();
  const auto dance = generate_long_dance(sampler, params, normalizer, music, 1, 4);
  ASSERT_TRUE(dance.has_value()) << dance.error().message;
  EXPECT_EQ(dance->rows(), 21);
  EXPECT_EQ(dance->cols(), motion::kEdgeFrameSize);
  EXPECT_TRUE(dance->allFinite());
  // Root positions stay inside the normalizer's range (the prediction is clamped).
  for (Index c = 4; c < 7; ++c) {
    EXPECT_GE(dance->col(c).minCoeff(), normalizer.min()(c) - 1e-5);
    EXPECT_LE(dance->col(c).maxCoeff(), normalizer.max()(c) + 1e-5);
  }
  const auto too_short = generate_long_dance(sampler, params, normalizer, music.topRows(5), 1, 4);
  ASSERT_FALSE(too_short.has_value());
  EXPECT_NE(too_short.error().message.find("shorter than one"), std::string::npos);
  Mf bad = music;
  bad(7, 3) = std::numeric_limits<float>::quiet_NaN();
  const auto nan = generate_long_dance(sampler, params, normalizer, bad, 1, 4);
  ASSERT_FALSE(nan.has_value());
  EXPECT_NE(nan.error().message.find("frame 7, channel 3"), std::string::npos)
      << nan.error().message;
  const auto narrow = generate_long_dance(sampler, params, normalizer, music.leftCols(20), 1, 4);
  EXPECT_FALSE(narrow.has_value());
}

TEST(LongDance, ReportsEveryStepAndSamplesTheSameWithAListener) {
  const Denoiser<float> model(testing::tiny_config(8));
  const nn::Buffer<float> params = testing::jittered_params<float>(model.layout(), 5);
  const motion::MinMaxNormalizer normalizer = testing::synthetic_normalizer();
  nn::ThreadPool pool(2);
  Sampler<float> sampler(model, pool, SamplerConfig{.steps = 5});
  const Mf music = random_matrix(21, kMusicChannels, 6).cast<float>();
  std::vector<std::pair<int, int>> heard;
  const auto listened =
      generate_long_dance(sampler, params, normalizer, music, 1, 4,
                          [&](int done, int total) { heard.emplace_back(done, total); });
  const auto quiet = generate_long_dance(sampler, params, normalizer, music, 1, 4);
  ASSERT_TRUE(listened && quiet);
  EXPECT_EQ(heard, (std::vector<std::pair<int, int>>{{1, 5}, {2, 5}, {3, 5}, {4, 5}, {5, 5}}));
  EXPECT_EQ(*listened, *quiet);
}

}  // namespace
}  // namespace dancerl::diffusion
