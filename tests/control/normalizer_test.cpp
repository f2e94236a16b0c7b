// The running normalizer's statistics against hand computation, clipping, freezing and its
// bytes.

#include "core/control/normalizer.hpp"

#include <gtest/gtest.h>

namespace dancerl::control {
namespace {

Matrix<double> rows(std::initializer_list<std::initializer_list<double>> values) {
  Matrix<double> m(static_cast<Index>(values.size()), static_cast<Index>(values.begin()->size()));
  Index r = 0;
  for (const auto& row : values) {
    Index c = 0;
    for (const double v : row) m(r, c++) = v;
    ++r;
  }
  return m;
}

TEST(RunningNormalizer, MergesBatchesAsOneSample) {
  RunningNormalizer n(2, RunningNormalizer::Config{.initial_count = 0.0});
  n.update(rows({{1, 2}, {3, 6}}));
  EXPECT_DOUBLE_EQ(n.mean()[0], 2.0);
  EXPECT_DOUBLE_EQ(n.mean()[1], 4.0);
  EXPECT_DOUBLE_EQ(n.variance()[0], 1.0);
  EXPECT_DOUBLE_EQ(n.variance()[1], 4.0);
  n.update(rows({{5, 0}}));
  // delta = (3, -4), n' = 3: mean = (2 + 3/3, 4 - 4/3) = (3, 8/3);
  // var = (1*2 + 0 + 9*2*1/3, 4*2 + 0 + 16*2*1/3) / 3 = (8/3, 56/9): the population
  // variances of (1, 3, 5) and (2, 6, 0).
  EXPECT_DOUBLE_EQ(n.count(), 3.0);
  EXPECT_NEAR(n.mean()[0], 3.0, 1e-15);
  EXPECT_NEAR(n.mean()[1], 8.0 / 3.0, 1e-15);
  EXPECT_NEAR(n.variance()[0], 8.0 / 3.0, 1e-15);
  EXPECT_NEAR(n.variance()[1], 56.0 / 9.0, 1e-14);

  // (x - mean) / sqrt(var + 1e-5), clipped to +-5.
  const Matrix<float> y = n.normalize(rows({{4, 100}, {-100, 8.0 / 3.0}}).cast<float>().eval());
  EXPECT_NEAR(y(0, 0), 1.0 / std::sqrt(8.0 / 3.0 + 1e-5), 1e-6);
  EXPECT_EQ(y(0, 1), 5.0f);
  EXPECT_EQ(y(1, 0), -5.0f);
  EXPECT_NEAR(y(1, 1), 0.0, 1e-6);
}

TEST(RunningNormalizer, StartsFromBaselinesPrior) {
  // mean 0, var 1, count 1e-4: one batch of mean 2 and variance 1 over 2 rows gives
  // mean 2 * 2 / 2.0001 and var (1e-4 + 2 + 4 * 1e-4 * 2 / 2.0001) / 2.0001.
  RunningNormalizer n(1);
  n.update(rows({{1}, {3}}));
  EXPECT_NEAR(n.mean()[0], 4.0 / 2.0001, 1e-15);
  EXPECT_NEAR(n.variance()[0], (1e-4 + 2.0 + 8e-4 / 2.0001) / 2.0001, 1e-15);
}

TEST(RunningNormalizer, FrozenIgnoresUpdatesAndBytesRoundTrip) {
  RunningNormalizer n(2);
  n.update(rows({{1, -2}, {4, 7}, {0.5, 0.25}}));
  RunningNormalizer frozen = n;
  frozen.set_frozen(true);
  frozen.update(rows({{100, 100}}));
  EXPECT_EQ(frozen.mean(), n.mean());
  auto back = RunningNormalizer::from_bytes(frozen.to_bytes(), "test");
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_TRUE(*back == frozen);
  std::vector<std::byte> bytes = frozen.to_bytes();
  bytes[20] ^= std::byte{1};
  auto bad = RunningNormalizer::from_bytes(bytes, "obs.norm");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("obs.norm"), std::string::npos);
}

}  // namespace
}  // namespace dancerl::control
