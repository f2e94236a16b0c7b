// `dancerl monitor --once` against a real run: a learner and an actor as separate
// processes over real DDS (a tiny model pre-trained for 2 steps, 4 DDIM steps), and the
// monitor's snapshot must see both with figures that agree with what the run does.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <thread>

#include "idl/wire/wire.hpp"
#include "tests/support/run_command.hpp"

extern char** environ;

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::run_dancerl;

constexpr int kSteps = 4;

// Starts dancerl ARGS with stderr (the roles' progress lines) into `log`.
pid_t spawn(std::vector<std::string> args, const std::string& log) {
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (posix_spawn(&pid, args[0].c_str(), &actions, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

// Stops a process this test started (SIGTERM, then SIGKILL after 10 s); true if it exited 0.
bool stop(pid_t pid) {
  if (pid <= 0) return false;
  kill(pid, SIGTERM);
  int status = 0;
  for (int i = 0; i < 100; ++i) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) && WEXITSTATUS(status) == 0;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return false;
}

// Stops the process when the test leaves early (a failed ASSERT), so none is left running.
struct Stopper {
  pid_t& pid;
  ~Stopper() {
    if (pid > 0) stop(pid);
  }
};

const json* find_by(const json& list, const std::string& key, const std::string& value) {
  for (const json& e : list)
    if (e[key] == value) return &e;
  return nullptr;
}

// The snapshot's participants hold the learner and the actor of `run`, by host:pid.
void expect_participants(const json& snap, pid_t learner, pid_t actor, const std::string& run) {
  const std::string host = wire::host_name();
  const json* l = find_by(snap["participants"], "id", host + ":" + std::to_string(learner));
  const json* a = find_by(snap["participants"], "id", host + ":" + std::to_string(actor));
  ASSERT_NE(l, nullptr) << snap.dump(1);
  ASSERT_NE(a, nullptr) << snap.dump(1);
  EXPECT_EQ((*l)["role"], "learner");
  EXPECT_EQ((*a)["role"], "actor");
  EXPECT_EQ((*l)["run_id"], run);
  EXPECT_EQ((*a)["run_id"], run);
}

TEST(MonitorRun, SeesALearnerAndAnActorWithSaneFigures) {
  const fs::path dir = fs::temp_directory_path() / ("dancerl_monitor_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_EQ(
      run_dancerl("corpus make --out " + (dir / "corpus").string() + " --tracks 5 --dancers 1")
          .exit_code,
      0);
  const auto base = run_dancerl(
      "pretrain --corpus " + (dir / "corpus").string() + " --out " + (dir / "tiny.ckpt").string() +
      " --preset tiny --steps 2 --warmup 1 --validation-windows 0 --threads 1");
  ASSERT_EQ(base.exit_code, 0) << base.output;

  const std::string domain = std::to_string(210 + getpid() % 3);
  const std::string exe = testing::dancerl_exe();
  // clang-format off
  const pid_t learner = spawn({exe, "learner", "--base", (dir / "tiny.ckpt").string(), "--run", "mon",
                               "--corpus", (dir / "corpus").string(), "--state", (dir / "l.state").string(),
                               "--samples-per-iter", "4", "--samples-per-track", "2",
                               "--ddim-steps", std::to_string(kSteps), "--threads", "1", "--domain", domain},
                              (dir / "learner.log").string());
  // clang-format on
  const pid_t actor =
      spawn({exe, "actor", "--domain", domain, "--run", "mon"}, (dir / "actor.log").string());
  pid_t learner_left = learner, actor_left = actor;
  const Stopper stop_learner{learner_left}, stop_actor{actor_left};
  ASSERT_GT(learner, 0);
  ASSERT_GT(actor, 0);

  // Snapshots until the actor has published a few samples (it first needs the catalog and
  // the weights) and the learner's status shows the version its first iteration made, at
  // most ~70 s. The iteration message and the learner's status heartbeat are separate
  // topics up to a second apart: on a loaded machine the iteration can be seen while the
  // status still shows version 0.
  json snap;
  const auto t0 = std::chrono::steady_clock::now();
  for (int attempt = 0; attempt < 12; ++attempt) {
    const auto r = run_dancerl("monitor --once --json --listen 4 --domain " + domain, false);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    snap = json::parse(r.output);
    const json* a = snap["actors"].empty() ? nullptr : &snap["actors"][0];
    if (a != nullptr && (*a)["published"].get<int64_t>() >= 3 && !(*a)["samples_per_s"].is_null() &&
        !snap["learners"].empty() && !snap["learners"][0]["last_iteration_version"].is_null() &&
        snap["learners"][0]["version"].get<int64_t>() >= 1)
      break;
  }
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const bool learner_ok = stop(learner);
  const bool actor_ok = stop(actor);
  learner_left = actor_left = -1;
  EXPECT_TRUE(learner_ok) << "the learner did not stop cleanly on SIGTERM";
  EXPECT_TRUE(actor_ok) << "the actor did not stop cleanly on SIGTERM";
  // The actor's last line: "dancerl actor: N published, ...".
  std::ifstream actor_log(dir / "actor.log");
  const std::string actor_output((std::istreambuf_iterator<char>(actor_log)),
                                 std::istreambuf_iterator<char>());
  const size_t at = actor_output.rfind("dancerl actor: ");
  const long final_published =
      at == std::string::npos ? -1 : std::atol(actor_output.c_str() + at + 15);
  fs::remove_all(dir);
  std::printf("monitor snapshot after %.1f s:\n%s\n", waited_s, snap.dump(1).c_str());

  // Participants: this learner and this actor (and the monitor itself), by host:pid.
  expect_participants(snap, learner, actor, "mon");
  const json* a =
      find_by(snap["participants"], "id", wire::host_name() + ":" + std::to_string(actor));
  ASSERT_NE(a, nullptr);
  EXPECT_LT((*a)["heartbeat_age_s"].get<double>(), 2.0);
  EXPECT_EQ(snap["stale"], 0);
  EXPECT_NE(find_by(snap["participants"], "role", "monitor"), nullptr);

  // The actor: published samples at a plausible rate, with the learner's version or the one before.
  ASSERT_EQ(snap["actors"].size(), 1u);
  const json& actor_view = snap["actors"][0];
  ASSERT_FALSE(actor_view["samples_per_s"].is_null()) << snap.dump(1);
  const double rate = actor_view["samples_per_s"].get<double>();
  EXPECT_GT(rate, 0.05);
  EXPECT_LT(rate, 200.0);
  ASSERT_FALSE(actor_view["average_samples_per_s"].is_null()) << snap.dump(1);
  EXPECT_GT(actor_view["average_samples_per_s"].get<double>(), 0.01);
  EXPECT_LT(actor_view["average_samples_per_s"].get<double>(), 200.0);
  EXPECT_GE(actor_view["published"].get<int64_t>(), 3);
  EXPECT_LE(actor_view["published"].get<int64_t>(), final_published) << actor_output;
  EXPECT_GE(actor_view["weights_version"].get<int64_t>(), 0);
  EXPECT_EQ(actor_view["failed_writes"], 0);
  EXPECT_EQ(actor_view["refused_weights"], 0);
  EXPECT_GE(actor_view["rejected"].get<int64_t>(), 0);

  // The learner: collecting its version, 4 samples an iteration, at least one iteration done
  // with finite rewards; its collected count never exceeds what it needs.
  ASSERT_EQ(snap["learners"].size(), 1u);
  const json& lv = snap["learners"][0];
  EXPECT_EQ(lv["needed"], 4);
  EXPECT_GE(lv["collected"].get<int64_t>(), 0);
  EXPECT_LE(lv["collected"].get<int64_t>(), 4);
  EXPECT_GE(lv["version"].get<int64_t>(), 1);
  // The two heartbeats are up to a second apart: the actor may already hold the next version.
  EXPECT_LE(actor_view["weights_version"].get<int64_t>(), lv["version"].get<int64_t>() + 1);
  ASSERT_FALSE(lv["last_iteration_version"].is_null());
  EXPECT_EQ(lv["last_iteration_samples"], 4);
  ASSERT_FALSE(lv["mean_r_imit"].is_null());
  EXPECT_GE(lv["mean_r_imit"].get<double>(), 0.0);
  EXPECT_LE(lv["mean_r_imit"].get<double>(), 1.0);

  // Topics: heartbeats of three processes about once a second each; trajectories carry
  // their whole chain, so each is at least (K+1) x 150 frames x 151 floats.
  const json* status = find_by(snap["topics"], "topic", "dancerl/status");
  const json* trajectories = find_by(snap["topics"], "topic", "dancerl/trajectories");
  ASSERT_NE(status, nullptr);
  ASSERT_NE(trajectories, nullptr);
  EXPECT_GT((*status)["messages_per_s"].get<double>(), 1.0);
  EXPECT_LT((*status)["messages_per_s"].get<double>(), 10.0);
  if ((*trajectories)["messages"].get<int64_t>() > 0) {
    const double per_message =
        (*trajectories)["bytes"].get<double>() / (*trajectories)["messages"].get<double>();
    EXPECT_GT(per_message, (kSteps + 1) * 150.0 * 151 * 4);
  }
  EXPECT_EQ(snap["invalid"]["seen"], 0);
}

// The policy job's topics: a policy learner and an actor (`actor --job policy`, tiny
// networks); the monitor counts the motions, the weights and the rollouts, finds none
// invalid and sees both processes of the run.
TEST(MonitorRun, SeesThePolicyJobsTopics) {
  const fs::path dir =
      fs::temp_directory_path() / ("dancerl_monitor_policy_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_EQ(
      run_dancerl("corpus make --out " + (dir / "corpus").string() + " --tracks 5 --dancers 1")
          .exit_code,
      0);
  const std::string domain = std::to_string(213 + getpid() % 3);
  const std::string exe = testing::dancerl_exe();
  // clang-format off
  const pid_t learner = spawn({exe, "policy-learner", "--run", "pmon", "--corpus", (dir / "corpus").string(),
                               "--state", (dir / "p.state").string(), "--tiny", "--rollouts", "2",
                               "--steps", "128", "--episode-steps", "64", "--domain", domain},
                              (dir / "learner.log").string());
  // clang-format on
  const pid_t actor = spawn({exe, "actor", "--job", "policy", "--domain", domain, "--run", "pmon"},
                            (dir / "actor.log").string());
  pid_t learner_left = learner, actor_left = actor;
  const Stopper stop_learner{learner_left}, stop_actor{actor_left};
  ASSERT_GT(learner, 0);
  ASSERT_GT(actor, 0);
  auto messages = [](const json& snap, const std::string& topic) -> int64_t {
    const json* t = find_by(snap["topics"], "topic", topic);
    return t == nullptr ? -1 : (*t)["total_messages"].get<int64_t>();
  };
  json snap;
  for (int attempt = 0; attempt < 12; ++attempt) {
    const auto r = run_dancerl("monitor --once --json --listen 4 --domain " + domain, false);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    snap = json::parse(r.output);
    if (messages(snap, "dancerl/rollouts") >= 2 && messages(snap, "dancerl/policy_weights") >= 1)
      break;
  }
  learner_left = actor_left = -1;
  EXPECT_TRUE(stop(learner)) << "the policy learner did not stop cleanly on SIGTERM";
  EXPECT_TRUE(stop(actor)) << "the actor did not stop cleanly on SIGTERM";
  fs::remove_all(dir);
  // The motions are on the topic from the start (transient-local): the monitor sees them.
  EXPECT_GE(messages(snap, "dancerl/motions"), 1) << snap.dump(1);
  EXPECT_GE(messages(snap, "dancerl/policy_weights"), 1) << snap.dump(1);
  EXPECT_GE(messages(snap, "dancerl/rollouts"), 2) << snap.dump(1);
  for (const char* topic : {"dancerl/motions", "dancerl/policy_weights", "dancerl/rollouts",
                            "dancerl/policy_progress"}) {
    const json* t = find_by(snap["topics"], "topic", topic);
    ASSERT_NE(t, nullptr) << topic;
    EXPECT_EQ((*t)["invalid"], 0) << topic;
  }
  expect_participants(snap, learner, actor, "pmon");
}

}  // namespace
}  // namespace dancerl
