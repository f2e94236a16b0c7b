// actor/intake: what the actor makes of the weights, progress and status messages, without a
// bus. The weights of its run's first learner are taken; a second learner's under the same
// run id are refused and counted; the same version again reopens the actor's tasks; the
// learner's progress closes tasks; another actor's heartbeat claims its task.

#include "actor/intake.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/support/tiny_wire_model.hpp"

namespace dancerl::actor {
namespace {

msg::Weights weights(uint32_t version, uint64_t learner_id, int tasks = 3) {
  const wire::WireModel model = testing::tiny_wire_model(4);
  std::vector<msg::Task> list(static_cast<size_t>(tasks));
  for (int i = 0; i < tasks; ++i) list[static_cast<size_t>(i)].id(static_cast<uint32_t>(i));
  msg::Weights w = wire::make_weights("run", version, model, std::move(list));
  w.learner_id(learner_id);
  return w;
}

TEST(ActorIntake, OneLearnerPerRunAndTheSameVersionAgainReopensTasks) {
  ActorOptions o;
  ActorReport report;
  Intake in(o, "host:1", report);
  ASSERT_TRUE(in.on_weights(weights(0, 11)));
  ASSERT_TRUE(in.current.has_value());
  EXPECT_EQ(in.current->version, 0u);
  EXPECT_EQ(in.current->tasks.size(), 3u);
  EXPECT_EQ(in.current->model.sampler.steps, 4);
  EXPECT_EQ(in.learners.at("run"), 11u);

  EXPECT_FALSE(in.on_weights(weights(1, 12)));  // a second learner under the run id
  EXPECT_EQ(report.conflicts, 1);
  EXPECT_EQ(in.current->version, 0u);

  in.current->mine = {0};
  msg::Progress p;
  p.run_id("run");
  p.version(0);
  p.done({1});
  in.on_progress(p);
  EXPECT_EQ(in.current->done, (std::set<uint32_t>{1}));
  EXPECT_FALSE(in.on_weights(weights(0, 11)));  // the learner restarted
  EXPECT_TRUE(in.current->mine.empty());
  EXPECT_TRUE(in.current->done.empty());

  ASSERT_TRUE(in.on_weights(weights(1, 11, 5)));
  EXPECT_EQ(in.current->version, 1u);
  EXPECT_EQ(in.current->tasks.size(), 5u);
  msg::Weights bad = weights(2, 11);
  bad.params()[0] = 1e9f;  // after the checksum
  EXPECT_FALSE(in.on_weights(bad));
  EXPECT_EQ(report.refused_weights, 1);
  EXPECT_EQ(in.current->version, 1u);
}

TEST(ActorIntake, AnotherActorsHeartbeatClaimsItsTask) {
  ActorOptions o;
  ActorReport report;
  Intake in(o, wire::process_id(), report);  // the sender of make_status's heartbeats
  ASSERT_TRUE(in.on_weights(weights(0, 11)));
  msg::Status st =
      wire::make_status("run", "actor", 0, 0, "sampling v0",
                        {{"task", 2}, {"sample_s", 3}, {"score_s", 1}, {"published", 2}});
  st.host("other");
  in.on_status(st);
  std::vector<Claim> claims = in.peers.claims("run", 0);
  ASSERT_EQ(claims.size(), 1u);
  EXPECT_EQ(claims[0].task, 2u);
  EXPECT_EQ(claims[0].task_s, 2.0);  // (3 + 1) / 2
  st = wire::make_status("run", "actor", 1, 0, "waiting", {{"task", -1}});
  st.host("other");
  in.on_status(st);  // idle now
  EXPECT_TRUE(in.peers.claims("run", 0).empty());
  in.on_status(wire::make_status("run", "actor", 0, 0, "sampling v0", {{"task", 1}}));  // its own
  EXPECT_TRUE(in.peers.claims("run", 0).empty());
}

}  // namespace
}  // namespace dancerl::actor
