// `dancerl launch slurm --job policy` against a real Slurm (slurm_cluster.hpp): the imitation
// policy's training as one batch job of the fine-tuning's shape — discovery server, evaluator
// and policy learner on the first node, the actors (`actor --job policy`) through one srun
// step. A tiny policy of 3 iterations with 2 actors, requeued (`scontrol requeue`, what a
// preemption does) while its second iteration is collected, resumes from policy.state and
// finishes with every iteration once; its dry run prints the settings of the policy job with
// the body every job shares (deploy/slurm/dancerl-policy.sbatch is one). Needs root and
// Debian's slurm-wlm and munge; skips with the reason otherwise.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "storage/metrics_store/store.hpp"
#include "tests/slurm/slurm_cluster.hpp"
#include "tests/slurm/slurm_jobs.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/text_file.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testing::assets, testing::launch_args, testing::job_id, testing::completed;
using testing::poll_until;
using testing::read_text;
using testing::run_dancerl;
using testing::run_shell;
using testing::SlurmCluster;

// Rollouts of an iteration: with 512 steps each, an iteration lasts seconds, long enough to be
// interrupted in its middle.
constexpr int kRollouts = 8;

// The policy job's arguments: the tests' settings with a tiny policy, 8 rollouts of 512 steps.
std::string policy_args(const SlurmCluster& cluster, const std::string& run) {
  return launch_args(cluster, assets(cluster), run,
                     {{"--job", "policy"},
                      {"--rollouts", std::to_string(kRollouts)},
                      {"--steps", "512"},
                      {"--episode-steps", "100"}}) +
         " --tiny";
}

// True once the current start `start` of the job runs and its policy learner has finished
// iteration v - 1 but not v (it collects v), read from its log since the last stop.
bool collecting(const fs::path& dir, const std::string& id, int v, int start) {
  const std::string started = "start " + std::to_string(start) + ": run ";
  return poll_until(
      [&] {
        if (read_text(dir / ("slurm-" + id + ".out")).find(started) == std::string::npos)
          return false;
        const std::string log = "\n" + read_text(dir / "learner.log");
        const size_t stopped = log.rfind("(stopped)");
        const std::string current = stopped == std::string::npos ? log : log.substr(stopped);
        return current.find("\niteration " + std::to_string(v - 1) + ":") != std::string::npos &&
               current.find("\niteration " + std::to_string(v) + ":") == std::string::npos;
      },
      120s);
}

TEST(SlurmPolicy, PolicyJobRequeuedMidIterationResumesAndFinishesEveryIterationOnce) {
  SKIP_OR_GET_CLUSTER(cluster);
  ASSERT_TRUE(assets(cluster).error.empty()) << assets(cluster).error;
  const std::string run = "slurmpolicy";
  const fs::path dir = cluster.dir() / "runs" / run;
  const auto launched = run_dancerl(policy_args(cluster, run));
  ASSERT_EQ(launched.exit_code, 0) << launched.output;
  const std::string id = job_id(launched.output);
  ASSERT_FALSE(id.empty()) << launched.output;
  ASSERT_TRUE(collecting(dir, id, 1, 1))
      << "v1 not collected; slurm-" << id << ".out:\n"
      << read_text(dir / ("slurm-" + id + ".out")) << "\nlearner.log:\n"
      << read_text(dir / "learner.log");
  const double requeued_unix = testing::unix_now();
  const auto requeue = run_shell("scontrol requeue " + id + " 2>&1");
  ASSERT_EQ(requeue.exit_code, 0) << requeue.output;
  ASSERT_TRUE(completed(cluster, id, dir, 180s));
  const auto job = cluster.job(id);
  EXPECT_EQ(job.at("Restarts"), "1");
  EXPECT_EQ(job.at("ExitCode"), "0:0");

  const std::string out = read_text(dir / ("slurm-" + id + ".out"));
  for (const std::string& line : {std::string("start 1: SIGTERM: the learner saves its state"),
                                  "start 2: run " + run + " done: 3 versions"})
    EXPECT_NE(out.find(line), std::string::npos) << line << " in\n" << out;
  // Each start's closing line: the first stopped (saving its state), the two made the 3
  // iterations between them, each once, and collected no rollout twice.
  const std::string log = "\n" + read_text(dir / "learner.log");
  int made = 0, accepted = 0, dropped = 0, closings = 0;
  for (size_t at = 0;
       (at = log.find("dancerl policy-learner: iteration ", at)) != std::string::npos; ++at) {
    int version = 0, m = 0, a = 0, d = 0;
    if (std::sscanf(log.c_str() + at,
                    "dancerl policy-learner: iteration %d, %d made, %d rollouts "
                    "accepted, %d dropped",
                    &version, &m, &a, &d) == 4) {
      made += m;
      accepted += a;
      dropped += d;
      ++closings;
    }
  }
  EXPECT_EQ(closings, 2) << log;
  EXPECT_EQ(made, testing::kIterations) << log;
  EXPECT_EQ(accepted, testing::kIterations * kRollouts) << log;
  EXPECT_LE(dropped, 2) << log;  // duplicates: hardly any (actor/peers.hpp; 0 in the runs seen)
  EXPECT_NE(log.find("(stopped)"), std::string::npos) << log;
  for (int v = 0; v < testing::kIterations; ++v) {
    const std::string line = "\niteration " + std::to_string(v) + ":";
    const size_t first = log.find(line);
    EXPECT_NE(first, std::string::npos) << line << " in\n" << log;
    EXPECT_EQ(log.find(line, first + 1), std::string::npos) << "v" << v << " made twice:\n" << log;
  }
  testing::expect_complete_run(dir / "metrics.db", run, kRollouts);
  auto store =
      metrics_store::MetricsStore::open((dir / "metrics.db").string(), {.read_only = true});
  ASSERT_TRUE(store);
  const auto iterations = store->iterations(run);
  ASSERT_TRUE(iterations && iterations->size() == 3u);
  EXPECT_GT((*iterations)[2].finished_unix_s, requeued_unix);  // made by the second start
  const auto evals = store->evaluations(run);
  ASSERT_TRUE(evals && !evals->empty());
  EXPECT_EQ(evals->back().version, testing::kIterations) << "the last version's evaluation";
  // Submitting the finished run again is refused: its policy.state is at the last version.
  const auto again = testing::run_dancerl_split(policy_args(cluster, run), cluster.dir());
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.err.find("run 'slurmpolicy' is at version 3 already"), std::string::npos)
      << again.err;
  std::printf(
      "[slurm] policy job %s: requeued while v1 was collected; COMPLETED after 1 restart, "
      "every iteration once, %d rollouts dropped\n",
      id.c_str(), dropped);
}

TEST(SlurmPolicy, DryRunPrintsThePolicyJobsSettingsWithTheSharedBody) {
  SKIP_OR_GET_CLUSTER(cluster);
  const auto& a = testing::placeholder_assets(cluster);
  const auto dry = testing::run_dancerl_split(
      launch_args(cluster, a, "drypolicy", {{"--job", "policy"}, {"--rollouts", "6"}}) +
          " --dry-run",
      cluster.dir());
  ASSERT_EQ(dry.exit_code, 0) << dry.err;
  for (const std::string line :
       {"# One dancerl imitation policy training run as a Slurm batch job, written by `dancerl "
        "launch slurm`",
        "ACTOR_OPTIONS=(--job policy)  # the actors' job",
        "LEARNER=policy-learner  # the learner's command",
        "STATE=policy.state  # its state in RUN_DIR: a start that finds it resumes from it",
        "LEARNER_UNTIL=--iterations  # its flag for ITERATIONS",
        "NEW_RUN_OPTIONS=()  # what the first start passes instead of --resume",
        "LEARNER_OPTIONS=(--rollouts 6 --steps 1024 --episode-steps 300 --checkpoint-every 5 "
        "--style-weight 0.5 --lr 5e-05 --seed 1 --wait-for-evaluator 30)"})
    EXPECT_NE(dry.out.find("\n" + line + "\n"), std::string::npos) << line << " in\n" << dry.out;
  EXPECT_EQ(dry.out.find("\nBASE="), std::string::npos) << "the policy job has no base model";
  const fs::path printed = cluster.dir() / "drypolicy.sbatch";
  std::ofstream(printed) << dry.out;
  const auto syntax = run_shell("bash -n '" + printed.string() + "' 2>&1");
  EXPECT_EQ(syntax.exit_code, 0) << syntax.output;
  // deploy/slurm's policy script is one such script: its job part is the one printed.
  const std::string marker = "# ---- the job";
  const std::string shipped =
      read_text(std::string(DANCERL_SOURCE_DIR) + "/deploy/slurm/dancerl-policy.sbatch");
  ASSERT_NE(shipped.find(marker), std::string::npos);
  EXPECT_EQ(shipped.substr(shipped.find(marker)), dry.out.substr(dry.out.find(marker)))
      << "deploy/slurm/dancerl-policy.sbatch differs from what launch slurm writes: make it "
         "again with --dry-run";
  EXPECT_NE(shipped.find("\nLEARNER=policy-learner "), std::string::npos);
}

}  // namespace
}  // namespace dancerl
