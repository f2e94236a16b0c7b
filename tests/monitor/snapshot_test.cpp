// monitor/snapshot: the figures `dancerl monitor` shows, from hand-made messages and times.

#include "monitor/snapshot.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "monitor/view.hpp"

namespace dancerl::monitor {
namespace {

msg::Status status(const std::string& role, const std::string& host, uint32_t pid, double sender_s,
                   int64_t weights_version,
                   std::vector<std::pair<std::string, double>> counters = {}) {
  msg::Status s;
  s.run_id("r1");
  s.role(role);
  s.host(host);
  s.pid(pid);
  s.time_ns(static_cast<uint64_t>(sender_s * 1e9));
  s.weights_version(weights_version);
  s.state(role == "actor" ? "sampling" : "collecting");
  for (const auto& [name, value] : counters) {
    msg::Counter c;
    c.name(name);
    c.value(value);
    s.counters().push_back(c);
  }
  return s;
}

const ActorView& actor(const Snapshot& s, const std::string& id) {
  for (const ActorView& a : s.actors)
    if (a.id == id) return a;
  ADD_FAILURE() << "no actor " << id;
  static ActorView none;
  return none;
}

TEST(Snapshot, ParticipantsByRoleWithHeartbeatAgeAndStale) {
  Tracker t({.window_s = 10, .stale_after_s = 5}, 100.0);
  t.on_status(status("learner", "b", 7, 100.0, 3), 100.0);
  t.on_status(status("actor", "a", 9, 100.0, 3), 101.0);
  t.on_status(status("evaluator", "b", 8, 100.0, -1), 104.0);
  const Snapshot s = t.snapshot(106.5);
  ASSERT_EQ(s.participants.size(), 3u);
  EXPECT_EQ(s.participants[0].role, "actor");  // sorted by role, host, pid
  EXPECT_EQ(s.participants[1].role, "evaluator");
  EXPECT_EQ(s.participants[2].role, "learner");
  EXPECT_EQ(s.participants[2].id, "b:7");
  EXPECT_DOUBLE_EQ(s.participants[0].heartbeat_age_s, 5.5);
  EXPECT_TRUE(s.participants[0].stale);  // 5.5 s > 5 s
  EXPECT_DOUBLE_EQ(s.participants[1].heartbeat_age_s, 2.5);
  EXPECT_FALSE(s.participants[1].stale);
  EXPECT_TRUE(s.participants[2].stale);  // 6.5 s
  EXPECT_EQ(s.stale, 2);
  EXPECT_EQ(s.participants[2].weights_version, 3);
}

TEST(Snapshot, ActorSamplesPerSecondFromItsPublishedCounterOnItsOwnClock) {
  Tracker t({.window_s = 10, .stale_after_s = 5}, 100.0);
  // The actor's clock runs 900 s ahead of the monitor's: only its own differences count.
  t.on_status(status("actor", "a", 9, 1000.0, 0, {{"published", 0}}), 100.2);
  t.on_status(status("actor", "a", 9, 1001.0, 0, {{"published", 1}}), 101.2);
  EXPECT_FALSE(actor(t.snapshot(101.5), "a:9").samples_per_s.has_value())
      << "heartbeats 1 s apart are too few for a rate";
  t.on_status(status("actor", "a", 9, 1002.0, 1, {{"published", 5}}), 102.2);
  t.on_status(status("actor", "a", 9, 1003.0, 1,
                     {{"published", 6}, {"stale", 2}, {"failed_writes", 1}, {"uptime_s", 4.0}}),
              103.2);
  const ActorView a = actor(t.snapshot(104.0), "a:9");
  ASSERT_TRUE(a.samples_per_s.has_value());
  EXPECT_DOUBLE_EQ(*a.samples_per_s, 2.0);  // 6 samples in 3 s
  EXPECT_EQ(a.published, 6);
  EXPECT_DOUBLE_EQ(a.average_samples_per_s.value(), 1.5);  // 6 samples in its 4 s of life
  EXPECT_EQ(a.stale_samples, 2);
  EXPECT_EQ(a.failed_writes, 1);
  EXPECT_EQ(a.weights_version, 1);
  // At 111 s the first heartbeat (100.2) left the 10 s window: (6 - 1) / 2 s.
  const ActorView later = actor(t.snapshot(111.0), "a:9");
  ASSERT_TRUE(later.samples_per_s.has_value());
  EXPECT_DOUBLE_EQ(*later.samples_per_s, 2.5);
}

TEST(Snapshot, RejectedPerActorAndMalformedDropsFromTheLearnersCounters) {
  Tracker t({.window_s = 10, .stale_after_s = 5}, 100.0);
  t.on_status(status("actor", "a", 9, 0, 2), 100.0);
  t.on_status(status("actor", "c", 4, 0, 2), 100.0);
  t.on_status(status("learner", "b", 7, 0, 2,
                     {{"collected", 3},
                      {"needed", 16},
                      {"iterations", 2},
                      {"dropped.stale", 4},
                      {"dropped.nan", 1},
                      {"dropped.checksum", 2},
                      {"rejected.a:9", 6},
                      {"rejected.c:4", 1}}),
              100.0);
  t.on_status(status("evaluator", "b", 8, 0, -1, {{"refused", 3}}), 100.0);
  const Snapshot s = t.snapshot(101.0);
  EXPECT_EQ(actor(s, "a:9").rejected, 6);
  EXPECT_EQ(actor(s, "c:4").rejected, 1);
  ASSERT_EQ(s.learners.size(), 1u);
  const LearnerView& l = s.learners[0];
  EXPECT_EQ(l.collected, 3);
  EXPECT_EQ(l.needed, 16);
  EXPECT_EQ(l.iterations, 2);
  EXPECT_EQ(l.version, 2);
  const std::map<std::string, int64_t> dropped = {{"stale", 4}, {"nan", 1}, {"checksum", 2}};
  EXPECT_EQ(l.dropped, dropped);
  EXPECT_EQ(s.invalid_reported,
            1 + 2 + 3);  // nan, checksum and the evaluator's refusals; not stale
}

TEST(Snapshot, CollectedOfNeededFromProgressWhenTheLearnerSendsNoCounters) {
  Tracker t({.window_s = 10, .stale_after_s = 5}, 100.0);
  t.on_status(status("learner", "b", 7, 0, 5), 100.0);
  msg::Progress p;
  p.run_id("r1");
  p.version(5);
  p.tasks(8);
  p.done({0, 3, 4});
  t.on_progress(p);
  msg::Progress older = p;
  older.version(4);
  older.done({0, 1, 2, 3, 4, 5, 6});
  t.on_progress(older);  // an older version never replaces a newer one
  const Snapshot s = t.snapshot(101.0);
  ASSERT_EQ(s.learners.size(), 1u);
  EXPECT_EQ(s.learners[0].collected, 3);
  EXPECT_EQ(s.learners[0].needed, 8);
}

TEST(Snapshot, LastIterationRewardsAreTheNewestVersions) {
  Tracker t({.window_s = 10, .stale_after_s = 5}, 100.0);
  t.on_status(status("learner", "b", 7, 0, 3), 100.0);
  auto iteration = [](uint32_t version, double r_imit) {
    msg::Iteration it;
    it.run_id("r1");
    it.version(version);
    it.samples(16);
    msg::NamedValue v;
    v.name("mean_r_imit");
    v.value(r_imit);
    msg::NamedValue a;
    a.name("mean_r_anti");
    a.value(r_imit / 1000);
    it.metrics({v, a});
    return it;
  };
  t.on_iteration(iteration(2, 0.93));
  t.on_iteration(iteration(1, 0.91));  // durable history can arrive out of order
  const Snapshot s = t.snapshot(101.0);
  ASSERT_EQ(s.learners.size(), 1u);
  EXPECT_EQ(s.learners[0].last_iteration_version, 2);
  EXPECT_EQ(s.learners[0].last_iteration_samples, 16);
  EXPECT_DOUBLE_EQ(s.learners[0].mean_r_imit.value(), 0.93);
  EXPECT_DOUBLE_EQ(s.learners[0].mean_r_anti.value(), 0.93e-3);
}

TEST(Snapshot, TopicRatesOverTheWindowWithoutDurableHistory) {
  Tracker t({.window_s = 10, .stale_after_s = 5}, 100.0);
  t.add_topic("dancerl/status");
  t.add_topic("dancerl/weights");
  t.count("dancerl/weights", 1000, 100.1, /*history=*/true);
  t.count("dancerl/weights", 100, 101.0);
  t.count("dancerl/weights", 200, 102.0);
  t.count("dancerl/weights", 300, 103.0);
  Snapshot s = t.snapshot(104.0);  // 4 s since the start
  ASSERT_EQ(s.topics.size(), 2u);
  EXPECT_EQ(s.topics[0].topic, "dancerl/status");
  EXPECT_EQ(s.topics[0].messages, 0);
  const TopicView& w = s.topics[1];
  EXPECT_DOUBLE_EQ(s.window_s, 4.0);
  EXPECT_EQ(w.messages, 3);
  EXPECT_EQ(w.bytes, 600);
  EXPECT_DOUBLE_EQ(w.messages_per_s, 0.75);
  EXPECT_DOUBLE_EQ(w.bytes_per_s, 150.0);
  EXPECT_EQ(w.total_messages, 4);
  // At 112.5 only the message of 103 s is in the window of 10 s.
  s = t.snapshot(112.5);
  EXPECT_DOUBLE_EQ(s.window_s, 10.0);
  EXPECT_EQ(s.topics[1].messages, 1);
  EXPECT_DOUBLE_EQ(s.topics[1].bytes_per_s, 30.0);
}

TEST(Snapshot, TrajectoriesReceivedPerActorAndInvalidByKind) {
  Tracker t({.window_s = 10, .stale_after_s = 5}, 100.0);
  t.on_status(status("actor", "a", 9, 0, 0), 100.0);
  msg::Trajectory traj;
  traj.actor_id("a:9");
  t.on_trajectory(traj, 100.5);
  t.on_trajectory(traj, 101.5);
  t.invalid("dancerl/trajectories", "checksum");
  t.invalid("dancerl/status", "identity");
  t.invalid("dancerl/status", "identity");
  const Snapshot s = t.snapshot(102.0);
  EXPECT_EQ(actor(s, "a:9").trajectories, 2);
  EXPECT_EQ(s.invalid_seen, 3);
  EXPECT_EQ(s.invalid_by_kind.at("dancerl/status/identity"), 2);
  EXPECT_EQ(s.invalid_by_kind.at("dancerl/trajectories/checksum"), 1);
}

// Two learner ids on one run's weights, and what the actors say they refused of the second.
TEST(Snapshot, ASecondLearnerUnderARunIdIsAConflict) {
  Tracker t({.window_s = 10, .stale_after_s = 5}, 100.0);
  t.on_learner("r1", 0xaa);
  t.on_learner("r1", 0xaa);
  t.on_learner("r2", 0xcc);
  EXPECT_TRUE(t.snapshot(101.0).conflicts.empty());
  t.on_learner("r1", 0xbb);
  t.on_status(status("actor", "a", 9, 100.0, 3, {{"conflicts", 2}}), 100.0);
  t.on_status(status("evaluator", "b", 8, 100.0, 3, {{"conflicts", 1}}), 100.0);
  const Snapshot s = t.snapshot(101.0);
  ASSERT_EQ(s.conflicts.size(), 1u);
  EXPECT_EQ(s.conflicts.at("r1"), (std::vector<uint64_t>{0xaa, 0xbb}));
  EXPECT_EQ(s.conflicts_refused, 3);
  const std::string text = view_text(s, {.domain = 211, .listened_s = 1.0});
  EXPECT_NE(
      text.find(
          "CONFLICT: run r1: a second learner publishes under its id (learners seen: "
          "00000000000000aa, 00000000000000bb); the actors and the evaluator keep the first and "
          "refused 3 messages"),
      std::string::npos)
      << text;
  EXPECT_EQ(to_json(s, {.domain = 211})["conflicts"]["refused"], 3);
}

TEST(Render, JsonHasEveryFigureAndNullForUnknownRates) {
  Tracker t({.window_s = 10, .stale_after_s = 5}, 100.0);
  t.add_topic("dancerl/status");
  t.count("dancerl/status", 120, 100.5);
  t.on_status(status("actor", "a", 9, 0, 4, {{"published", 3}}), 100.5);
  t.on_status(status("learner", "b", 7, 0, 4, {{"collected", 1}, {"needed", 4}}), 100.5);
  const nlohmann::json j = to_json(t.snapshot(102.0), {.domain = 211, .listened_s = 2.0});
  EXPECT_EQ(j["domain"], 211);
  ASSERT_EQ(j["participants"].size(), 2u);
  ASSERT_EQ(j["actors"].size(), 1u);
  EXPECT_TRUE(j["actors"][0]["samples_per_s"].is_null());
  EXPECT_EQ(j["actors"][0]["published"], 3);
  EXPECT_EQ(j["learners"][0]["collected"], 1);
  EXPECT_EQ(j["learners"][0]["needed"], 4);
  EXPECT_DOUBLE_EQ(j["topics"][0]["bytes_per_s"].get<double>(), 60.0);  // 120 B over 2 s
  EXPECT_EQ(j["invalid"]["seen"], 0);
  const std::string text = view_text(t.snapshot(102.0), {.domain = 211, .listened_s = 2.0});
  EXPECT_NE(text.find("1 of 4 samples"), std::string::npos) << text;
  EXPECT_NE(text.find("a:9"), std::string::npos) << text;
  EXPECT_EQ(text.find('\x1b'), std::string::npos) << "no terminal codes in the plain text";
}

TEST(Render, HumanBytes) {
  EXPECT_EQ(human_bytes(999), "999 B");
  EXPECT_EQ(human_bytes(4.6e6), "4.6 MB");
  EXPECT_EQ(human_bytes(1500), "1.5 kB");
}

}  // namespace
}  // namespace dancerl::monitor
