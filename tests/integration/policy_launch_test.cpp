// `dancerl launch local --job policy` as users run it: evaluator, policy learner and 2 actors
// over real DDS with tiny networks, 4 PPO iterations of 4 rollouts. The launch prints one line
// per iteration, ends with the held-out table and checks the archive against the learner's
// records: every iteration, each accepted rollout once, the evaluations of versions 0, 2 and
// 4. Other runs: one resumed to twice its length; one whose evaluator is killed (SIGKILL) once
// version 0 is evaluated (evaluations of versions 0 and 4 only), which launch says, starts
// again, and whose archive is complete all the same; one with an actor killed, which launch
// reports as a dead role and fails.

#include <signal.h>
#include <unistd.h>

#include "tests/integration/tiny_run.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testing::archive_rows;
using testing::Background;
using testing::read_text;
using testing::wait_until;

class PolicyLaunch : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("dancerl_policy_launch_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const auto corpus = testing::run_dancerl("corpus make --out " + (dir_ / "corpus").string() +
                                             " --tracks 10 --dancers 2");
    ASSERT_EQ(corpus.exit_code, 0) << corpus.output;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static int domain(int offset) { return 120 + (getpid() + offset) % 80; }
  static std::string launch_args(const std::string& run, int domain_offset, int eval_every = 2) {
    return "launch local --job policy --actors 2 --iterations 4 --rollouts 4 --steps 256 "
           "--episode-steps 100 --tiny --eval-windows 1 --eval-every " +
           std::to_string(eval_every) + " --run " + run + " --corpus " +
           (dir_ / "corpus").string() + " --db " + db(run) + " --domain " +
           std::to_string(domain(domain_offset));
  }
  static std::string db(const std::string& run) {
    return (dir_ / "runs" / run / "metrics.db").string();
  }

  static fs::path dir_;
};
fs::path PolicyLaunch::dir_;

TEST_F(PolicyLaunch, RunsThePolicyJobAndChecksItsArchive) {
  Background launch(dir_, launch_args("plain", 5), dir_ / "plain.out");
  const int code = launch.wait();
  const std::string out = launch.output();
  ASSERT_EQ(code, 0) << out << read_text(dir_ / "runs/plain/learner.log");
  for (const char* line : {"iteration 1/4: 4 rollouts", "iteration 4/4: 4 rollouts",
                           "version 0 vs version 4", "mean_r_imit", "run plain: done"})
    EXPECT_NE(out.find(line), std::string::npos) << line << " in\n" << out;
  const testing::ArchiveRows a = archive_rows(db("plain"), "plain");
  testing::expect_complete(a, 4, 4);
  EXPECT_EQ(a.evaluated, (std::set<int64_t>{0, 2, 4}));
  EXPECT_TRUE(fs::exists(dir_ / "runs/plain/policy.state"));
}

// A run of 2 iterations, then `--resume` to 4 in all: the second launch goes on from the saved
// state and the archive holds the 4 iterations' rollouts once each, with the evaluations
// of versions 0, 2 and 4.
TEST_F(PolicyLaunch, ResumedRunGoesOnAndItsArchiveIsWhole) {
  std::string args = launch_args("resumed", 50);
  args.replace(args.find("--iterations 4"), 14, "--iterations 2");
  Background first(dir_, args, dir_ / "resumed1.out");
  ASSERT_EQ(first.wait(), 0) << first.output();
  EXPECT_NE(first.output().find("run resumed: done"), std::string::npos) << first.output();
  Background second(dir_, launch_args("resumed", 50) + " --resume", dir_ / "resumed2.out");
  const int code = second.wait();
  const std::string out = second.output();
  ASSERT_EQ(code, 0) << out << read_text(dir_ / "runs/resumed/learner.log");
  EXPECT_NE(out.find("from iteration 2"), std::string::npos) << out;
  EXPECT_NE(out.find("iteration 3/4: 4 rollouts"), std::string::npos) << out;
  EXPECT_EQ(out.find("iteration 1/4"), std::string::npos) << out;
  const testing::ArchiveRows a = archive_rows(db("resumed"), "resumed");
  testing::expect_complete(a, 4, 4);
  EXPECT_EQ(a.evaluated, (std::set<int64_t>{0, 2, 4}));
}

TEST_F(PolicyLaunch, EvaluatorKilledIsRestartedAndFillsIn) {
  // Only versions 0 and 4 are evaluated: a version due while the evaluator is down is gone.
  Background launch(dir_, launch_args("kill", 35, 100), dir_ / "kill.out");
  ASSERT_TRUE(
      wait_until([&] { return archive_rows(db("kill"), "kill").evaluated.count(0) > 0; }, 120s))
      << launch.output();
  const pid_t evaluator = testing::find_process("evaluator", db("kill"));
  ASSERT_GT(evaluator, 0);
  ASSERT_EQ(kill(evaluator, SIGKILL), 0);
  const int code = launch.wait();
  const std::string out = launch.output();
  ASSERT_EQ(code, 0) << out << read_text(dir_ / "runs/kill/evaluator.log");
  EXPECT_NE(out.find("the evaluator killed by"), std::string::npos) << out;
  EXPECT_NE(out.find("starting the evaluator again"), std::string::npos) << out;
  const testing::ArchiveRows a = archive_rows(db("kill"), "kill");
  testing::expect_complete(a, 4, 4);
  EXPECT_EQ(a.evaluated, (std::set<int64_t>{0, 4})) << out;
}

TEST_F(PolicyLaunch, DeadActorIsReportedAndTheRunFails) {
  Background launch(dir_, launch_args("dead", 65), dir_ / "dead.out");
  ASSERT_TRUE(
      wait_until([&] { return launch.output().find("iteration 1/4") != std::string::npos; }, 120s))
      << launch.output();
  // This run's actor: its domain and run id, as launch passes them (NUL-separated).
  const std::string marker = "--domain" + std::string(1, '\0') + std::to_string(domain(65)) +
                             std::string(1, '\0') + "--run" + std::string(1, '\0') + "dead";
  const pid_t actor = testing::find_process("actor", marker);
  ASSERT_GT(actor, 0);
  ASSERT_EQ(kill(actor, SIGKILL), 0);
  const int code = launch.wait();
  const std::string out = launch.output();
  EXPECT_EQ(code, 1) << out;
  EXPECT_NE(out.find("killed by"), std::string::npos) << out;
  EXPECT_NE(out.find("run dead: FAILED"), std::string::npos) << out;
}

}  // namespace
}  // namespace dancerl
