// `dancerl launch slurm` against a real Slurm (slurm_cluster.hpp: munged, slurmctld and
// slurmd of this test, one node of 2 CPUs): a tiny-preset run of 3 iterations with 2 actors
// completes as one batch job; the same run requeued mid-iteration (`scontrol requeue`, what
// a preemption does) finishes after its restart with every iteration once, in order; and
// `--dry-run` prints the script while bad options are refused before anything is submitted.
// Needs root and Debian's slurm-wlm and munge; skips with the reason otherwise.

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "storage/metrics_store/store.hpp"
#include "tests/slurm/slurm_cluster.hpp"
#include "tests/slurm/slurm_jobs.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/text_file.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testing::Assets, testing::assets, testing::placeholder_assets, testing::launch_args;
using testing::completed, testing::expect_complete_run, testing::seconds_since, testing::unix_now;
using testing::job_id;
using testing::kDomain, testing::kIterations, testing::kSamplesPerIter;
using testing::poll_until;
using testing::read_text;
using testing::run_dancerl;
using testing::run_shell;
using testing::SlurmCluster;

// What `dancerl monitor --once --json [extra]` sees of run `run` with `env` before it:
// role -> count.
std::map<std::string, int> monitor_roles(const std::string& env, const std::string& run,
                                         const std::string& extra = "") {
  const auto r = run_shell(env + " '" + testing::dancerl_exe() +
                           "' monitor --once --json --listen 4 --domain " +
                           std::to_string(kDomain) + " " + extra + " 2>/dev/null");
  std::map<std::string, int> roles;
  const auto j = nlohmann::json::parse(r.output, nullptr, false);
  if (j.is_discarded() || !j.contains("participants")) return roles;
  for (const auto& p : j["participants"])
    if (p.value("run_id", "") == run) ++roles[p.value("role", "?")];
  return roles;
}

// Waits for the job to run, then asks the monitor (up to 5 times) until it sees the learner
// and both actors.
std::map<std::string, int> monitor_until_all_seen(const SlurmCluster& cluster,
                                                  const std::string& id,
                                                  const std::function<std::string()>& env,
                                                  const std::string& run,
                                                  const std::string& extra = "") {
  std::map<std::string, int> seen;
  if (!cluster.wait_state(id, "RUNNING", 30s)) return seen;
  for (int i = 0; i < 8 && (seen["learner"] < 1 || seen["actor"] < 2); ++i) {
    const std::string e = env();
    if (e == "-") {  // not known yet
      std::this_thread::sleep_for(1s);
      continue;
    }
    seen = monitor_roles(e, run, extra);
  }
  return seen;
}

TEST(Slurm, LaunchSlurmRunsThreeIterationsAsOneJob) {
  SKIP_OR_GET_CLUSTER(cluster);
  ASSERT_TRUE(assets(cluster).error.empty()) << assets(cluster).error;
  const std::string run = "slurm1";
  const fs::path dir = cluster.dir() / "runs" / run;
  const auto t0 = std::chrono::steady_clock::now();
  const auto launched = run_dancerl(launch_args(cluster, assets(cluster), run));
  ASSERT_EQ(launched.exit_code, 0) << launched.output;
  const std::string id = job_id(launched.output);
  ASSERT_FALSE(id.empty()) << launched.output;

  // From the "login node" (this process): through the job's discovery server the monitor sees
  // every role; by SIMPLE (multicast) discovery it sees none, as they announce themselves to
  // the server alone.
  const auto server = [&] {
    const std::string text = read_text(dir / "discovery-server");
    return text.empty() ? std::string("-")
                        : "ROS_DISCOVERY_SERVER=" + text.substr(0, text.find('\n'));
  };
  const std::map<std::string, int> seen = monitor_until_all_seen(cluster, id, server, run);
  EXPECT_EQ(seen.count("learner") ? seen.at("learner") : 0, 1)
      << "the monitor through the discovery server";
  EXPECT_EQ(seen.count("actor") ? seen.at("actor") : 0, 2)
      << "the monitor through the discovery server";
  const std::map<std::string, int> by_multicast = monitor_roles("", run);
  EXPECT_TRUE(by_multicast.empty()) << "a monitor without the discovery server saw the job's roles";

  ASSERT_TRUE(completed(cluster, id, dir, 120s));
  const double wall = seconds_since(t0);
  const auto job = cluster.job(id);
  EXPECT_EQ(job.at("ExitCode"), "0:0");
  EXPECT_EQ(job.at("Restarts"), "0");
  expect_complete_run(dir / "metrics.db", run);
  std::printf(
      "[slurm] job %s: %d iterations, 2 actors, COMPLETED (scontrol show job: no "
      "accounting here) %.1f s after the submission; the monitor through the discovery "
      "server saw the learner and 2 actors, without it none\n",
      id.c_str(), kIterations, wall);
}

TEST(Slurm, SecuredJobGivesEveryRoleTheCertificates) {
  SKIP_OR_GET_CLUSTER(cluster);
  ASSERT_TRUE(assets(cluster).error.empty()) << assets(cluster).error;
  const fs::path certs = cluster.dir() / "certs";
  const auto made = run_shell("sh " + std::string(DANCERL_SOURCE_DIR) +
                              "/deploy/security/make-certs.sh --out " + certs.string() + " 2>&1");
  ASSERT_EQ(made.exit_code, 0) << made.output;
  const std::string run = "slurmsec";
  const fs::path dir = cluster.dir() / "runs" / run;
  // Long enough (8 iterations of 8 samples) for the monitor to find every role while it runs.
  constexpr int kSecuredIterations = 8, kSecuredPerIter = 8;
  const auto launched =
      run_dancerl(launch_args(cluster, assets(cluster), run,
                              {{"--secure", certs.string()},
                               {"--iterations", std::to_string(kSecuredIterations)},
                               {"--samples-per-iter", std::to_string(kSecuredPerIter)}}));
  ASSERT_EQ(launched.exit_code, 0) << launched.output;
  const std::string id = job_id(launched.output);
  ASSERT_FALSE(id.empty()) << launched.output;
  // A monitor with the monitor identity sees every role; one without DDS-Security none.
  const std::map<std::string, int> seen = monitor_until_all_seen(
      cluster, id, [] { return std::string(); }, run, "--secure " + certs.string());
  EXPECT_EQ(seen.count("learner") ? seen.at("learner") : 0, 1) << "the monitor with --secure";
  EXPECT_EQ(seen.count("actor") ? seen.at("actor") : 0, 2) << "the monitor with --secure";
  EXPECT_TRUE(monitor_roles("", run).empty()) << "a monitor without --secure saw the job's roles";
  ASSERT_TRUE(completed(cluster, id, dir, 120s));
  EXPECT_EQ(cluster.job(id).at("ExitCode"), "0:0");
  expect_complete_run(dir / "metrics.db", run, kSecuredPerIter, kSecuredIterations);
  std::printf(
      "[slurm] secured job %s: %d iterations COMPLETED; a monitor with --secure saw the "
      "learner and 2 actors, one without none\n",
      id.c_str(), kSecuredIterations);
}

// The update lines ("v1 -> v2: ...") of a learner log, by version.
std::map<int, int> updates(const std::string& log) {
  std::map<int, int> out;
  for (size_t at = 0; (at = log.find(" -> v", at)) != std::string::npos; ++at) {
    const size_t v = log.rfind('v', at - 1);
    if (v != std::string::npos) ++out[std::atoi(log.c_str() + v + 1)];
  }
  return out;
}

// Preempted twice in the middle of an iteration, the two ways Slurm warns a job: SIGTERM to
// the batch shell alone (`scancel --batch --signal=TERM`, what --signal=B:TERM does before the
// time limit), after which the job requeues itself; then `scontrol requeue` (what a
// preemption does: SIGTERM to every process, the job requeued by Slurm).
TEST(Slurm, JobPreemptedMidIterationResumesAndFinishesEveryIterationOnce) {
  SKIP_OR_GET_CLUSTER(cluster);
  ASSERT_TRUE(assets(cluster).error.empty()) << assets(cluster).error;
  const std::string run = "slurm2";
  const fs::path dir = cluster.dir() / "runs" / run;
  const fs::path db = dir / "metrics.db";
  // 8 samples an iteration (4 an actor), so that an iteration lasts long enough to be
  // interrupted in its middle.
  constexpr int kPerIter = 8;
  const auto launched = run_dancerl(launch_args(
      cluster, assets(cluster), run, {{"--samples-per-iter", std::to_string(kPerIter)}}));
  ASSERT_EQ(launched.exit_code, 0) << launched.output;
  const std::string id = job_id(launched.output);
  ASSERT_FALSE(id.empty()) << launched.output;

  // Mid-iteration v: start `start` runs and its learner has made v-1's update ("v(v-1) -> vv"
  // in its log since the last stop) but not v's: it is collecting v. Read from the learner's
  // log, not the database: the evaluator archives an open version's samples only best
  // effort, and settles them when the iteration's record comes.
  auto mid_iteration = [&](int v, int start) {
    const std::string started = "start " + std::to_string(start) + ": run ";
    return poll_until(
        [&] {
          if (read_text(dir / ("slurm-" + id + ".out")).find(started) == std::string::npos)
            return false;
          const std::string log = read_text(dir / "learner.log");
          const size_t stopped = log.rfind("(stopped; --resume continues)");
          const std::string current = stopped == std::string::npos ? log : log.substr(stopped);
          return current.find("-> v" + std::to_string(v)) != std::string::npos &&
                 current.find("-> v" + std::to_string(v + 1)) == std::string::npos;
        },
        90s);
  };
  ASSERT_TRUE(mid_iteration(1, 1)) << "v1 not collected in 90 s; learner.log:\n"
                                   << read_text(dir / "learner.log");
  const double first_unix = unix_now();
  const auto t_first = std::chrono::steady_clock::now();
  const auto warned = run_shell("scancel --batch --signal=TERM " + id + " 2>&1");
  ASSERT_EQ(warned.exit_code, 0) << warned.output;
  ASSERT_TRUE(mid_iteration(2, 2))
      << "v2 not collected after the first requeue; slurm-" << id << ".out:\n"
      << read_text(dir / ("slurm-" + id + ".out")) << "\nlearner.log:\n"
      << read_text(dir / "learner.log");
  const double restart_s = seconds_since(t_first);
  const double second_unix = unix_now();
  const auto requeue = run_shell("scontrol requeue " + id + " 2>&1");
  ASSERT_EQ(requeue.exit_code, 0) << requeue.output;

  ASSERT_TRUE(completed(cluster, id, dir, 150s));
  const double wall = seconds_since(t_first);
  const auto job = cluster.job(id);
  EXPECT_EQ(job.at("Restarts"), "2");
  EXPECT_EQ(job.at("ExitCode"), "0:0");

  // Each start but the last saved its state on SIGTERM; the first requeued the job itself.
  const std::string out = read_text(dir / ("slurm-" + id + ".out"));
  for (const std::string& line : {std::string("start 1: SIGTERM: the learner saves its state"),
                                  std::string("start 1: stopped before the run's end"),
                                  std::string("start 2: SIGTERM: the learner saves its state"),
                                  "start 3: run " + run + " done"})
    EXPECT_NE(out.find(line), std::string::npos) << line << " in\n" << out;
  // The learner's log, start by start: every update made once, in all.
  const std::string log = read_text(dir / "learner.log");
  const std::string stop = "(stopped; --resume continues)";
  std::vector<std::map<int, int>> starts;
  for (size_t from = 0;;) {
    const size_t at = log.find(stop, from);
    starts.push_back(
        updates(log.substr(from, at == std::string::npos ? std::string::npos : at - from)));
    if (at == std::string::npos) break;
    from = at + stop.size();
  }
  ASSERT_EQ(starts.size(), 3u) << log;
  for (int v = 0; v < kIterations; ++v) {
    int made = 0;
    for (const auto& s : starts) made += s.count(v) ? s.at(v) : 0;
    EXPECT_EQ(made, 1) << "updates of v" << v << ":\n" << log;
  }
  EXPECT_EQ(starts[0].count(0), 1u) << log;
  expect_complete_run(db, run, kPerIter);
  // v1 and v2, collected when SIGTERM came, were made after it by the next start.
  auto store = metrics_store::MetricsStore::open(db.string(), {.read_only = true});
  ASSERT_TRUE(store);
  const auto iterations = store->iterations(run);
  ASSERT_TRUE(iterations && iterations->size() == static_cast<size_t>(kIterations));
  EXPECT_GT((*iterations)[1].finished_unix_s, first_unix);
  EXPECT_GT((*iterations)[2].finished_unix_s, second_unix);
  // Each start's actors (started before its learner, waiting for its weights) delivered: the
  // last start's samples come from 2 actors none of the earlier starts had.
  const auto samples = store->samples(run);
  ASSERT_TRUE(samples);
  std::set<std::string> before, after;
  for (const auto& sample : *samples)
    (sample.received_unix_s > second_unix + 1 ? after : before).insert(sample.actor_id);
  EXPECT_EQ(after.size(), 2u);
  for (const std::string& actor : after) EXPECT_EQ(before.count(actor), 0u) << actor;
  // Every start stopped its actors with SIGTERM: each printed its summary at the end.
  for (const char* name : {"actor-0.log", "actor-1.log"}) {
    std::istringstream lines(read_text(dir / name));
    int summaries = 0;
    for (std::string line; std::getline(lines, line);)
      summaries +=
          line.rfind("dancerl actor: ", 0) == 0 && line.find(" published, ") != std::string::npos;
    EXPECT_EQ(summaries, 3) << name << ":\n" << read_text(dir / name);
  }
  std::printf(
      "[slurm] job %s: SIGTERM to the batch shell while v1 was collected: requeued itself, "
      "running v2 %.1f s later; then scontrol requeue while v2 was collected; COMPLETED %.1f s "
      "after the first SIGTERM, 2 restarts; updates per start v0..v2:",
      id.c_str(), restart_s, wall);
  for (const auto& s : starts) {
    std::printf(" [");
    for (const auto& [v, n] : s) std::printf(" v%d", v);
    std::printf(" ]");
  }
  std::printf("; every iteration once, integrity ok\n");

  // Submitting the finished run again resumes it: a --time is judged by the run's own
  // iterations (a few seconds here, not --iteration-seconds' 60), and --iterations must go
  // beyond its version.
  const auto longer = testing::run_dancerl_split(
      launch_args(cluster, assets(cluster), run,
                  {{"--iterations", "5"}, {"--time", "0:50"}, {"--iteration-seconds", ""}}) +
          " --dry-run",
      cluster.dir());
  EXPECT_EQ(longer.exit_code, 0) << longer.err;
  EXPECT_NE(longer.out.find("\nITERATIONS=5 "), std::string::npos) << longer.out;
  const auto done = testing::run_dancerl_split(
      launch_args(cluster, assets(cluster), run, {{"--iteration-seconds", ""}}), cluster.dir());
  EXPECT_EQ(done.exit_code, 1);
  EXPECT_NE(done.err.find("run 'slurm2' is at version 3 already"), std::string::npos) << done.err;
}

TEST(Slurm, DryRunPrintsTheScriptAndBadOptionsAreRefusedBeforeSubmitting) {
  SKIP_OR_GET_CLUSTER(cluster);
  const Assets& a = placeholder_assets(cluster);
  const int queued = cluster.queued_jobs();
  const fs::path dir = cluster.dir() / "runs" / "dry";
  const auto dry = testing::run_dancerl_split(
      launch_args(cluster, a, "dry", {{"--actors-per-node", ""}}) + " --dry-run", cluster.dir());
  ASSERT_EQ(dry.exit_code, 0) << dry.err;
  EXPECT_EQ(dry.out.rfind("#!/bin/bash\n", 0), 0u) << dry.out;
  for (const std::string line :
       {"#SBATCH --partition=dltest", "#SBATCH --nodes=1",
        "#SBATCH --ntasks-per-node=2",  // the node's 2 CPUs, one actor each
        "#SBATCH --time=10", "#SBATCH --signal=B:TERM@30", "#SBATCH --requeue", "RUN=dry",
        "ITERATIONS=3  # versions in all; a requeued start goes on to the same"})
    EXPECT_NE(dry.out.find("\n" + line + "\n"), std::string::npos) << line << " in\n" << dry.out;
  const fs::path printed = cluster.dir() / "dry.sbatch";
  std::ofstream(printed) << dry.out;
  const auto syntax = run_shell("bash -n '" + printed.string() + "' 2>&1");
  EXPECT_EQ(syntax.exit_code, 0) << syntax.output;
  // deploy/slurm's script is one such script: its job part is the one printed.
  const std::string marker = "# ---- the job";
  const std::string shipped =
      read_text(std::string(DANCERL_SOURCE_DIR) + "/deploy/slurm/dancerl-finetune.sbatch");
  ASSERT_NE(shipped.find(marker), std::string::npos);
  ASSERT_NE(dry.out.find(marker), std::string::npos);
  EXPECT_EQ(shipped.substr(shipped.find(marker)), dry.out.substr(dry.out.find(marker)))
      << "deploy/slurm/dancerl-finetune.sbatch differs from what launch slurm writes: make it "
         "again with --dry-run";

  // The learner's dance-prior weight reaches its options only when given.
  EXPECT_EQ(dry.out.find("--style-weight"), std::string::npos) << dry.out;
  const auto styled = testing::run_dancerl_split(
      launch_args(cluster, a, "dry", {{"--actors-per-node", ""}, {"--style-weight", "0.5"}}) +
          " --dry-run",
      cluster.dir());
  ASSERT_EQ(styled.exit_code, 0) << styled.err;
  EXPECT_NE(styled.out.find("--checkpoint-every 1 --style-weight 0.5)\n"), std::string::npos)
      << styled.out;

  struct Bad {
    std::map<std::string, std::string> change;
    std::string says;
  };
  for (const Bad& bad :
       {Bad{{{"--partition", "nosuch"}},
            "no partition 'nosuch' on this cluster (partitions: dltest)"},
        Bad{{{"--actors-per-node", "0"}}, "--actors-per-node must be at least 1"},
        Bad{{{"--time", "0:40"}}, "--time 0:40 (40 s) is shorter than one iteration"},
        Bad{{{"--time", "0-0:0:40"}}, "--time 0-0:0:40 (40 s) is shorter than one iteration"},
        Bad{{{"--time", "45:00"}}, "--time 45:00 is above partition 'dltest''s limit of 1800 s"},
        Bad{{{"--time", "1:00-5"}}, "--time '1:00-5' is not a Slurm time limit"},
        Bad{{{"--nodes", "2"}}, "partition 'dltest' has 1 nodes"},
        Bad{{{"--actors-per-node", "3"}}, "need more than the 2 CPUs"},
        Bad{{{"--style-prior", "style.prior"}}, "--style-prior starts the dance prior of a"},
        Bad{{{"--style-weight", "0.5"}, {"--style-prior", "nosuch.prior"}}, "nosuch.prior"}}) {
    const auto r =
        testing::run_dancerl_split(launch_args(cluster, a, "bad", bad.change), cluster.dir());
    EXPECT_EQ(r.exit_code, 1) << bad.says;
    EXPECT_EQ(r.out, "") << bad.says;
    EXPECT_EQ(r.err.rfind("dancerl: error: launch slurm: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(bad.says), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line:\n" << r.err;
  }
  EXPECT_EQ(cluster.queued_jobs(), queued) << "a job was submitted";
  EXPECT_FALSE(fs::exists(dir));
  EXPECT_FALSE(fs::exists(cluster.dir() / "runs" / "bad"));
}

// A job whose discovery server cannot listen (its port taken) fails at once, with the reason
// in its output, and is not requeued: it would otherwise hold its nodes with roles that never
// find each other until the time limit.
TEST(Slurm, JobFailsAtOnceWhenItsDiscoveryPortIsTaken) {
  SKIP_OR_GET_CLUSTER(cluster);
  const int taken = socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in any{};
  any.sin_family = AF_INET;
  socklen_t len = sizeof any;
  ASSERT_EQ(bind(taken, reinterpret_cast<sockaddr*>(&any), sizeof any), 0);
  ASSERT_EQ(getsockname(taken, reinterpret_cast<sockaddr*>(&any), &len), 0);
  const int port = ntohs(any.sin_port);
  const std::string run = "porttaken";
  const fs::path dir = cluster.dir() / "runs" / run;
  const auto launched = run_dancerl(launch_args(cluster, placeholder_assets(cluster), run,
                                                {{"--discovery-port", std::to_string(port)}}));
  ASSERT_EQ(launched.exit_code, 0) << launched.output;
  const std::string id = job_id(launched.output);
  ASSERT_FALSE(id.empty()) << launched.output;
  EXPECT_TRUE(cluster.wait_state(id, "FAILED", 60s)) << cluster.job(id)["JobState"];
  close(taken);
  auto job = cluster.job(id);
  EXPECT_EQ(job["ExitCode"], "1:0");
  EXPECT_EQ(job["Restarts"], "0");
  const std::string out = read_text(dir / ("slurm-" + id + ".out"));
  EXPECT_NE(out.find("the discovery server did not start on "), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir / "learner.log")) << "a role started";
}

}  // namespace
}  // namespace dancerl
