// GAE against hand computation (gamma 0.99, lambda 0.95, gamma lambda = 0.9405) on a buffer
// of two episodes: one ended by a fall (no bootstrap), one cut by the time limit
// (bootstrapped from the value of the state it was cut before).

#include "core/control/gae.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace dancerl::control {
namespace {

TEST(Gae, TerminalAndTruncatedEpisodesInOneBuffer) {
  //                          episode 1 (falls)   | episode 2 (time limit)
  const std::vector<double> rewards = {1.0, 2.0, 3.0, 1.0, 1.0};
  const std::vector<double> values = {0.5, 1.0, 1.5, 2.0, 2.5};
  const std::vector<uint8_t> terminal = {0, 0, 1, 0, 0};
  const std::vector<uint8_t> truncated = {0, 0, 0, 0, 1};
  // Read only at step 4; 100 elsewhere shows it is not (a terminal step never bootstraps).
  const std::vector<double> bootstrap = {100.0, 100.0, 100.0, 100.0, 3.0};
  const GaeResult r = gae<double>(GaeConfig{}, rewards, values, terminal, truncated, bootstrap);
  // t=2: delta = 3 - 1.5 = 1.5 (no bootstrap);                A = 1.5
  // t=1: delta = 2 + 0.99*1.5 - 1 = 2.485;                    A = 2.485 + 0.9405*1.5 = 3.89575
  // t=0: delta = 1 + 0.99*1.0 - 0.5 = 1.49;                   A = 1.49 + 0.9405*3.89575
  // t=4: delta = 1 + 0.99*3.0 - 2.5 = 1.47 (bootstrap 3.0);   A = 1.47
  // t=3: delta = 1 + 0.99*2.5 - 2.0 = 1.475;                  A = 1.475 + 0.9405*1.47
  const std::vector<double> advantages = {5.153952875, 3.89575, 1.5, 2.857535, 1.47};
  ASSERT_EQ(r.advantages.size(), 5u);
  for (size_t t = 0; t < 5; ++t) {
    EXPECT_NEAR(r.advantages[t], advantages[t], 1e-12) << t;
    EXPECT_NEAR(r.returns[t], advantages[t] + values[t], 1e-12) << t;
  }
}

TEST(Gae, RolloutCutMidEpisodeBootstrapsItsLastStep) {
  // Neither terminal nor truncated at the end of the buffer: the sum stops there and the
  // last step is bootstrapped from bootstrap[1] = 2.0 (float inputs, double arithmetic).
  const std::vector<float> rewards = {0.5f, -1.0f};
  const std::vector<float> values = {1.0f, 0.25f};
  const std::vector<uint8_t> none = {0, 0};
  const std::vector<float> bootstrap = {0.0f, 2.0f};
  const GaeResult r =
      gae<float>(GaeConfig{.gamma = 0.9, .lambda = 0.5}, rewards, values, none, none, bootstrap);
  // t=1: delta = -1 + 0.9*2 - 0.25 = 0.55;  t=0: delta = 0.5 + 0.9*0.25 - 1 = -0.275,
  // A_0 = -0.275 + 0.45*0.55 = -0.0275.
  EXPECT_NEAR(r.advantages[1], 0.55, 1e-12);
  EXPECT_NEAR(r.advantages[0], -0.0275, 1e-12);
  EXPECT_NEAR(r.returns[0], 0.9725, 1e-12);
}

TEST(Gae, TerminalAtTheEndIgnoresBootstrap) {
  const std::vector<double> rewards = {1.0}, values = {0.25}, bootstrap = {50.0};
  const std::vector<uint8_t> yes = {1}, no = {0};
  const GaeResult r = gae<double>(GaeConfig{}, rewards, values, yes, no, bootstrap);
  EXPECT_DOUBLE_EQ(r.advantages[0], 0.75);
}

}  // namespace
}  // namespace dancerl::control
