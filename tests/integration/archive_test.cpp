// The metrics archive of a whole `launch local` run (real processes over real DDS, a tiny
// model) under what users and machines do to it: the database locked by another process in
// the middle of the run, the evaluator killed, the disk of the database full, a second
// learner started under the run's id. Afterwards the archive holds every iteration and each
// of the samples the learner used exactly once, or launch says what is missing and fails.

#include <signal.h>
#include <sqlite3.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <regex>

#include "tests/integration/tiny_run.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using testing::archive_rows;
using testing::Background;
using testing::read_text;
using testing::wait_until;

class ArchiveFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("dancerl_archive_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    error_ = testing::make_tiny_assets(dir_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  void SetUp() override { ASSERT_TRUE(error_.empty()) << error_; }

  // `launch local` of run `run` with the tiny model: 2 actors, 4 samples an iteration.
  static std::string launch_args(const std::string& run, const std::string& db, int iterations,
                                 int eval_every, int domain_offset) {
    return "launch local --actors 2 --iterations " + std::to_string(iterations) +
           " --samples-per-iter 4 --samples-per-track 2 --ddim-steps 4 --eval-windows 1 "
           "--learner-threads 1"
           " --eval-every " +
           std::to_string(eval_every) + " --run " + run + " --base " +
           (dir_ / "tiny.ckpt").string() + " --corpus " + (dir_ / "corpus").string() + " --db " +
           db + " --domain " + std::to_string(120 + (getpid() + domain_offset) % 80);
  }
  // Iteration lines launch has printed so far.
  static int iterations_printed(const std::string& output) {
    int n = 0;
    for (size_t at = output.find("iteration "); at != std::string::npos;
         at = output.find("iteration ", at + 1))
      if (at == 0 || output[at - 1] == '\n') ++n;
    return n;
  }
  static std::string log(const std::string& run, const std::string& role) {
    return read_text(dir_ / "runs" / run / (role + ".log"));
  }

  static fs::path dir_;
  static std::string error_;
};
fs::path ArchiveFaults::dir_;
std::string ArchiveFaults::error_;

// Another process holds the database's write lock (BEGIN EXCLUSIVE) in the middle of the
// run for DANCERL_TEST_LOCK_S seconds (default 8), and at least until two more iterations
// were made under it.
TEST_F(ArchiveFaults, LockedDatabaseMidRunLosesNothing) {
  const char* lock_env = std::getenv("DANCERL_TEST_LOCK_S");
  const double lock_s = lock_env != nullptr ? std::atof(lock_env) : 8.0;
  const std::string db = (dir_ / "lock.db").string();
  Background launch(dir_, launch_args("lock", db, 6, 2, 0), dir_ / "lock.out");
  ASSERT_TRUE(wait_until([&] { return archive_rows(db, "lock").iterations >= 1; }, 120s))
      << launch.output();

  sqlite3* holder = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &holder), SQLITE_OK);
  sqlite3_busy_timeout(holder, 10000);
  ASSERT_EQ(sqlite3_exec(holder, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK)
      << sqlite3_errmsg(holder);
  const auto locked_at = std::chrono::steady_clock::now();
  const int before = iterations_printed(launch.output());
  const int archived_before = static_cast<int>(archive_rows(db, "lock").iterations);
  wait_until(
      [&] {
        return std::chrono::steady_clock::now() - locked_at > std::chrono::duration<double>(lock_s);
      },
      3600s);
  wait_until([&] { return iterations_printed(launch.output()) >= std::min(6, before + 2); }, 120s);
  const int during = iterations_printed(launch.output()) - before;
  const int archived_during =
      static_cast<int>(archive_rows(db, "lock").iterations) - archived_before;
  const double held_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - locked_at).count();
  sqlite3_exec(holder, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(holder);
  const int code = launch.wait();
  std::printf("[archive] lock held %.1f s: %d iterations made under it, %d archived under it\n",
              held_s, during, archived_during);

  ASSERT_EQ(code, 0) << launch.output() << log("lock", "evaluator");
  EXPECT_GE(during, 1) << "no iteration was made while the database was locked";
  EXPECT_EQ(archived_during, 0) << "rows were written through the lock";
  const std::string evaluator = log("lock", "evaluator");
  EXPECT_NE(evaluator.find("retrying"), std::string::npos) << evaluator;
  EXPECT_NE(evaluator.find("written again"), std::string::npos) << evaluator;
  const testing::ArchiveRows a = archive_rows(db, "lock");
  testing::expect_complete(a, 6, 4);
  EXPECT_EQ(a.evaluated, (std::set<int64_t>{0, 2, 4, 6}));
  for (const char* actor : {"actor0", "actor1"})
    EXPECT_NE(log("lock", actor).find(" 0 failed writes"), std::string::npos) << log("lock", actor);
}

// kill -9 of the evaluator after version 0 was evaluated: launch says so at once, starts it
// again, and the restarted evaluator archives from the learner's records what it missed.
TEST_F(ArchiveFaults, EvaluatorKilledIsRestartedAndFillsIn) {
  const std::string db = (dir_ / "kill.db").string();
  Background launch(dir_, launch_args("kill", db, 5, 100, 20), dir_ / "kill.out");
  ASSERT_TRUE(wait_until(
      [&] {
        const auto a = archive_rows(db, "kill");
        return a.iterations >= 1 && a.evaluated.count(0);
      },
      120s))
      << launch.output();
  const pid_t evaluator = testing::find_process("evaluator", db);
  ASSERT_GT(evaluator, 0);
  ASSERT_EQ(kill(evaluator, SIGKILL), 0);
  const int code = launch.wait();
  const std::string out = launch.output();
  ASSERT_EQ(code, 0) << out << log("kill", "evaluator");
  EXPECT_NE(out.find("the evaluator killed by"), std::string::npos) << out;
  EXPECT_NE(out.find("starting the evaluator again"), std::string::npos) << out;
  const testing::ArchiveRows a = archive_rows(db, "kill");
  testing::expect_complete(a, 5, 4);
  EXPECT_EQ(a.evaluated, (std::set<int64_t>{0, 5}));
}

// The database on a tmpfs that fills in the middle of the run (needs root to mount).
TEST_F(ArchiveFaults, FullDiskIsSaidAndNoCounterClaimsAMissingRow) {
  if (geteuid() != 0) GTEST_SKIP() << "mounting a tmpfs needs root";
  const fs::path mnt = dir_ / "small";
  fs::create_directories(mnt);
  if (mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=2m") != 0)
    GTEST_SKIP() << "cannot mount a tmpfs: " << std::strerror(errno);
  struct Unmount {
    fs::path at;
    ~Unmount() { umount2(at.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const std::string db = (mnt / "full.db").string();
  Background launch(dir_, launch_args("full", db, 6, 2, 40), dir_ / "full.out");
  ASSERT_TRUE(wait_until([&] { return archive_rows(db, "full").iterations >= 1; }, 120s))
      << launch.output();
  // Fill what is left.
  {
    std::ofstream filler(mnt / "filler", std::ios::binary);
    const std::string block(4096, 'x');
    while (filler.write(block.data(), static_cast<std::streamsize>(block.size()))) filler.flush();
  }
  const int code = launch.wait();
  fs::remove(mnt / "filler");  // the reads below need no space, but SQLite's shared memory file may
  const std::string out = launch.output();
  const std::string evaluator = log("full", "evaluator");
  EXPECT_NE(code, 0) << out;
  EXPECT_NE(out.find("the archive does not match the learner's records: missing"),
            std::string::npos)
      << out;
  EXPECT_NE(evaluator.find("the archive is incomplete"), std::string::npos) << evaluator;
  EXPECT_NE(evaluator.find("full"), std::string::npos) << evaluator;
  // The evaluator's counts are of rows in the file.
  const std::regex summary(
      R"((\d+) samples \(\d+ refused\), (\d+) iterations, (\d+) evaluations archived)");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(evaluator, m, summary)) << evaluator;
  const testing::ArchiveRows a = archive_rows(db, "full");
  ASSERT_GE(a.iterations, 1);
  EXPECT_LT(a.iterations, 6);
  EXPECT_EQ(std::stoll(m[2]), a.iterations);
  EXPECT_EQ(std::stoll(m[3]), a.evaluations);
  EXPECT_LE(std::stoll(m[1]), a.samples);
  std::printf(
      "[archive] full disk: %lld of 6 iterations, %lld samples, %lld evaluations in the file; the "
      "evaluator counted %s / %s / %s\n",
      static_cast<long long>(a.iterations), static_cast<long long>(a.samples),
      static_cast<long long>(a.evaluations), m[2].str().c_str(), m[1].str().c_str(),
      m[3].str().c_str());
}

// The sample rows of a run as (version, task) -> what was measured, for comparing runs.
std::map<std::pair<int64_t, int64_t>, std::vector<double>> measured(const std::string& db,
                                                                    const std::string& run) {
  std::map<std::pair<int64_t, int64_t>, std::vector<double>> rows;
  auto store = metrics_store::MetricsStore::open(db, {.read_only = true});
  if (!store) return rows;
  const auto samples = store->samples(run);
  if (!samples) return rows;
  for (const auto& s : *samples) {
    std::vector<double>& v = rows[{s.version, s.task_id}];
    v = {s.r_imit, s.r_anti, s.r_policy, s.failed ? 1.0 : 0.0};
    for (const auto& [name, value] : s.metrics) v.push_back(value);
  }
  return rows;
}

// A second learner started under the run's id while it runs (same base, seed and settings,
// a state file of its own): actors and the evaluator keep the first learner's weights, the
// monitor shows the conflict, and the run's rows equal those of an undisturbed run.
TEST_F(ArchiveFaults, SecondLearnerUnderTheRunIdIsRefused) {
  const std::string calm_db = (dir_ / "calm.db").string(), twin_db = (dir_ / "twin.db").string();
  Background calm(dir_, launch_args("twin", calm_db, 6, 100, 60), dir_ / "calm.out");
  ASSERT_EQ(calm.wait(), 0) << calm.output();
  fs::rename(dir_ / "runs" / "twin", dir_ / "runs" / "twin-calm");
  const int domain = 120 + (getpid() + 60) % 80;
  Background launch(dir_, launch_args("twin", twin_db, 6, 100, 60), dir_ / "twin.out");
  ASSERT_TRUE(wait_until([&] { return archive_rows(twin_db, "twin").iterations >= 1; }, 120s))
      << launch.output();
  Background impostor(
      dir_,
      "learner --run twin --base " + (dir_ / "tiny.ckpt").string() + " --corpus " +
          (dir_ / "corpus").string() + " --domain " + std::to_string(domain) + " --state " +
          (dir_ / "impostor" / "learner.state").string() +
          " --samples-per-iter 4 --samples-per-track 2 --ddim-steps 4 --threads 1 --iterations 50",
      dir_ / "impostor.out");
  // Once its weights are out, the actors refuse them.
  ASSERT_TRUE(wait_until(
      [&] {
        return log("twin", "actor0").find("CONFLICT") != std::string::npos ||
               log("twin", "actor1").find("CONFLICT") != std::string::npos;
      },
      60s))
      << impostor.output();
  // The monitor sees the conflict in the actors' refusal counters (their heartbeats) or in
  // two learners' weights; a few snapshots, as a loaded machine may need more than one.
  testing::CommandResult monitor;
  for (int attempt = 0; attempt < 4; ++attempt) {
    monitor = testing::run_dancerl("monitor --domain " + std::to_string(domain) + " --once --listen 4");
    if (monitor.output.find("CONFLICT: run twin") != std::string::npos) break;
  }
  const int code = launch.wait();
  const pid_t impostor_pid = testing::find_process("learner", "impostor");
  if (impostor_pid > 0) kill(impostor_pid, SIGTERM);
  impostor.wait();
  ASSERT_EQ(code, 0) << launch.output() << log("twin", "evaluator");
  const size_t shown = monitor.output.find("CONFLICT: run twin");
  EXPECT_NE(shown, std::string::npos) << monitor.output;
  if (shown != std::string::npos)
    std::printf("[archive] the monitor: %s\n",
                monitor.output.substr(shown, monitor.output.find('\n', shown) - shown).c_str());
  bool actor_refused = false;
  for (const char* actor : {"actor0", "actor1"})
    actor_refused |= log("twin", actor).find("CONFLICT") != std::string::npos;
  EXPECT_TRUE(actor_refused) << log("twin", "actor0") << log("twin", "actor1");
  // The evaluator says CONFLICT when it takes the second learner's weights; on the keep-last-1
  // weights topic the first learner's next version can replace them before it does (seen
  // under load), so what is asserted of it is that it archived nothing of theirs: the rows.
  if (log("twin", "evaluator").find("CONFLICT") == std::string::npos)
    std::printf("[archive] the evaluator never took the second learner's weights (replaced on the topic first)\n");
  const auto undisturbed = measured(calm_db, "twin"), disturbed = measured(twin_db, "twin");
  EXPECT_EQ(undisturbed.size(), 24u);
  EXPECT_EQ(disturbed, undisturbed) << "the run's rows differ from an undisturbed run's";
}

}  // namespace
}  // namespace dancerl
