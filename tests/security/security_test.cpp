// DDS-Security between real processes. deploy/security/make-certs.sh makes the material of
// this run and, with another CA, a rogue's. A certified `dancerl learner --secure` and
// `dancerl actor --secure` complete an iteration, while two rogue participants written
// here with the bus API — one without DDS-Security, one with a well-formed identity of the
// other CA — read no weights and get no trajectory to the learner. A certified participant
// of this test process does both, so the rogues' silence is not the test's own deafness.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "idl/bus/bus.hpp"
#include "idl/rlPubSubTypes.h"
#include "idl/wire/wire.hpp"
#include "tests/support/run_command.hpp"

extern char** environ;

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using testing::run_dancerl;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// `dancerl ARGS` in the background, stdout and stderr to a log file; ended (by its pid
// only) when the handle goes.
class Background {
 public:
  Background(const std::vector<std::string>& args, std::string log) : log_(std::move(log)) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
    std::vector<std::string> all = {testing::dancerl_exe()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~Background() { stop(); }
  Background(const Background&) = delete;
  Background& operator=(const Background&) = delete;

  bool started() const { return pid_ > 0; }
  // The exit code, -1 when killed by a signal, -2 when still running after `timeout`.
  int wait(std::chrono::seconds timeout) {
    const auto t0 = Clock::now();
    while (pid_ > 0) {
      int status = 0;
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        break;
      }
      if (Clock::now() - t0 > timeout) return -2;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return code_;
  }
  void stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    if (wait(std::chrono::seconds(10)) == -2) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
  }
  std::string output() const { return read_text(log_); }

 private:
  pid_t pid_ = -1;
  int code_ = -1;
  std::string log_;
};

class Security : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (std::system("command -v openssl >/dev/null 2>&1") != 0) {
      skip_ = "openssl is not installed (deploy/security/make-certs.sh needs it)";
      return;
    }
    dir_ = fs::temp_directory_path() / ("dancerl_security_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const std::string script = std::string(DANCERL_SOURCE_DIR) + "/deploy/security/make-certs.sh";
    const auto t0 = Clock::now();
    for (const char* name : {"certs", "rogue"}) {
      // The rogue needs only an actor identity; this run's folder gets every role.
      const std::string roles = std::string(name) == "rogue" ? " --roles actor" : "";
      const std::string cmd = script + " --out " + (dir_ / name).string() + roles + " > " +
                              (dir_ / (std::string(name) + ".log")).string() + " 2>&1";
      ASSERT_EQ(std::system(cmd.c_str()), 0) << read_text(dir_ / (std::string(name) + ".log"));
    }
    std::printf("make-certs.sh: two folders (this run's CA and a rogue CA) in %.1f s\n",
                seconds_since(t0));
  }
  static void TearDownTestSuite() {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
  }
  // A tiny model and a small corpus, made once (as tests/integration/rl_loop_test.cpp).
  static void make_model() {
    if (fs::exists(dir_ / "tiny.ckpt")) return;
    const auto t0 = Clock::now();
    const auto corpus =
        run_dancerl("corpus make --out " + (dir_ / "corpus").string() + " --tracks 10 --dancers 2");
    ASSERT_EQ(corpus.exit_code, 0) << corpus.output;
    const auto base =
        run_dancerl("pretrain --corpus " + (dir_ / "corpus").string() + " --out " +
                    (dir_ / "tiny.ckpt").string() +
                    " --preset tiny --steps 20 --warmup 5 --validation-windows 0 --threads 1");
    ASSERT_EQ(base.exit_code, 0) << base.output;
    std::printf("corpus and tiny model in %.1f s\n", seconds_since(t0));
  }
  // The DDS domain of the test that runs DDS as `test` (0, 1, 2): 224..229, never the same for
  // two of these tests, which ctest -j runs side by side with their own CAs; the process id
  // picks one of two sets, for two test runs at once.
  static int domain(int test) { return 224 + 3 * static_cast<int>(getpid() % 2) + test; }
  static std::string certs() { return (dir_ / "certs").string(); }
  static std::string rogue() { return (dir_ / "rogue").string(); }

  static std::string skip_;
  static fs::path dir_;
};
std::string Security::skip_;
fs::path Security::dir_;

// The lines of a command's output but the notice of the shared-memory clean-up that any
// participant may print first (idl/bus/shm_cleanup.hpp).
std::string without_shm_notice(const std::string& s) {
  std::istringstream in(s);
  std::string out;
  for (std::string line; std::getline(in, line);)
    if (line.rfind("dancerl: removed ", 0) != 0) out += line + "\n";
  return out;
}

int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n + (!s.empty() && s.back() != '\n');
}

std::string section(const std::string& xml, const std::string& tag) {
  const size_t a = xml.find("<" + tag + ">"), b = xml.find("</" + tag + ">");
  return a == std::string::npos || b == std::string::npos ? "" : xml.substr(a, b - a);
}

TEST_F(Security, MakeCertsSignsEachRoleWithTheTopicsItNeeds) {
  const fs::path d = certs();
  for (const char* f :
       {"identity_ca.pem", "permissions_ca.pem", "governance.p7s", "ca/identity_ca.key"})
    EXPECT_TRUE(fs::is_regular_file(d / f)) << f;
  const std::string verify = "openssl verify -CAfile " + (d / "identity_ca.pem").string() + " ";
  EXPECT_EQ(std::system((verify + (d / "actor/cert.pem").string() + " >/dev/null 2>&1").c_str()),
            0);
  EXPECT_NE(
      std::system(
          (verify + (fs::path(rogue()) / "actor/cert.pem").string() + " >/dev/null 2>&1").c_str()),
      0)
      << "the rogue's certificate must not verify against this run's CA";
  const std::string smime =
      "openssl smime -verify -text -CAfile " + (d / "permissions_ca.pem").string() + " -in ";
  EXPECT_EQ(std::system((smime + (d / "governance.p7s").string() + " >/dev/null 2>&1").c_str()), 0);
  EXPECT_NE(
      std::system(
          (smime + (fs::path(rogue()) / "governance.p7s").string() + " >/dev/null 2>&1").c_str()),
      0);

  const std::string governance = read_text(d / "governance.xml");
  EXPECT_NE(governance.find("<allow_unauthenticated_participants>false<"), std::string::npos);
  EXPECT_NE(governance.find("<data_protection_kind>ENCRYPT<"), std::string::npos);
  // What each role may publish and subscribe to (docs/operations.md, "Security").
  const std::map<std::string, std::pair<std::string, std::string>> expected = {
      {"actor", {"trajectories status", "catalog weights progress status"}},
      {"learner", {"catalog weights progress iterations status", "trajectories status"}},
      {"evaluator", {"status", "catalog weights progress trajectories iterations status"}},
  };
  const std::vector<std::string> topics = {"catalog",      "weights",    "progress",
                                           "trajectories", "iterations", "status"};
  for (const auto& [role, grants] : expected) {
    const std::string xml = read_text(d / role / "permissions.xml");
    EXPECT_NE(xml.find("<subject_name>CN=dancerl " + role + ",O=dancerl</subject_name>"),
              std::string::npos)
        << role;
    for (const std::string& t : topics) {
      const std::string topic = "<topic>dancerl/" + t + "</topic>";
      const bool pub = (" " + grants.first + " ").find(" " + t + " ") != std::string::npos;
      const bool sub = (" " + grants.second + " ").find(" " + t + " ") != std::string::npos;
      EXPECT_EQ(section(xml, "publish").find(topic) != std::string::npos, pub)
          << role << " publish " << t;
      EXPECT_EQ(section(xml, "subscribe").find(topic) != std::string::npos, sub)
          << role << " subscribe " << t;
    }
  }
}

TEST_F(Security, BadMaterialIsOneClearErrorLine) {
  // A copy of the folder to spoil, one file at a time.
  const fs::path bad = dir_ / "bad";
  const std::string d = std::to_string(domain(0));
  struct Case {
    std::string what;
    std::function<void()> spoil;
    std::string expected;  // in the error line
  };
  const fs::path actor = bad / "actor";
  const std::vector<Case> cases = {
      {"no such folder", [&] { fs::remove_all(bad); }, "no such folder of DDS-Security material"},
      {"no identity", [&] { fs::remove_all(actor); }, "no identity 'actor' here"},
      {"missing key", [&] { fs::remove(actor / "key.pem"); }, "key.pem: missing"},
      {"garbage certificate", [&] { std::ofstream(actor / "cert.pem") << "not a certificate\n"; },
       "not a PEM certificate"},
      {"certificate of another CA",
       [&] {
         fs::copy_file(fs::path(rogue()) / "actor/cert.pem", actor / "cert.pem",
                       fs::copy_options::overwrite_existing);
         fs::copy_file(fs::path(rogue()) / "actor/key.pem", actor / "key.pem",
                       fs::copy_options::overwrite_existing);
       },
       "not signed by"},
      {"another role's key",
       [&] {
         fs::copy_file(bad / "learner/key.pem", actor / "key.pem",
                       fs::copy_options::overwrite_existing);
       },
       "is not the private key of"},
      {"permissions signed by another CA",
       [&] {
         fs::copy_file(fs::path(rogue()) / "actor/permissions.p7s", actor / "permissions.p7s",
                       fs::copy_options::overwrite_existing);
       },
       "its signature does not verify"},
      {"another role's permissions",
       [&] {
         fs::copy_file(bad / "learner/permissions.p7s", actor / "permissions.p7s",
                       fs::copy_options::overwrite_existing);
       },
       "grants nothing to 'CN=dancerl actor,O=dancerl'"},
      {"expired permissions",
       [&] {
         // The actor's grant re-signed by the right permissions CA, but ending in 2020.
         std::string xml = read_text(actor / "permissions.xml");
         const size_t a = xml.find("<not_after>") + 11, b = xml.find("</not_after>");
         xml.replace(a, b - a, "2020-01-01T00:00:00");
         std::ofstream(actor / "permissions.xml") << xml;
         const std::string sign = "openssl smime -sign -text -in " +
                                  (actor / "permissions.xml").string() + " -out " +
                                  (actor / "permissions.p7s").string() + " -signer " +
                                  (bad / "permissions_ca.pem").string() + " -inkey " +
                                  (bad / "ca/permissions_ca.key").string();
         ASSERT_EQ(std::system(sign.c_str()), 0);
       },
       "expired at 2020-01-01T00:00:00"},
  };
  for (const Case& c : cases) {
    fs::remove_all(bad);
    fs::copy(certs(), bad, fs::copy_options::recursive);
    c.spoil();
    auto r = run_dancerl("actor --domain " + d + " --secure " + bad.string());
    r.output = without_shm_notice(r.output);
    EXPECT_EQ(r.exit_code, 1) << c.what << ": " << r.output;
    EXPECT_EQ(count_lines(r.output), 1) << c.what << ": " << r.output;
    EXPECT_EQ(r.output.rfind("dancerl: error: ", 0), 0u) << c.what << ": " << r.output;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.what << ": " << r.output;
    std::printf("%-34s -> %s", c.what.c_str(), r.output.c_str());
  }
  // The launcher checks its own identity before it starts any role.
  fs::remove_all(bad);
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);  // launch local writes runs/RUN/ under the working directory
  const auto r = run_dancerl("launch local --secure " + bad.string() + " --base " + certs() +
                             " --corpus " + certs() + " --run bad-secure --domain " + d);
  fs::current_path(cwd);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("dancerl: error: " + bad.string() + ": no such folder"),
            std::string::npos)
      << r.output;
}

// The policy job under DDS-Security: `launch local --job policy --secure` gives every role its
// identity; the run ends with every accepted rollout archived (launch checks it).
TEST_F(Security, PolicyJobRunsSecured) {
  if (!fs::exists(dir_ / "corpus")) {
    const auto corpus =
        run_dancerl("corpus make --out " + (dir_ / "corpus").string() + " --tracks 10 --dancers 2");
    ASSERT_EQ(corpus.exit_code, 0) << corpus.output;
  }
  const fs::path cwd = fs::current_path();
  fs::current_path(dir_);
  const auto r =
      run_dancerl("launch local --job policy --secure " + certs() +
                  " --actors 2 --iterations 2 --rollouts 2 --steps 128 --episode-steps 64 --tiny "
                  "--eval-every 100 --eval-windows 1 --run psecure --corpus " +
                  (dir_ / "corpus").string() + " --domain " + std::to_string(domain(1)));
  fs::current_path(cwd);
  EXPECT_EQ(r.exit_code, 0) << r.output << read_text(dir_ / "runs/psecure/learner.log");
  EXPECT_NE(r.output.find("iteration 2/2: 2 rollouts"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("run psecure: done"), std::string::npos) << r.output;
}

// A trajectory that the learner, if it ever got it, would drop and log by reason with its
// actor id (learner.cpp): `task` past the tasks of the version is "unknown_task".
msg::Trajectory fake_trajectory(const std::string& run, const std::string& actor, uint32_t task) {
  msg::Trajectory t;
  t.run_id(run);
  t.version(0);
  t.actor_id(actor);
  t.task_id(task);
  t.track_id("none");
  t.steps(1);
  t.frames(1);
  t.channels(1);
  t.latents(std::vector<float>(2, 0.0f));
  t.log_probs(std::vector<double>(1, 0.0));
  return t;
}

TEST_F(Security, CertifiedRolesWorkWhileRoguesCanNeitherReadWeightsNorSendTrajectories) {
  make_model();
  if (HasFatalFailure()) return;
  const int dom = domain(2);
  const std::string run = "secure";
  using WeightsReader = bus::Reader<msg::WeightsPubSubType>;
  using TrajectoryWriter = bus::Writer<msg::TrajectoryPubSubType>;

  // This process's participants: certified ones (the actor's and the evaluator's identity)
  // and the rogues.
  auto certified = bus::Participant::create({.domain = dom,
                                             .name = "test certified actor",
                                             .security = {.dir = certs(), .identity = "actor"}});
  ASSERT_TRUE(certified.has_value()) << certified.error().message;
  auto observer = bus::Participant::create({.domain = dom,
                                            .name = "test certified evaluator",
                                            .security = {.dir = certs(), .identity = "evaluator"}});
  ASSERT_TRUE(observer.has_value()) << observer.error().message;
  auto unsecured = bus::Participant::create({.domain = dom, .name = "rogue without security"});
  ASSERT_TRUE(unsecured.has_value()) << unsecured.error().message;
  auto foreign = bus::Participant::create({.domain = dom,
                                           .name = "rogue of another CA",
                                           .security = {.dir = rogue(), .identity = "actor"}});
  ASSERT_TRUE(foreign.has_value()) << foreign.error().message;

  // Access control at home: a certified identity gets only what its permissions grant.
  auto forged_weights = bus::Writer<msg::WeightsPubSubType>::create(*certified, wire::kWeightsTopic,
                                                                    "weights_writer");
  EXPECT_FALSE(forged_weights.has_value()) << "the actor identity may not publish weights";
  if (!forged_weights) {
    EXPECT_NE(forged_weights.error().message.find("permissions of identity 'actor'"),
              std::string::npos);
  }
  EXPECT_FALSE(TrajectoryWriter::create(*observer, wire::kTrajectoriesTopic, "trajectory_writer")
                   .has_value())
      << "the evaluator identity may not publish trajectories";

  auto certified_weights = WeightsReader::create(*certified, wire::kWeightsTopic, "weights_reader");
  auto certified_trajectories =
      TrajectoryWriter::create(*certified, wire::kTrajectoriesTopic, "trajectory_writer");
  auto iterations = bus::Reader<msg::IterationPubSubType>::create(*observer, wire::kIterationsTopic,
                                                                  "iteration_reader");
  auto unsecured_weights = WeightsReader::create(*unsecured, wire::kWeightsTopic, "weights_reader");
  auto unsecured_trajectories =
      TrajectoryWriter::create(*unsecured, wire::kTrajectoriesTopic, "trajectory_writer");
  auto foreign_weights = WeightsReader::create(*foreign, wire::kWeightsTopic, "weights_reader");
  auto foreign_trajectories =
      TrajectoryWriter::create(*foreign, wire::kTrajectoriesTopic, "trajectory_writer");
  for (const auto* ok : {&certified_weights, &unsecured_weights, &foreign_weights})
    ASSERT_TRUE(ok->has_value()) << ok->error().message;
  for (const auto* ok : {&certified_trajectories, &unsecured_trajectories, &foreign_trajectories})
    ASSERT_TRUE(ok->has_value()) << ok->error().message;
  ASSERT_TRUE(iterations.has_value()) << iterations.error().message;

  const auto t0 = Clock::now();
  Background learner({"learner",
                      "--base",
                      (dir_ / "tiny.ckpt").string(),
                      "--run",
                      run,
                      "--corpus",
                      (dir_ / "corpus").string(),
                      "--domain",
                      std::to_string(dom),
                      "--state",
                      (dir_ / "learner.state").string(),
                      "--samples-per-iter",
                      "4",
                      "--samples-per-track",
                      "2",
                      "--ddim-steps",
                      "4",
                      "--iterations",
                      "1",
                      "--threads",
                      "1",
                      "--secure",
                      certs()},
                     (dir_ / "learner.log").string());
  ASSERT_TRUE(learner.started());

  // The certified reader gets weights v0 ...
  std::vector<msg::Weights> got;
  while (got.empty() && seconds_since(t0) < 60) {
    (*certified_weights)->wait(std::chrono::milliseconds(200));
    (*certified_weights)->take(got);
  }
  ASSERT_FALSE(got.empty()) << "no weights reached the certified reader in 60 s; learner log:\n"
                            << learner.output();
  const double weights_s = seconds_since(t0);
  EXPECT_EQ(got.front().run_id(), run);
  EXPECT_EQ(got.front().version(), 0u);
  EXPECT_TRUE(wire::read_weights(got.front()).has_value());
  // ... the certified trajectory writer matches the learner, and so does the evaluator
  // identity's iteration reader, before the iteration is made: the learner exits once its
  // record is acknowledged by the readers matched at the time, so a reader still in its secure
  // handshake then would miss it.
  while (((*certified_trajectories)->matched() < 1 || (*iterations)->matched() < 1) &&
         seconds_since(t0) < 60)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_GE((*certified_trajectories)->matched(), 1);
  ASSERT_GE((*iterations)->matched(), 1)
      << "the evaluator identity's iteration reader did not match the learner in 60 s";

  // The rogues, created with the certified ones, get nothing in twice that time (at least 5 s).
  std::vector<msg::Weights> stolen_unsecured, stolen_foreign;
  const auto t_rogue = Clock::now();
  while (seconds_since(t_rogue) < std::max(5.0, weights_s)) {
    (*unsecured_weights)->wait(std::chrono::milliseconds(200));
    (*unsecured_weights)->take(stolen_unsecured);
    (*foreign_weights)->take(stolen_foreign);
  }
  // Weights of this run only: another test's unsecured run on the same domain would be
  // readable, and is not this test's business (nor would it match the rogue of our other CA).
  const auto of_run = [&](const std::vector<msg::Weights>& ws) {
    return std::count_if(ws.begin(), ws.end(),
                         [&](const msg::Weights& w) { return w.run_id() == run; });
  };
  EXPECT_EQ(of_run(stolen_unsecured), 0) << "an unsecured participant read the weights";
  EXPECT_EQ(of_run(stolen_foreign), 0) << "a participant of another CA read the weights";
  EXPECT_EQ((*foreign_weights)->matched(), 0);
  EXPECT_EQ((*foreign_trajectories)->matched(), 0);

  // Trajectories the learner would drop and log with their sender if they reached it:
  // the rogues' as "unknown_task", the certified one (of another run) as "wrong_run".
  for (uint32_t i = 0; i < 5; ++i) {
    (void)(*unsecured_trajectories)->write(fake_trajectory(run, "rogue-unsecured", 1000 + i));
    (void)(*foreign_trajectories)->write(fake_trajectory(run, "rogue-foreign-ca", 2000 + i));
  }
  ASSERT_TRUE((*certified_trajectories)
                  ->write(fake_trajectory("another-run", "certified-test", 0))
                  .has_value());

  // A certified actor does the iteration's work.
  Background actor({"actor", "--domain", std::to_string(dom), "--run", run, "--threads", "1",
                    "--secure", certs()},
                   (dir_ / "actor.log").string());
  ASSERT_TRUE(actor.started());
  const int learner_code = learner.wait(std::chrono::seconds(180));
  const double iteration_s = seconds_since(t0);
  const std::string log = learner.output();
  ASSERT_EQ(learner_code, 0) << "learner (-2: still running after 180 s):\n"
                             << log << "\nactor:\n"
                             << actor.output();
  EXPECT_NE(log.find("v0 -> v1: 4 samples"), std::string::npos) << log;
  EXPECT_NE(log.find("dropped a trajectory (wrong_run): run 'another-run' from certified-test"),
            std::string::npos)
      << log;
  EXPECT_EQ(log.find("unknown_task"), std::string::npos) << log;
  EXPECT_EQ(log.find("rogue-"), std::string::npos) << log;

  // The iteration message, read by the certified evaluator identity: 4 samples, one drop.
  std::vector<msg::Iteration> its;
  for (const auto t = Clock::now(); its.empty() && seconds_since(t) < 10;) {
    (*iterations)->wait(std::chrono::milliseconds(200));
    (*iterations)->take(its);
  }
  ASSERT_EQ(its.size(), 1u);
  EXPECT_EQ(its[0].run_id(), run);
  EXPECT_EQ(its[0].samples(), 4u);
  std::map<std::string, uint64_t> dropped;
  for (const msg::Count& c : its[0].dropped()) dropped[c.name()] = c.value();
  EXPECT_EQ(dropped["wrong_run"], 1u);
  EXPECT_EQ(dropped["unknown_task"], 0u);

  // v1 went out too; still nothing for the rogues.
  (*unsecured_weights)->take(stolen_unsecured);
  (*foreign_weights)->take(stolen_foreign);
  EXPECT_EQ(of_run(stolen_unsecured) + of_run(stolen_foreign), 0);
  got.clear();
  for (const auto t = Clock::now(); got.empty() && seconds_since(t) < 10;) {
    (*certified_weights)->wait(std::chrono::milliseconds(200));
    (*certified_weights)->take(got);
  }
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back().version(), 1u);
  actor.stop();
  std::printf(
      "certified: weights v0 after %.1f s, iteration v0 -> v1 with 4 samples after %.1f s, 1 "
      "certified stray "
      "trajectory dropped as wrong_run; rogues (unsecured, other CA): %zu and %zu weights read, %d "
      "and %d "
      "matches, none of their 10 trajectories reached the learner\n",
      weights_s, iteration_s, stolen_unsecured.size(), stolen_foreign.size(),
      (*unsecured_weights)->matched() + (*unsecured_trajectories)->matched(),
      (*foreign_weights)->matched() + (*foreign_trajectories)->matched());
}

}  // namespace
}  // namespace dancerl
