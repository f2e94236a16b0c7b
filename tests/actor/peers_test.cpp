// actor/peers: what an actor makes of the other actors' heartbeats, without a bus. A
// heartbeat claims the task in the sender's hands and the one it published last, for the
// sender's run and version only, with the age since the claim was first heard; an actor
// ranks itself among the actors it heard lately by sorted id.

#include "actor/peers.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace dancerl::actor {
namespace {

using std::chrono::seconds;

// A heartbeat of actor "host:pid" (make_status fills in this process's own host and pid).
msg::Status beat(const std::string& host, int pid, int64_t version, double task, double sent,
                 const std::string& run = "run") {
  msg::Status st = wire::make_status(
      run, "actor", 0, version, "collecting",
      {{"task", task}, {"sent", sent}, {"sample_s", 6}, {"score_s", 0}, {"published", 3}});
  st.host(host);
  st.pid(pid);
  return st;
}

TEST(Peers, AHeartbeatClaimsTheTaskInHandAndTheOnePublishedLast) {
  Peers peers("me:1");
  const auto t0 = Clock::now();
  peers.on_status(beat("b", 2, 4, 5, 3), t0);
  std::vector<Claim> claims = peers.claims("run", 4, t0 + seconds(1));
  ASSERT_EQ(claims.size(), 2u);
  EXPECT_EQ(claims[0].task, 5u);
  EXPECT_EQ(claims[1].task, 3u);
  EXPECT_DOUBLE_EQ(claims[0].age_s, 1.0);
  EXPECT_DOUBLE_EQ(claims[0].task_s, 2.0);  // 6 s over 3 published
  // Later heartbeats with the same task keep the age from the first; a new task starts anew.
  peers.on_status(beat("b", 2, 4, 5, 3), t0 + seconds(2));
  EXPECT_DOUBLE_EQ(peers.claims("run", 4, t0 + seconds(3))[0].age_s, 3.0);
  peers.on_status(beat("b", 2, 4, 6, 5), t0 + seconds(3));
  claims = peers.claims("run", 4, t0 + seconds(4));
  ASSERT_EQ(claims.size(), 2u);
  EXPECT_EQ(claims[0].task, 6u);
  EXPECT_DOUBLE_EQ(claims[0].age_s, 1.0);
  EXPECT_EQ(claims[1].task, 5u);  // just published: may be on its way to the learner
  // Idle, the last one published still claimed; none at all once it says so.
  peers.on_status(beat("b", 2, 4, -1, 6), t0 + seconds(5));
  claims = peers.claims("run", 4, t0 + seconds(5));
  ASSERT_EQ(claims.size(), 1u);
  EXPECT_EQ(claims[0].task, 6u);
  peers.on_status(beat("b", 2, 4, -1, -1), t0 + seconds(6));
  EXPECT_TRUE(peers.claims("run", 4, t0 + seconds(6)).empty());
}

TEST(Peers, ClaimsAreOfTheSendersRunAndVersionOnly) {
  Peers peers("me:1");
  peers.on_status(beat("b", 2, 4, 5, -1));
  peers.on_status(beat("c", 3, 5, 1, -1));
  peers.on_status(beat("d", 4, 4, 2, -1, "other run"));
  std::vector<Claim> claims = peers.claims("run", 4);
  ASSERT_EQ(claims.size(), 1u);
  EXPECT_EQ(claims[0].task, 5u);
  ASSERT_EQ(peers.claims("run", 5).size(), 1u);
  EXPECT_EQ(peers.claims("run", 5)[0].task, 1u);
  // A peer that moved on to version 5 holds nothing of version 4 any more.
  peers.on_status(beat("b", 2, 5, 0, -1));
  EXPECT_TRUE(peers.claims("run", 4).empty());
  EXPECT_EQ(peers.claims("run", 5).size(), 2u);
}

TEST(Peers, OwnHeartbeatsAndOtherRolesAreIgnored) {
  Peers peers("me:1");
  peers.on_status(beat("me", 1, 4, 5, 3));
  msg::Status learner = beat("l", 9, 4, 5, 3);
  learner.role("learner");
  peers.on_status(learner);
  EXPECT_TRUE(peers.claims("run", 4).empty());
  EXPECT_EQ(peers.stripe("run"), (Stripe{0, 1}));
}

TEST(Peers, TheStripeIsTheRankAmongTheActorsHeardLately) {
  const auto t0 = Clock::now();
  Peers b("b:2"), a("a:1"), c("c:3");
  for (Peers* p : {&a, &b, &c}) {
    p->on_status(beat("a", 1, 0, -1, -1), t0);
    p->on_status(beat("b", 2, 0, -1, -1), t0);
    p->on_status(beat("c", 3, 7, 1, -1), t0);  // the version does not matter
  }
  EXPECT_EQ(a.stripe("run", t0), (Stripe{0, 3}));
  EXPECT_EQ(b.stripe("run", t0), (Stripe{1, 3}));
  EXPECT_EQ(c.stripe("run", t0), (Stripe{2, 3}));
  EXPECT_EQ(b.stripe("other run", t0), (Stripe{0, 1}));
  // "a" heard again later, "c" not: after kPeerAliveS only "a" and "b" share the tasks.
  const auto later = t0 + seconds(static_cast<int>(kPeerAliveS) + 1);
  b.on_status(beat("a", 1, 0, -1, -1), later);
  EXPECT_EQ(b.stripe("run", later), (Stripe{1, 2}));
}

}  // namespace
}  // namespace dancerl::actor
