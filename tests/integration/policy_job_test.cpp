// The imitation policy's training as separate processes over real DDS: a policy learner and
// 2 actors (`dancerl actor --job policy`), tiny networks, 3 PPO iterations. The rollouts'
// seeds come from the tasks, so the run must end with exactly the policy the serial trainer
// (`dancerl policy train`) makes from the same settings: a rollout lost, used twice or
// collected with other weights would change it; an evaluator archives the PPO curves. The
// second test kills one actor with SIGKILL in the middle of the run and expects the same
// policy again.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "tests/support/run_command.hpp"
#include "tests/support/text_file.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using testing::read_text;
using testing::run_dancerl;
using testing::run_shell;

const std::string kSettings = " --iterations 3 --rollouts 6 --steps 256 --episode-steps 100 --tiny --seed 5";

class PolicyJob : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("dancerl_policy_job_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    corpus_ = (dir_ / "corpus").string();
    const auto corpus = run_dancerl("corpus make --out " + corpus_ + " --tracks 10 --dancers 2");
    ASSERT_EQ(corpus.exit_code, 0) << corpus.output;
    const auto serial = run_dancerl("policy train --corpus " + corpus_ + " --out " + (dir_ / "serial").string() +
                                    kSettings + " --eval-every 0");
    ASSERT_EQ(serial.exit_code, 0) << serial.output;
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }

  static fs::path dir_;
  static std::string corpus_;
};
fs::path PolicyJob::dir_;
std::string PolicyJob::corpus_;

// Starts `dancerl ARGS` in the background with its output in `log`; returns its pid.
int start(const std::string& args, const fs::path& log) {
  const auto r = run_shell("'" + testing::dancerl_exe() + "' " + args + " > '" + log.string() +
                           "' 2>&1 & echo $!");
  return std::stoi(r.output);
}

bool wait_for(const fs::path& log, const std::string& text, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (read_text(log).find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return false;
}

void run_job(const fs::path& dir, const std::string& corpus, int domain, bool kill_one) {
  fs::create_directories(dir);
  const std::string d = " --domain " + std::to_string(domain);
  const int a1 = start("actor --job policy --exit-idle 20" + d, dir / "a1.log");
  const int a2 = start("actor --job policy --exit-idle 20" + d, dir / "a2.log");
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  std::thread killer;
  if (kill_one)
    killer = std::thread([&] {
      // Mid-run: once the first iteration is done and the second is being collected.
      if (wait_for(dir / "learner.log", "iteration 0:", 90)) kill(a1, SIGKILL);
    });
  const auto learner = run_shell("'" + testing::dancerl_exe() + "' policy-learner --run job --corpus " + corpus +
                                 kSettings + d + " 2>&1 | tee learner.log");
  fs::current_path(cwd);
  if (killer.joinable()) killer.join();
  kill(a1, SIGTERM);
  kill(a2, SIGTERM);
  ASSERT_EQ(learner.exit_code, 0) << learner.output;
  EXPECT_NE(learner.output.find("iteration 3, 3 made, 18 rollouts accepted"), std::string::npos) << learner.output;
  // A killed actor never prints its closing summary; one stopped by SIGTERM does.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  EXPECT_EQ(read_text(dir / "a1.log").find("published,") == std::string::npos, kill_one) << read_text(dir / "a1.log");
}

TEST_F(PolicyJob, TwoActorsOverDdsMakeTheSerialTrainersPolicy) {
  const fs::path run = dir_ / "dds";
  const int domain = 120 + (getpid() + 20) % 80;
  // An evaluator archives the run's PPO curves from dancerl/iterations.
  fs::create_directories(run);
  const std::string db = (run / "metrics.db").string();
  const int evaluator = start("evaluator --run job --eval-every 0 --db " + db + " --domain " + std::to_string(domain),
                              run / "evaluator.log");
  run_job(run, corpus_, domain, false);
  EXPECT_EQ(read_text(run / "runs/job/policy.model"), read_text(dir_ / "serial/policy.model"));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  kill(evaluator, SIGINT);
  for (int i = 0; i < 100 && kill(evaluator, 0) == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto curve = run_dancerl("query --db " + db + " curve iter.mean_r_goal --csv");
  ASSERT_EQ(curve.exit_code, 0) << curve.output << read_text(run / "evaluator.log");
  for (const char* row : {"job,0,", "job,1,", "job,2,"})
    EXPECT_NE(curve.output.find(row), std::string::npos) << row << " in\n" << curve.output;
}

TEST_F(PolicyJob, ActorKilledMidRunLosesNothingAndCountsNothingTwice) {
  const fs::path run = dir_ / "killed";
  run_job(run, corpus_, 120 + (getpid() + 50) % 80, true);
  EXPECT_EQ(read_text(run / "runs/job/policy.model"), read_text(dir_ / "serial/policy.model"));
}

}  // namespace
}  // namespace dancerl
