// Discovery across machines: three hosts (network namespaces on one switch): the learner and the
// evaluator on h0, one actor on each of h1 and h2. A 3-iteration run completes first with
// multicast discovery (deploy/fastdds/lan-multicast.xml), then with all multicast dropped by
// nftables on every host and a Fast DDS discovery server on h0: the learner and evaluator
// use deploy/fastdds/discovery-client.xml, the actors the built-in profiles with
// ROS_DISCOVERY_SERVER (what `dancerl launch cluster` gives them).

#include <gtest/gtest.h>
#include <signal.h>

#include <cstdio>
#include <map>
#include <set>

#include "tests/cluster/cluster_run.hpp"

namespace dancerl {
namespace {

using namespace std::chrono_literals;
using testing::ClusterRun;
using testing::Hosts;

constexpr int kIterations = 3;

// Runs learner + evaluator on h0 and an actor on h1 and h2 until the learner has made
// kIterations updates; checks the database; returns the wall time.
double three_iterations(ClusterRun& run, const std::vector<std::string>& server_env_h0,
                        const std::vector<std::string>& actor_env) {
  const auto t0 = std::chrono::steady_clock::now();
  Hosts& hosts = run.hosts();
  const pid_t evaluator = run.start_evaluator(0, server_env_h0);
  const pid_t learner = run.start_learner(0, kIterations, false, server_env_h0);
  const pid_t a1 = run.start_actor(1, "actor1", actor_env);
  const pid_t a2 = run.start_actor(2, "actor2", actor_env);
  EXPECT_TRUE(evaluator > 0 && learner > 0 && a1 > 0 && a2 > 0);
  const bool learner_done = hosts.wait_exit(learner, 100s);
  EXPECT_TRUE(learner_done) << "the learner did not finish " << kIterations
                            << " iterations in 100 s; its log:\n"
                            << run.log("learner") << "\nactor1:\n"
                            << run.log("actor1");
  const double wall = testing::seconds_since(t0);
  EXPECT_EQ(hosts.status(learner), 0) << run.log("learner");
  EXPECT_TRUE(run.archived_iterations(kIterations, 45s));
  for (pid_t p : {a1, a2, evaluator}) hosts.stop(p, SIGTERM);

  const auto iterations = run.iterations();
  EXPECT_EQ(iterations.size(), static_cast<size_t>(kIterations));
  for (const auto& it : iterations) EXPECT_EQ(it.samples, 4) << "version " << it.version;
  std::map<std::string, int> per_actor;
  std::set<std::pair<int64_t, int64_t>> tasks;
  for (const auto& s : run.samples()) {
    ++per_actor[s.actor_id];
    if (s.version < kIterations) tasks.emplace(s.version, s.task_id);
  }
  EXPECT_EQ(tasks.size(), static_cast<size_t>(4 * kIterations))
      << "every task of versions 0..2 archived";
  // Both remote hosts took part: samples came over the network from each actor namespace.
  EXPECT_EQ(per_actor.size(), 2u) << "actors that delivered samples";
  std::printf(
      "[cluster]   %d iterations in %.1f s wall; %zu distinct tasks archived; samples per actor:",
      static_cast<int>(iterations.size()), wall, tasks.size());
  for (const auto& [id, n] : per_actor) std::printf(" %s=%d", id.c_str(), n);
  std::printf("\n");
  return wall;
}

TEST(ClusterDiscovery, MulticastThenDiscoveryServerWithMulticastBlocked) {
  if (const std::string why = testing::cluster_skip_reason(); !why.empty()) GTEST_SKIP() << why;
  ASSERT_TRUE(testing::cluster_assets().error.empty()) << testing::cluster_assets().error;
  const std::string fastdds = std::string(DANCERL_SOURCE_DIR) + "/deploy/fastdds/";
  {
    Hosts hosts("mc", 3);
    ASSERT_TRUE(hosts.ok()) << hosts.error();
    ClusterRun run(hosts,
                   {.tag = "multicast", .domain = 216, .profiles = fastdds + "lan-multicast.xml"});
    std::printf(
        "[cluster] test 1a: multicast discovery across 3 namespaces (lan-multicast.xml), %d "
        "iterations\n",
        kIterations);
    three_iterations(run, {}, {});
  }
  {
    Hosts hosts("ds", 3);
    ASSERT_TRUE(hosts.ok()) << hosts.error();
    ASSERT_TRUE(hosts.multicast_reaches(1, 2))
        << "multicast does not cross the switch even before the block";
    for (int h = 0; h < 3; ++h)
      ASSERT_TRUE(hosts.block_multicast(h)) << "nftables in " << hosts.ns(h);
    ASSERT_FALSE(hosts.multicast_reaches(1, 2))
        << "multicast still crosses with the nftables rules";
    std::printf(
        "[cluster]   multicast probe h1 -> h2: received before the nftables rules, not after\n");
    ClusterRun run(hosts, {.tag = "dserver", .domain = 217});
    // The server listens on h0's address; the profile names that address (10.216.0.1).
    const pid_t server =
        hosts.start(0, {"fast-discovery-server", "-i", "0", "-l", Hosts::address(0), "-p", "11811"},
                    run.log_path("discovery-server"));
    ASSERT_GT(server, 0);
    std::printf(
        "[cluster] test 1b: multicast dropped by nftables on all 3 hosts; discovery server on "
        "%s:11811\n",
        Hosts::address(0).c_str());
    three_iterations(run, {"DANCERL_PROFILES=" + fastdds + "discovery-client.xml"},
                     {"ROS_DISCOVERY_SERVER=" + Hosts::address(0) + ":11811"});
    long dropped = 0;
    for (int h = 0; h < 3; ++h) dropped += hosts.multicast_dropped(h);
    std::printf("[cluster]   nftables dropped %ld multicast packets (probes included)\n", dropped);
    EXPECT_TRUE(hosts.running(server)) << "the discovery server ended early:\n"
                                       << run.log("discovery-server");
    hosts.stop(server, SIGTERM);
  }
}

}  // namespace
}  // namespace dancerl
