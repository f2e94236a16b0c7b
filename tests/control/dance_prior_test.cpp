// The dance prior (core/control/dance_prior): trained on two separable sets of transitions it
// rewards the real ones and not the fakes; its reward per sample is the mean of AMP's r_S over
// that sample's rows; training resumed from its bytes equals training straight through, bit
// for bit; a file of another feature width, a truncated or a corrupt file is refused in one
// line naming it.

#include "core/control/dance_prior.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "core/common/binary_io.hpp"
#include "tests/nn/gradient_check.hpp"

namespace dancerl::control {
namespace {

namespace fs = std::filesystem;
using nn::testing::random_matrix;

constexpr Index kFeatures = 3;  // per frame: transitions of 6

DancePriorConfig small_config() {
  DancePriorConfig c;
  c.hidden = {16};
  c.minibatch = 32;
  c.steps = 4;
  c.discriminator.adam.learning_rate = 1e-2;
  return c;
}

// (rows x 6) around `shift` in every channel.
Matrix<float> transitions(Index rows, double shift, uint64_t seed) {
  return (random_matrix(rows, 2 * kFeatures, seed).array() + shift).cast<float>().matrix();
}

TEST(DancePrior, LearnsToTellRealFromFakeAndRewardsPerSample) {
  const DancePriorConfig config = small_config();
  const Matrix<float> real = transitions(200, 0.0, 1), fake = transitions(90, 3.0, 2);
  auto prior = new_dance_prior(config, kFeatures, real, 7);
  ASSERT_TRUE(prior.has_value()) << prior.error().message;
  EXPECT_EQ(prior->config.in, 2 * kFeatures);
  EXPECT_EQ(prior->steps, 0);
  DiscStats last;
  for (int i = 0; i < 40; ++i) last = train_dance_prior(config, *prior, real, fake, 4);
  EXPECT_EQ(prior->steps, 160);
  EXPECT_GT(last.accuracy, 0.95);
  EXPECT_GT(last.real_mean, 0.5);
  EXPECT_LT(last.fake_mean, -0.5);
  // Three "samples" of 30 rows each: the fakes score low, rows of the real set high.
  const std::vector<Index> rows = {30, 30, 30};
  const std::vector<double> fake_r = dance_style_rewards(*prior, fake, rows);
  const std::vector<double> real_r =
      dance_style_rewards(*prior, Matrix<float>(real.topRows(90)), rows);
  ASSERT_EQ(fake_r.size(), 3u);
  for (int s = 0; s < 3; ++s) {
    EXPECT_GT(real_r[s], 0.8) << s;
    EXPECT_LT(fake_r[s], 0.4) << s;
    EXPECT_GE(fake_r[s], 0.0) << s;
  }
  // The mean of the first sample's per-row r_S, by hand.
  const Discriminator<float> disc(prior->config);
  const std::vector<double> per_row = style_rewards(
      disc, std::span<const float>(prior->disc.params), prior->normalizer.normalize(fake));
  double first = 0;
  for (int i = 0; i < 30; ++i) first += per_row[static_cast<size_t>(i)] / 30;
  EXPECT_NEAR(fake_r[0], first, 1e-12);
}

TEST(DancePrior, ResumedFromItsBytesTrainsBitForBit) {
  const DancePriorConfig config = small_config();
  const Matrix<float> real = transitions(100, 0.0, 3), fake = transitions(50, 1.0, 4);
  auto straight = new_dance_prior(config, kFeatures, real, 11);
  ASSERT_TRUE(straight.has_value());
  DancePrior resumed_from = *straight;
  for (int i = 0; i < 3; ++i) (void)train_dance_prior(config, *straight, real, fake, 5);
  (void)train_dance_prior(config, resumed_from, real, fake, 5);
  auto loaded = dance_prior_from_bytes(dance_prior_to_bytes(resumed_from), "p", kFeatures);
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  EXPECT_TRUE(*loaded == resumed_from);
  for (int i = 0; i < 2; ++i) (void)train_dance_prior(config, *loaded, real, fake, 5);
  EXPECT_TRUE(*loaded == *straight);
  EXPECT_EQ(dance_prior_to_bytes(*loaded), dance_prior_to_bytes(*straight));
}

TEST(DancePrior, FilesThatDoNotFitAreRefusedNamingTheFile) {
  const fs::path dir =
      fs::temp_directory_path() / ("dancerl_dance_prior_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string path = (dir / "style.prior").string();
  auto prior = new_dance_prior(small_config(), kFeatures, transitions(20, 0.0, 5), 1);
  ASSERT_TRUE(prior.has_value());
  ASSERT_TRUE(save_dance_prior(path, *prior).has_value());
  auto back = load_dance_prior(path, kFeatures);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_TRUE(*back == *prior);
  // Another motion layout: 232 AMP features per frame.
  auto wide = load_dance_prior(path, 232);
  ASSERT_FALSE(wide.has_value());
  EXPECT_NE(wide.error().message.find(path + ": the discriminator takes 6 inputs"),
            std::string::npos)
      << wide.error().message;
  EXPECT_NE(wide.error().message.find("2 x 232"), std::string::npos);
  EXPECT_EQ(wide.error().message.find('\n'), std::string::npos);
  // Truncated, then one byte flipped.
  std::vector<std::byte> bytes = dance_prior_to_bytes(*prior);
  const std::vector<std::byte> cut(bytes.begin(), bytes.end() - 9);
  ASSERT_TRUE(write_file_atomic(path, cut).has_value());
  auto truncated = load_dance_prior(path, kFeatures);
  ASSERT_FALSE(truncated.has_value());
  EXPECT_NE(truncated.error().message.find(path), std::string::npos);
  bytes[40] ^= std::byte{1};
  auto corrupt = dance_prior_from_bytes(bytes, "x.prior", kFeatures);
  ASSERT_FALSE(corrupt.has_value());
  EXPECT_NE(corrupt.error().message.find("x.prior: bad checksum"), std::string::npos)
      << corrupt.error().message;
  // Real transitions of the wrong width make no prior.
  EXPECT_FALSE(new_dance_prior(small_config(), 4, transitions(20, 0.0, 5), 1).has_value());
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dancerl::control
