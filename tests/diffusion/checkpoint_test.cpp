// The checkpoint file: a whole round trip (config, normalizer, parameters, Adam, EMA, step,
// seed), a weights-only one, and every kind of bad file giving a clear error.

#include "core/diffusion/checkpoint.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "core/common/binary_io.hpp"
#include "core/common/checksum.hpp"
#include "tests/diffusion/diffusion_test_util.hpp"

namespace dancerl::diffusion {
namespace {

namespace fs = std::filesystem;

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("dancerl_checkpoint_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    ck_.config = testing::tiny_config(8);
    ck_.normalizer = testing::synthetic_normalizer();
    const Denoiser<float> model(ck_.config);
    ck_.state.params = testing::jittered_params<float>(model.layout(), 1);
    ck_.state.adam = nn::AdamState<float>::zeros(model.parameter_count());
    for (size_t i = 0; i < ck_.state.params.size(); ++i) {
      ck_.state.adam.m[i] = 0.5f * ck_.state.params[i];
      ck_.state.adam.v[i] = ck_.state.params[i] * ck_.state.params[i];
    }
    ck_.state.adam.step = 41;
    ck_.state.step = 42;
    ck_.state.ema = ck_.state.params;
    ck_.state.ema[3] += 1.0f;
    ck_.seed = 0xfeedULL;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // Bytes with a field changed and the CRC recomputed (a well-formed but wrong file).
  static std::vector<std::byte> resealed(std::vector<std::byte> bytes) {
    const uint32_t crc = crc32(std::span<const std::byte>(bytes).first(bytes.size() - 4));
    std::memcpy(bytes.data() + bytes.size() - 4, &crc, 4);
    return bytes;
  }

  fs::path dir_;
  Checkpoint ck_;
};

TEST_F(CheckpointTest, RoundTripKeepsEverything) {
  ASSERT_TRUE(save_checkpoint(path("a.ckpt"), ck_).has_value());
  for (const auto& entry : fs::directory_iterator(dir_))  // no temporary left behind
    EXPECT_EQ(entry.path().filename(), "a.ckpt");
  const auto loaded = load_checkpoint(path("a.ckpt"));
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  EXPECT_EQ(loaded->config, ck_.config);
  EXPECT_EQ(loaded->normalizer.min(), ck_.normalizer.min());
  EXPECT_EQ(loaded->normalizer.max(), ck_.normalizer.max());
  EXPECT_TRUE(loaded->state.params == ck_.state.params);
  EXPECT_TRUE(loaded->state.adam.m == ck_.state.adam.m);
  EXPECT_TRUE(loaded->state.adam.v == ck_.state.adam.v);
  EXPECT_EQ(loaded->state.adam.step, 41);
  EXPECT_EQ(loaded->state.step, 42);
  EXPECT_TRUE(loaded->state.ema == ck_.state.ema);
  EXPECT_EQ(loaded->seed, 0xfeedULL);
  EXPECT_EQ(loaded->inference_params()[3], ck_.state.ema[3]);  // the EMA is what samples
  EXPECT_TRUE(check_config(*loaded, ck_.config, "a.ckpt").has_value());
}

TEST_F(CheckpointTest, WeightsOnlyRoundTrip) {
  ck_.state.adam = {};
  ck_.state.ema.clear();
  const auto bytes = checkpoint_to_bytes(ck_);
  const auto loaded = checkpoint_from_bytes(bytes, "w.ckpt");
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  EXPECT_TRUE(loaded->state.params == ck_.state.params);
  EXPECT_TRUE(loaded->state.adam.m.empty());
  EXPECT_TRUE(loaded->state.ema.empty());
  EXPECT_EQ(loaded->inference_params()[3], ck_.state.params[3]);
}

TEST_F(CheckpointTest, MusicNormalizerRoundTrips) {
  Eigen::VectorXd min = Eigen::VectorXd::LinSpaced(ck_.config.music_channels, -400.0, 0.0);
  Eigen::VectorXd max = min.array() + 2.0;
  ck_.music_normalizer = motion::MinMaxNormalizer(min, max);
  const auto loaded = checkpoint_from_bytes(checkpoint_to_bytes(ck_), "m.ckpt");
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  EXPECT_EQ(loaded->music_normalizer.min(), min);
  EXPECT_EQ(loaded->music_normalizer.max(), max);

  // A music normalizer of the wrong width is refused.
  ck_.music_normalizer = motion::MinMaxNormalizer(min.head(3), max.head(3));
  const auto wrong = checkpoint_from_bytes(checkpoint_to_bytes(ck_), "m.ckpt");
  ASSERT_FALSE(wrong.has_value());
  EXPECT_NE(wrong.error().message.find("music normalizer has 3 channels"), std::string::npos)
      << wrong.error().message;
}

TEST_F(CheckpointTest, BadFilesGiveClearErrors) {
  const std::vector<std::byte> good = checkpoint_to_bytes(ck_);
  auto error_of = [](const std::vector<std::byte>& bytes) {
    const auto r = checkpoint_from_bytes(bytes, "x.ckpt");
    return r.has_value() ? std::string("(loaded)") : r.error().message;
  };
  auto contains = [](const std::string& haystack, const std::string& needle) {
    return haystack.find(needle) != std::string::npos;
  };
  std::vector<std::byte> flipped = good;
  flipped[flipped.size() / 2] ^= std::byte{0x10};
  EXPECT_TRUE(contains(error_of(flipped), "bad checksum")) << error_of(flipped);
  const std::vector<std::byte> truncated(good.begin(), good.begin() + good.size() / 3);
  EXPECT_TRUE(contains(error_of(truncated), "corrupt or truncated")) << error_of(truncated);
  EXPECT_TRUE(contains(error_of({}), "bad magic"));
  std::vector<std::byte> version = good;
  version[8] = std::byte{9};
  EXPECT_TRUE(contains(error_of(version), "version 9")) << error_of(version);
  // A NaN parameter in an otherwise well-formed file names its tensor.
  Checkpoint nan = ck_;
  nan.state.params[0] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(contains(error_of(checkpoint_to_bytes(nan)), "input_projection.weight"))
      << error_of(checkpoint_to_bytes(nan));
  // A config whose layout differs from the stored parameters: width 64 -> 32 (still valid).
  std::vector<std::byte> width = good;
  const int64_t narrow = 32;
  std::memcpy(width.data() + 12 + 3 * 8, &narrow, 8);
  EXPECT_TRUE(contains(error_of(resealed(width)), "layout does not match"))
      << error_of(resealed(width));
  // An invalid config: 3 heads.
  std::vector<std::byte> heads = good;
  const int64_t three = 3;
  std::memcpy(heads.data() + 12 + 5 * 8, &three, 8);
  EXPECT_TRUE(contains(error_of(resealed(heads)), "heads")) << error_of(resealed(heads));
  // A missing file.
  const auto missing = load_checkpoint(path("nope.ckpt"));
  ASSERT_FALSE(missing.has_value());
  EXPECT_TRUE(contains(missing.error().message, "nope.ckpt"));
  // A checkpoint of another model than the flags ask for.
  const Status mismatch = check_config(ck_, DenoiserConfig::small(), "x.ckpt");
  ASSERT_FALSE(mismatch.has_value());
  EXPECT_TRUE(contains(mismatch.error().message, "width 64")) << mismatch.error().message;
  EXPECT_TRUE(contains(mismatch.error().message, "width 128")) << mismatch.error().message;
}

TEST_F(CheckpointTest, ResumedTrainingContinuesExactly) {
  const Denoiser<float> model(ck_.config);
  const motion::Skeleton skeleton = motion::make_skeleton();
  const Index frames = ck_.config.frames;
  testing::Md clips(2 * frames, motion::kEdgeFrameSize);
  for (Index s = 0; s < 2; ++s)
    clips.middleRows(s * frames, frames) = testing::synthetic_frames(static_cast<int>(frames), s);
  const testing::Mf x0 = ck_.normalizer.normalize(clips).cast<float>();
  const testing::Mf music = testing::random_matrix(2 * frames, kMusicChannels, 4).cast<float>();
  TrainingConfig config;
  config.seed = 77;
  nn::ThreadPool pool(2);
  Trainer trainer(model, ck_.normalizer, skeleton, config, pool);
  TrainingState straight = trainer.initial_state(3);
  for (int i = 0; i < 4; ++i) trainer.step(straight, x0, music);

  Checkpoint half{.config = ck_.config, .normalizer = ck_.normalizer, .state = trainer.initial_state(3), .seed = config.seed};
  for (int i = 0; i < 2; ++i) trainer.step(half.state, x0, music);
  ASSERT_TRUE(save_checkpoint(path("half.ckpt"), half).has_value());
  auto resumed = load_checkpoint(path("half.ckpt"));
  ASSERT_TRUE(resumed.has_value()) << resumed.error().message;
  TrainingConfig resumed_config = config;
  resumed_config.seed = resumed->seed;
  Trainer resumed_trainer(model, resumed->normalizer, skeleton, resumed_config, pool);
  for (int i = 0; i < 2; ++i) resumed_trainer.step(resumed->state, x0, music);
  EXPECT_EQ(resumed->state.step, 4);
  EXPECT_TRUE(resumed->state.params == straight.params);
  EXPECT_TRUE(resumed->state.ema == straight.ema);
  EXPECT_TRUE(resumed->state.adam.v == straight.adam.v);
}

}  // namespace
}  // namespace dancerl::diffusion
