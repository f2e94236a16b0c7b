// Faults 2-5 of the cluster tests (1 is discovery_test.cpp): what real machines and networks
// do to a run, on three hosts
// (network namespaces): learner and evaluator on h0, one actor on each of h1 and h2.
//  2. kill -9 of an actor in the middle of an iteration: the iteration completes with the
//     other; no sample is counted twice.
//  3. kill -9 of the learner, restart with --resume: it continues at the next version from
//     its checkpoint; the database passes PRAGMA integrity_check and has no duplicate rows.
//  4. kill -9 of the evaluator, restart: no iteration record is lost.
//  5. the network between the hosts cut for 20 s and restored: the actors resume without a
//     restart.
// Each prints what it checked and the figures ("[cluster] ..." lines).

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include "idl/bus/shm_cleanup.hpp"
#include "tests/cluster/cluster_run.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testing::ClusterRun;
using testing::Hosts;

#define SKIP_UNLESS_CLUSTER()                                                                      \
  do {                                                                                             \
    if (const std::string why = testing::cluster_skip_reason(); !why.empty()) GTEST_SKIP() << why; \
    ASSERT_TRUE(testing::cluster_assets().error.empty()) << testing::cluster_assets().error;       \
  } while (0)

int64_t dropped(const metrics_store::IterationRecord& it, const std::string& reason) {
  for (const auto& [name, n] : it.dropped)
    if (name == reason) return n;
  return 0;
}

// Per version: distinct tasks in the samples table, and rows beyond one per task.
struct TaskCounts {
  std::map<int64_t, std::set<int64_t>> tasks;
  std::map<int64_t, int> extra_rows;
};
TaskCounts count_tasks(const std::vector<metrics_store::SampleRecord>& samples) {
  TaskCounts c;
  std::map<std::pair<int64_t, int64_t>, int> rows;
  for (const auto& s : samples) {
    c.tasks[s.version].insert(s.task_id);
    if (++rows[{s.version, s.task_id}] > 1) ++c.extra_rows[s.version];
  }
  return c;
}

// Every iteration used each of its tasks once: the learner's count, the distinct tasks the
// evaluator archived, and any second copy of a task explained by the learner's drops.
// A learner killed and resumed redoes a version: what its predecessor received is archived
// but dropped by nobody, so `learner_restarted` skips that last check.
void expect_each_task_counted_once(const ClusterRun& run, int per_iter, int versions,
                                   bool learner_restarted = false) {
  const auto iterations = run.iterations();
  ASSERT_EQ(iterations.size(), static_cast<size_t>(versions));
  const TaskCounts c = count_tasks(run.samples());
  int64_t extra = 0, explained = 0;
  for (const auto& it : iterations) {
    EXPECT_EQ(it.samples, per_iter) << "version " << it.version << ": the learner's count";
    EXPECT_EQ(c.tasks.count(it.version) ? c.tasks.at(it.version).size() : 0u,
              static_cast<size_t>(per_iter))
        << "distinct tasks of version " << it.version;
    // A late copy of the last version's task would be counted stale by an iteration that
    // never comes: leave the last version out of the sum.
    if (it.version + 1 < versions)
      extra += c.extra_rows.count(it.version) ? c.extra_rows.at(it.version) : 0;
    explained += dropped(it, "duplicate") + dropped(it, "stale");
  }
  // A second copy of a task (another actor finished it too) reached the learner as well,
  // which dropped it: it was never counted twice.
  if (!learner_restarted) {
    EXPECT_LE(extra, explained) << "second copies of tasks the learner did not drop";
  }
  std::printf(
      "[cluster]   each of %d versions: %d samples in the update, %d distinct tasks archived; "
      "%lld second copies archived (versions before the last), %lld dropped by the learner as "
      "duplicate/stale\n",
      versions, per_iter, per_iter, static_cast<long long>(extra),
      static_cast<long long>(explained));
}

// The /dev/shm files a process of ours has open or mapped (Fast DDS's shared memory).
std::set<std::string> shm_files_of(pid_t pid) {
  std::set<std::string> files;
  std::error_code ec;
  for (const auto& fd : fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec)) {
    const std::string target = fs::read_symlink(fd.path(), ec).string();
    if (!ec && target.rfind("/dev/shm/", 0) == 0) files.insert(target);
  }
  std::FILE* maps = std::fopen(("/proc/" + std::to_string(pid) + "/maps").c_str(), "r");
  if (maps != nullptr) {
    char line[1024];
    while (std::fgets(line, sizeof line, maps) != nullptr) {
      const char* at = std::strstr(line, "/dev/shm/");
      if (at == nullptr) continue;
      std::string path(at);
      while (!path.empty() && (path.back() == '\n' || path.back() == ' ')) path.pop_back();
      if (path.size() > 10 && path.compare(path.size() - 10, 10, " (deleted)") == 0) continue;
      files.insert(path);
    }
    std::fclose(maps);
  }
  return files;
}

TEST(ClusterFaults, ActorKilledMidIterationTheOtherFinishesIt) {
  SKIP_UNLESS_CLUSTER();
  Hosts hosts("ak", 3);
  ASSERT_TRUE(hosts.ok()) << hosts.error();
  // Here the roles run with the large-data profiles (deploy/fastdds/large-data.xml).
  ClusterRun run(hosts,
                 {.tag = "actorkill",
                  .domain = 218,
                  .samples_per_iter = 16,
                  .samples_per_track = 4,
                  .profiles = std::string(DANCERL_SOURCE_DIR) + "/deploy/fastdds/large-data.xml"});
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t evaluator = run.start_evaluator(0);
  const pid_t learner = run.start_learner(0, 2);
  const pid_t victim = run.start_actor(1, "actor1");
  const pid_t survivor = run.start_actor(2, "actor2");
  ASSERT_TRUE(evaluator > 0 && learner > 0 && victim > 0 && survivor > 0);
  // The victim dies right after its first sample of version 1 has arrived: the iteration is
  // under way. Its log line comes when the write returns, but with the large-data profile's
  // asynchronous publication the sample may still be in the actor's send queue then (a kill
  // at that moment lost it once), so the kill waits until the evaluator has archived it (it
  // writes once a second, by when the victim may have done a few more: 16 samples a version
  // keep the iteration unfinished at the kill).
  ASSERT_TRUE(run.wait_log("actor1", ": v1 task", 90s)) << run.log("actor1") << run.log("learner");
  const auto from_victim = [&](const metrics_store::SampleRecord& s) {
    return s.actor_id.find(":" + std::to_string(victim)) != std::string::npos;
  };
  ClusterRun::wait_for([&] {
    const auto samples = run.samples();
    return std::any_of(samples.begin(), samples.end(),
                       [&](const auto& s) { return from_victim(s) && s.version == 1; });
  }, 20s);
  const std::set<std::string> victim_shm = shm_files_of(victim);
  const double kill_unix = testing::unix_now();
  hosts.stop(victim, SIGKILL);
  const double kill_s = testing::seconds_since(t0);
  ASSERT_TRUE(hosts.wait_exit(learner, 90s)) << "the run did not finish without the killed actor:\n"
                                             << run.log("learner") << run.log("actor2");
  EXPECT_EQ(hosts.status(learner), 0);
  const double done_s = testing::seconds_since(t0);
  ASSERT_TRUE(run.archived_iterations(2, 45s));
  hosts.stop(survivor, SIGTERM);
  hosts.stop(evaluator, SIGTERM);

  std::printf(
      "[cluster] test 2: kill -9 of actor1 (h1) after its first sample of v1, at %.1f s; run done "
      "at %.1f s\n",
      kill_s, done_s);
  int victim_v1 = 0, victim_after = 0, survivor_after = 0;
  for (const auto& s : run.samples()) {
    if (from_victim(s) && s.version == 1) ++victim_v1;
    if (from_victim(s) && s.received_unix_s > kill_unix + 1.0) ++victim_after;
    if (!from_victim(s) && s.received_unix_s > kill_unix) ++survivor_after;
  }
  EXPECT_GE(victim_v1, 1) << "the killed actor had delivered a sample of version 1";
  EXPECT_EQ(victim_after, 0) << "samples of the killed actor after its death";
  EXPECT_GE(survivor_after, 1) << "the survivor did the rest of v1";
  std::printf(
      "[cluster]   actor1 delivered %d samples of v1 before it died, none after; actor2 delivered "
      "%d after\n",
      victim_v1, survivor_after);
  expect_each_task_counted_once(run, 16, 2);

  // The killed actor's shared-memory files are left behind; the cleanup removes them.
  int left = 0;
  for (const std::string& f : victim_shm) left += fs::exists(f) ? 1 : 0;
  const bus::ShmCleanReport cleaned = bus::clean_stale_shared_memory();
  int remaining = 0;
  for (const std::string& f : victim_shm) remaining += fs::exists(f) ? 1 : 0;
  std::printf(
      "[cluster]   the killed actor had %zu files in /dev/shm, %d left after its death; the "
      "cleanup "
      "removed %d segments and %d ports (%d files in use kept); %d of its files remain\n",
      victim_shm.size(), left, cleaned.segments_removed, cleaned.ports_removed, cleaned.in_use,
      remaining);
  EXPECT_FALSE(victim_shm.empty()) << "the actor used no shared memory";
  EXPECT_EQ(remaining, 0) << "files of the dead actor still in /dev/shm";
}

TEST(ClusterFaults, LearnerKilledThenResumedContinuesAtTheNextVersion) {
  SKIP_UNLESS_CLUSTER();
  Hosts hosts("lk", 3);
  ASSERT_TRUE(hosts.ok()) << hosts.error();
  ClusterRun run(hosts, {.tag = "learnerkill", .domain = 219});
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t evaluator = run.start_evaluator(0);
  const pid_t learner = run.start_learner(0, 10);
  const pid_t a1 = run.start_actor(1, "actor1");
  const pid_t a2 = run.start_actor(2, "actor2");
  ASSERT_TRUE(evaluator > 0 && learner > 0 && a1 > 0 && a2 > 0);
  // v1 is published after the checkpoint of v1 is written: kill the learner while the
  // actors work on v1.
  ASSERT_TRUE(ClusterRun::wait_for(
      [&] {
        return run.log("actor1").find(": v1 task") != std::string::npos ||
               run.log("actor2").find(": v1 task") != std::string::npos;
      },
      90s))
      << run.log("learner");
  hosts.stop(learner, SIGKILL);
  const double kill_s = testing::seconds_since(t0);
  const size_t log_at_kill = run.log("learner").size();
  ASSERT_TRUE(fs::exists(run.state()));
  std::this_thread::sleep_for(1s);
  const auto t_restart = std::chrono::steady_clock::now();
  const double restart_unix = testing::unix_now();
  const pid_t resumed = run.start_learner(0, 1, /*resume=*/true);
  ASSERT_GT(resumed, 0);
  ASSERT_TRUE(hosts.wait_exit(resumed, 90s)) << "the resumed learner did not finish v1:\n"
                                             << run.log("learner");
  EXPECT_EQ(hosts.status(resumed), 0) << run.log("learner");
  const double resumed_s = testing::seconds_since(t_restart);
  ASSERT_TRUE(run.archived_iterations(2, 45s));
  for (pid_t p : {a1, a2, evaluator}) hosts.stop(p, SIGTERM);

  const std::string after = run.log("learner").substr(log_at_kill);
  std::printf(
      "[cluster] test 3: kill -9 of the learner while the actors sampled v1, at %.1f s; restarted "
      "with "
      "--resume 1 s later; v1 done %.1f s after the restart\n",
      kill_s, resumed_s);
  EXPECT_NE(after.find("v1 -> v2"), std::string::npos) << "the resumed learner's log:\n" << after;
  EXPECT_EQ(after.find("v0 -> v1"), std::string::npos) << "the resumed learner redid v0:\n"
                                                       << after;
  const auto iterations = run.iterations();
  ASSERT_EQ(iterations.size(), 2u);
  for (int v = 0; v < 2; ++v) EXPECT_EQ(iterations[static_cast<size_t>(v)].version, v);
  EXPECT_LT(iterations[0].finished_unix_s, restart_unix)
      << "v0's update came from the first learner";
  EXPECT_GT(iterations[1].finished_unix_s, restart_unix)
      << "v1's update came from the resumed learner";
  const bool redone = run.log("actor1").find("again") != std::string::npos ||
                      run.log("actor2").find("again") != std::string::npos;
  EXPECT_TRUE(redone) << "no actor saw v1 republished by the resumed learner";
  expect_each_task_counted_once(run, 4, 2, /*learner_restarted=*/true);
  const std::string integrity = run.integrity_check();
  EXPECT_EQ(integrity, "ok");
  const int duplicates = run.duplicate_rows();
  EXPECT_EQ(duplicates, 0);
  std::printf(
      "[cluster]   resumed at v1 (its log: 'v1 -> v2', no 'v0 -> v1'); iterations archived: 0 "
      "(before), "
      "1 (after the restart); PRAGMA integrity_check: %s; duplicate rows: %d; actors redid v1's "
      "open tasks: %s\n",
      integrity.c_str(), duplicates, redone ? "yes" : "no");
}

TEST(ClusterFaults, EvaluatorKilledThenRestartedLosesNoIteration) {
  SKIP_UNLESS_CLUSTER();
  Hosts hosts("ek", 3);
  ASSERT_TRUE(hosts.ok()) << hosts.error();
  ClusterRun run(hosts, {.tag = "evaluatorkill", .domain = 220});
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t evaluator = run.start_evaluator(0);
  const pid_t learner = run.start_learner(0, 3);
  const pid_t a1 = run.start_actor(1, "actor1");
  const pid_t a2 = run.start_actor(2, "actor2");
  ASSERT_TRUE(evaluator > 0 && learner > 0 && a1 > 0 && a2 > 0);
  ASSERT_TRUE(ClusterRun::wait_for([&] { return !run.iterations().empty(); }, 90s))
      << run.log("evaluator");
  hosts.stop(evaluator, SIGKILL);
  const double kill_s = testing::seconds_since(t0);
  const size_t archived_at_kill = run.iterations().size();
  // Iteration 1 is made and published while no evaluator runs.
  ASSERT_TRUE(run.wait_log("learner", "v1 -> v2", 60s)) << run.log("learner");
  const auto t_restart = std::chrono::steady_clock::now();
  const double restart_s = testing::seconds_since(t0);
  const pid_t restarted = run.start_evaluator(0);
  ASSERT_GT(restarted, 0);
  ASSERT_TRUE(hosts.wait_exit(learner, 90s)) << run.log("learner");
  EXPECT_EQ(hosts.status(learner), 0);
  ASSERT_TRUE(run.archived_iterations(3, 45s));
  const double caught_up_s = testing::seconds_since(t_restart);
  for (pid_t p : {a1, a2, restarted}) hosts.stop(p, SIGTERM);

  const auto iterations = run.iterations();
  ASSERT_EQ(iterations.size(), 3u);
  for (int v = 0; v < 3; ++v) {
    EXPECT_EQ(iterations[static_cast<size_t>(v)].version, v);
    EXPECT_EQ(iterations[static_cast<size_t>(v)].samples, 4);
  }
  const TaskCounts c = count_tasks(run.samples());
  const size_t v1_tasks = c.tasks.count(1) ? c.tasks.at(1).size() : 0;
  EXPECT_EQ(run.integrity_check(), "ok");
  EXPECT_EQ(run.duplicate_rows(), 0);
  std::printf(
      "[cluster] test 4: kill -9 of the evaluator at %.1f s (%zu iterations archived), restarted "
      "at %.1f s "
      "after the learner had published v1's update; all 3 iteration records archived %.1f s after "
      "the "
      "restart (v1's from the transient-local history); samples of v1 archived: %zu of 4 "
      "(trajectories "
      "are volatile: those sent while it was down are not replayed); integrity ok, no duplicate "
      "rows\n",
      kill_s, archived_at_kill, restart_s, caught_up_s, v1_tasks);
}

TEST(ClusterFaults, NetworkCutFor20sActorsResumeWithoutRestart) {
  SKIP_UNLESS_CLUSTER();
  Hosts hosts("cut", 3);
  ASSERT_TRUE(hosts.ok()) << hosts.error();
  // lan-multicast.xml: a 10 s participant lease, so the 20 s cut ends every match and the
  // hosts must rediscover each other.
  ClusterRun run(
      hosts, {.tag = "netcut",
              .domain = 221,
              .samples_per_iter = 8,
              .samples_per_track = 4,
              .profiles = std::string(DANCERL_SOURCE_DIR) + "/deploy/fastdds/lan-multicast.xml"});
  const pid_t evaluator = run.start_evaluator(0);
  const pid_t learner = run.start_learner(0, 2);
  const pid_t a1 = run.start_actor(1, "actor1");
  const pid_t a2 = run.start_actor(2, "actor2");
  ASSERT_TRUE(evaluator > 0 && learner > 0 && a1 > 0 && a2 > 0);
  ASSERT_TRUE(ClusterRun::wait_for(
      [&] {
        return run.log("actor1").find(": v1 task") != std::string::npos ||
               run.log("actor2").find(": v1 task") != std::string::npos;
      },
      90s))
      << run.log("learner");
  ASSERT_TRUE(hosts.set_link(1, false) && hosts.set_link(2, false));
  const double cut_unix = testing::unix_now();
  const size_t iterations_at_cut = run.iterations().size();
  std::this_thread::sleep_for(20s);
  const size_t iterations_in_cut = run.iterations().size();
  const double restore_unix = testing::unix_now();
  ASSERT_TRUE(hosts.set_link(1, true) && hosts.set_link(2, true));
  const auto t_restore = std::chrono::steady_clock::now();
  double first_sample_s = -1;
  ClusterRun::wait_for(
      [&] {
        for (const auto& s : run.samples())
          if (s.received_unix_s > restore_unix) return true;
        return false;
      },
      60s);
  first_sample_s = testing::seconds_since(t_restore);
  ASSERT_TRUE(hosts.wait_exit(learner, 90s))
      << "the run did not finish after the network came back:\n"
      << run.log("learner") << run.log("actor1");
  EXPECT_EQ(hosts.status(learner), 0);
  const double done_s = testing::seconds_since(t_restore);
  ASSERT_TRUE(run.archived_iterations(2, 45s));
  const bool a1_alive = hosts.running(a1), a2_alive = hosts.running(a2);
  for (pid_t p : {a1, a2, evaluator}) hosts.stop(p, SIGTERM);

  int during = 0, after_a1 = 0, after_a2 = 0;
  for (const auto& s : run.samples()) {
    if (s.received_unix_s > cut_unix + 0.5 && s.received_unix_s < restore_unix) ++during;
    if (s.received_unix_s > restore_unix &&
        s.actor_id.find(":" + std::to_string(a1)) != std::string::npos)
      ++after_a1;
    if (s.received_unix_s > restore_unix &&
        s.actor_id.find(":" + std::to_string(a2)) != std::string::npos)
      ++after_a2;
  }
  std::printf(
      "[cluster] test 5: both actor hosts unplugged at the switch for 20 s during v1: %d samples "
      "and %zu "
      "new iterations arrived during the cut; first sample %.1f s after the restore, run done %.1f "
      "s after "
      "it; samples after the restore: actor1 %d, actor2 %d, from the same processes (never "
      "restarted)\n",
      during, iterations_in_cut - iterations_at_cut, first_sample_s, done_s, after_a1, after_a2);
  const bool redid = run.log("actor1").find("not accepted after") != std::string::npos ||
                     run.log("actor2").find("not accepted after") != std::string::npos;
  std::printf("[cluster]   an actor redid tasks its lost trajectories carried: %s\n",
              redid ? "yes" : "no");
  EXPECT_EQ(during, 0) << "samples crossed the cut network";
  EXPECT_EQ(iterations_in_cut, iterations_at_cut) << "the learner went on without its actors";
  EXPECT_TRUE(a1_alive && a2_alive) << "an actor ended";
  EXPECT_GT(after_a1, 0) << "actor1 did not resume";
  EXPECT_GT(after_a2, 0) << "actor2 did not resume";
  expect_each_task_counted_once(run, 8, 2);
}

}  // namespace
}  // namespace dancerl
