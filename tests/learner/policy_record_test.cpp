// The policy learner's iteration record: each rollout it trained on becomes one accepted
// sample with its identity and its summary, computed from the rollout's own steps.

#include "learner/policy_record.hpp"

#include <gtest/gtest.h>

#include <map>

namespace dancerl::learner {
namespace {

std::map<std::string, double> metrics_of(const msg::AcceptedSample& a) {
  std::map<std::string, double> m;
  for (const msg::NamedValue& v : a.metrics()) m[v.name()] = v.value();
  return m;
}

// Two hand-made rollouts: 4 steps (r_G 0.2, 0.4, 0.6, 0.8; 2 episodes, 1 fall) and 2 steps
// (r_G 1, 1; 1 episode, no fall).
struct PolicyRecordTest : ::testing::Test {
  std::vector<policy::Rollout> rollouts = [] {
    std::vector<policy::Rollout> r(2);
    r[0].task_id = 3;
    r[0].seed = 77;
    r[0].observations.resize(4, 2);
    r[0].rewards = {0.2f, 0.4f, 0.6f, 0.8f};
    r[0].episodes = 2;
    r[0].falls = 1;
    r[0].goal_return_sum = 2.0;
    r[0].seconds = 1.5;
    r[1].task_id = 4;
    r[1].seed = 78;
    r[1].observations.resize(2, 2);
    r[1].rewards = {1.f, 1.f};
    r[1].episodes = 1;
    r[1].goal_return_sum = 2.0;
    return r;
  }();
  std::vector<RolloutOrigin> origins = {{"h:1", 100.0}, {"h:2", 101.0}};
  policy::IterationStats stats = [] {
    policy::IterationStats s;
    s.rollout_style_reward = {0.3, 0.9};
    s.rollout_reward = {0.4, 0.95};
    return s;
  }();
};

TEST_F(PolicyRecordTest, EachRolloutIsOneAcceptedSampleWithItsSummary) {
  const PolicyRecordInput in{.run_id = "r",
                             .learner_key = 42,
                             .version = 5,
                             .stats = &stats,
                             .rollouts = rollouts,
                             .origins = origins,
                             .dropped = {{"stale", 2}},
                             .params = {{"steps", 4}}};
  const msg::Iteration it = policy_iteration_record(in, 1234.5);
  EXPECT_EQ(it.run_id(), "r");
  EXPECT_EQ(it.learner_id(), 42u);
  EXPECT_EQ(it.version(), 5u);
  EXPECT_EQ(it.samples(), 2u);
  ASSERT_EQ(it.dropped().size(), 1u);
  EXPECT_EQ(it.dropped()[0].name(), "stale");
  EXPECT_EQ(it.dropped()[0].value(), 2u);
  ASSERT_EQ(it.accepted().size(), 2u);
  const msg::AcceptedSample& a = it.accepted()[0];
  EXPECT_EQ(a.task_id(), 3u);
  EXPECT_EQ(a.seed(), 77u);
  EXPECT_EQ(a.actor_id(), "h:1");
  EXPECT_DOUBLE_EQ(a.received_unix_s(), 100.0);
  EXPECT_NEAR(a.r_imit(), 0.5, 1e-7);  // (0.2 + 0.4 + 0.6 + 0.8) / 4
  EXPECT_DOUBLE_EQ(a.r_anti(), 0.3);
  EXPECT_DOUBLE_EQ(a.r_policy(), 0.4);
  EXPECT_TRUE(a.failed());
  EXPECT_DOUBLE_EQ(a.sample_seconds(), 1.5);
  auto m = metrics_of(a);
  EXPECT_EQ(m["steps"], 4);
  EXPECT_EQ(m["episodes"], 2);
  EXPECT_EQ(m["falls"], 1);
  EXPECT_DOUBLE_EQ(m["mean_episode_return"], 1.0);  // 2.0 over 2 episodes
  EXPECT_NEAR(m["mean_r_goal"], 0.5, 1e-7);
  EXPECT_DOUBLE_EQ(m["mean_r_style"], 0.3);
  const msg::AcceptedSample& b = it.accepted()[1];
  EXPECT_EQ(b.actor_id(), "h:2");
  EXPECT_FALSE(b.failed());
  EXPECT_DOUBLE_EQ(b.r_imit(), 1.0);
  EXPECT_DOUBLE_EQ(metrics_of(b)["mean_episode_return"], 2.0);
  EXPECT_DOUBLE_EQ(it.time_unix_s(), 1234.5);
}

}  // namespace
}  // namespace dancerl::learner
