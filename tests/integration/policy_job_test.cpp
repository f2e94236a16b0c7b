// The imitation policy's training as separate processes over real DDS: a policy learner and
// 2 actors (`dancerl actor --job policy`), tiny networks, 3 PPO iterations. The rollouts'
// seeds come from the tasks, so the run must end with exactly the policy the serial trainer
// (`dancerl policy train`) makes from the same settings: a rollout lost, used twice or
// collected with other weights would change it. An evaluator beside them archives the PPO
// curves, every rollout the learner accepted exactly once (from its iteration records) and
// the held-out tracking evaluations of versions 0, 2 and 3. The second test kills one actor
// with SIGKILL in the middle of the run and expects the same policy and archive again. In
// both, the actors announce their tasks, so the learner drops hardly any rollout as a
// duplicate.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <thread>

#include "storage/metrics_store/store.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/text_file.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using testing::read_text;
using testing::run_dancerl;
using testing::run_shell;

const std::string kSettings =
    " --iterations 3 --rollouts 6 --steps 256 --episode-steps 100 --tiny --seed 5";

class PolicyJob : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("dancerl_policy_job_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    corpus_ = (dir_ / "corpus").string();
    const auto corpus = run_dancerl("corpus make --out " + corpus_ + " --tracks 10 --dancers 2");
    ASSERT_EQ(corpus.exit_code, 0) << corpus.output;
    const auto serial = run_dancerl("policy train --corpus " + corpus_ + " --out " +
                                    (dir_ / "serial").string() + kSettings + " --eval-every 0");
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

struct JobPids {
  int a1 = -1, a2 = -1;
  int64_t dropped = -1;  // rollouts the learner dropped in all (its closing line)
};

// N of the learner's closing line "..., 18 rollouts accepted, N dropped"; -1 without it.
int64_t dropped_in(const std::string& learner_output) {
  const std::string tag = "18 rollouts accepted, ";
  const size_t at = learner_output.find(tag);
  return at == std::string::npos ? -1 : std::atoll(learner_output.c_str() + at + tag.size());
}

// The learner, 2 actors and an evaluator (exits by itself after the last version's
// evaluation; the learner holds versions 0 and 3 until it has them); with `kill_one`, actor 1
// is killed once iteration 0 is done.
JobPids run_job(const fs::path& dir, const std::string& corpus, int domain, bool kill_one) {
  fs::create_directories(dir);
  const std::string d = " --domain " + std::to_string(domain);
  const int evaluator = start(
      "evaluator --run job --eval-every 2 --exit-after-version 3 --windows-per-track 1 --corpus " +
          corpus + " --db " + (dir / "metrics.db").string() + d,
      dir / "evaluator.log");
  JobPids pids;
  pids.a1 = start("actor --job policy --exit-idle 20" + d, dir / "a1.log");
  pids.a2 = start("actor --job policy --exit-idle 20" + d, dir / "a2.log");
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  std::thread killer;
  if (kill_one)
    killer = std::thread([&] {
      // Mid-run: once the first iteration is done and the second is being collected.
      if (wait_for(dir / "learner.log", "iteration 0:", 90)) kill(pids.a1, SIGKILL);
    });
  const auto learner =
      run_shell("'" + testing::dancerl_exe() + "' policy-learner --run job --corpus " + corpus +
                kSettings + d + " --wait-for-evaluator 60 2>&1 | tee learner.log");
  fs::current_path(cwd);
  if (killer.joinable()) killer.join();
  kill(pids.a1, SIGTERM);
  kill(pids.a2, SIGTERM);
  EXPECT_EQ(learner.exit_code, 0) << learner.output;
  EXPECT_NE(learner.output.find("iteration 3, 3 made, 18 rollouts accepted"), std::string::npos)
      << learner.output;
  pids.dropped = dropped_in(learner.output);
  // The evaluator exits once version 3 is evaluated; it is stopped if it does not.
  bool exited = false;
  for (int i = 0; i < 600 && !exited; ++i) {
    exited = kill(evaluator, 0) != 0 ||
             read_text(dir / "evaluator.log").find("archived") != std::string::npos;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (!exited) kill(evaluator, SIGINT);
  EXPECT_TRUE(exited) << read_text(dir / "evaluator.log");
  for (int i = 0; i < 100 && kill(evaluator, 0) == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  // A killed actor never prints its closing summary; one stopped by SIGTERM does.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  EXPECT_EQ(read_text(dir / "a1.log").find("published,") == std::string::npos, kill_one)
      << read_text(dir / "a1.log");
  return pids;
}

// The archive holds the 18 rollouts the learner accepted (6 tasks of versions 0..2), each
// once, with the task's actor among the two, their falls summing to the iteration's; and the
// held-out evaluations of versions 0, 2 (--eval-every 2) and 3 (the last).
void expect_archive(const fs::path& dir, const JobPids& pids) {
  auto store =
      metrics_store::MetricsStore::open((dir / "metrics.db").string(), {.read_only = true});
  ASSERT_TRUE(store.has_value()) << store.error().message;
  const auto samples = store->samples("job");
  ASSERT_TRUE(samples.has_value()) << samples.error().message;
  EXPECT_EQ(samples->size(), 18u) << read_text(dir / "evaluator.log");
  std::set<std::pair<int64_t, int64_t>> keys;
  std::map<int64_t, double> falls;  // version -> sum over its rollouts
  const std::string s1 = ":" + std::to_string(pids.a1), s2 = ":" + std::to_string(pids.a2);
  for (const auto& s : *samples) {
    keys.insert({s.version, s.task_id});
    EXPECT_TRUE(s.accepted);
    EXPECT_TRUE(s.actor_id.ends_with(s1) || s.actor_id.ends_with(s2)) << s.actor_id;
    std::map<std::string, double> m(s.metrics.begin(), s.metrics.end());
    EXPECT_EQ(m["steps"], 256) << s.version << "/" << s.task_id;
    EXPECT_GE(m["episodes"], 3);  // 256 steps, episodes cut after 100
    EXPECT_EQ(s.failed, m["falls"] > 0);
    EXPECT_GT(s.r_imit, 0);
    EXPECT_DOUBLE_EQ(s.r_imit, m["mean_r_goal"]);
    falls[s.version] += m["falls"];
  }
  EXPECT_EQ(keys.size(), 18u);
  for (int64_t v = 0; v < 3; ++v)
    for (int64_t k = 0; k < 6; ++k) EXPECT_TRUE(keys.count({v, k})) << "v" << v << " task " << k;
  const auto iterations = store->iterations("job");
  ASSERT_TRUE(iterations.has_value()) << iterations.error().message;
  ASSERT_EQ(iterations->size(), 3u);
  for (const auto& it : *iterations) {
    EXPECT_EQ(it.samples, 6);
    std::map<std::string, double> m(it.metrics.begin(), it.metrics.end());
    EXPECT_EQ(m["falls"], falls[it.version]) << "v" << it.version;
  }
  const auto evals = store->evaluations("job");
  ASSERT_TRUE(evals.has_value()) << evals.error().message;
  std::vector<int64_t> versions;
  for (const auto& e : *evals) {
    versions.push_back(e.version);
    std::map<std::string, double> m(e.metrics.begin(), e.metrics.end());
    EXPECT_GT(m["mean_r_imit"], 0.1) << "v" << e.version;
    EXPECT_LE(m["mean_r_imit"], 1.0);
    EXPECT_GE(m["falls"], 0);
    EXPECT_LE(m["falls"], e.samples);
    EXPECT_GT(m["mean_body_error_cm"], 0);
  }
  EXPECT_EQ(versions, (std::vector<int64_t>{0, 2, 3})) << read_text(dir / "evaluator.log");
}

TEST_F(PolicyJob, TwoActorsOverDdsMakeTheSerialTrainersPolicy) {
  const fs::path run = dir_ / "dds";
  const JobPids pids = run_job(run, corpus_, 120 + (getpid() + 20) % 80, false);
  // The actors announce their tasks (actor/peers.hpp) and start on stripes of their own, so
  // they hardly ever collect a rollout twice (0 in every run seen; 17 of 35 collected were
  // duplicates before). A few stay possible by design: an actor takes over the task of one
  // that looks much slower (task_choice.hpp), which a loaded machine can make it look.
  EXPECT_GE(pids.dropped, 0) << read_text(run / "learner.log");
  EXPECT_LE(pids.dropped, 2) << read_text(run / "learner.log");
  EXPECT_EQ(read_text(run / "runs/job/policy.model"), read_text(dir_ / "serial/policy.model"));
  expect_archive(run, pids);
  const auto curve =
      run_dancerl("query --db " + (run / "metrics.db").string() + " curve iter.mean_r_goal --csv");
  ASSERT_EQ(curve.exit_code, 0) << curve.output;
  for (const char* row : {"job,0,", "job,1,", "job,2,"})
    EXPECT_NE(curve.output.find(row), std::string::npos) << row << " in\n" << curve.output;
}

TEST_F(PolicyJob, ActorKilledMidRunLosesNothingAndCountsNothingTwice) {
  const fs::path run = dir_ / "killed";
  const JobPids pids = run_job(run, corpus_, 120 + (getpid() + 50) % 80, true);
  // The survivor takes the dead actor's task once its claim is presumed dead (twice the
  // dead one's time per task), not before: nothing is collected twice (but as above).
  EXPECT_GE(pids.dropped, 0) << read_text(run / "learner.log");
  EXPECT_LE(pids.dropped, 2) << read_text(run / "learner.log");
  EXPECT_EQ(read_text(run / "runs/job/policy.model"), read_text(dir_ / "serial/policy.model"));
  expect_archive(run, pids);
}

// A record nobody took is not lost with the learner: a run of 2 iterations with no evaluator
// on the domain, then `--resume` at its end with one. The resumed learner republishes the
// record of the iteration its state was made by (version 1, with its 2 rollouts); version 0's,
// sent while nobody listened, is gone, as a record the evaluator missed while the learner
// lived would be redelivered by DDS but not once the learner has exited.
TEST_F(PolicyJob, ResumedLearnerRepublishesTheRecordOfItsState) {
  const fs::path dir = dir_ / "republish";
  fs::create_directories(dir);
  const std::string d = " --domain " + std::to_string(120 + (getpid() + 35) % 80);
  const std::string learner = "'" + testing::dancerl_exe() + "' policy-learner --run rep --corpus " +
                              corpus_ + " --rollouts 2 --steps 256 --episode-steps 100 --tiny " +
                              "--seed 5 --iterations 2" + d;
  const int actor = start("actor --job policy --exit-idle 20" + d, dir / "actor.log");
  const auto first = run_shell("cd '" + dir.string() + "' && " + learner + " 2>&1");
  kill(actor, SIGTERM);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  ASSERT_TRUE(fs::exists(dir / "runs/rep/policy.state.last_iteration"));

  const int evaluator =
      start("evaluator --run rep --eval-every 0 --exit-after-version 2 --windows-per-track 1 "
            "--corpus " + corpus_ + " --db " + (dir / "metrics.db").string() + d,
            dir / "evaluator.log");
  const auto second = run_shell("cd '" + dir.string() + "' && " + learner +
                                " --resume --wait-for-evaluator 60 2>&1");
  EXPECT_EQ(second.exit_code, 0) << second.output;
  for (int i = 0; i < 600 && kill(evaluator, 0) == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  if (kill(evaluator, 0) == 0) kill(evaluator, SIGINT);

  auto store =
      metrics_store::MetricsStore::open((dir / "metrics.db").string(), {.read_only = true});
  ASSERT_TRUE(store.has_value()) << store.error().message << read_text(dir / "evaluator.log");
  const auto iterations = store->iterations("rep");
  ASSERT_TRUE(iterations.has_value()) << iterations.error().message;
  ASSERT_EQ(iterations->size(), 1u) << read_text(dir / "evaluator.log");
  EXPECT_EQ(iterations->front().version, 1);
  EXPECT_EQ(iterations->front().samples, 2);
  const auto samples = store->samples("rep");
  ASSERT_TRUE(samples.has_value()) << samples.error().message;
  ASSERT_EQ(samples->size(), 2u);
  for (const auto& s : *samples) EXPECT_EQ(s.version, 1);
}

}  // namespace
}  // namespace dancerl
