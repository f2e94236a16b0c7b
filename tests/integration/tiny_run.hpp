#pragma once
// What the integration tests of whole runs share: a small corpus and a tiny base model made
// once per test process in a folder of its own, `launch local` started in the background
// with its output in a file, and looks at the run's database and logs.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <thread>

#include "storage/metrics_store/store.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/text_file.hpp"

namespace dancerl::testing {

// Makes DIR/corpus (10 tracks: 2 per style, so every style has a train and a test track)
// and DIR/tiny.ckpt (the tiny preset, 20 steps); a failure message, or "".
inline std::string make_tiny_assets(const std::filesystem::path& dir) {
  const auto corpus =
      run_dancerl("corpus make --out " + (dir / "corpus").string() + " --tracks 10 --dancers 2");
  if (corpus.exit_code != 0) return corpus.output;
  const auto base = run_dancerl(
      "pretrain --corpus " + (dir / "corpus").string() + " --out " + (dir / "tiny.ckpt").string() +
      " --preset tiny --steps 20 --warmup 5 --validation-windows 0 --threads 1");
  return base.exit_code == 0 ? "" : base.output;
}

// `dancerl ARGS` run by a shell in `cwd` on a thread of its own, stdout and stderr into
// `out`; wait() gives the exit code.
class Background {
 public:
  Background(const std::filesystem::path& cwd, const std::string& args,
             const std::filesystem::path& out)
      : out_(out) {
    thread_ = std::thread([this, cwd, args] {
      code_ = run_shell("cd '" + cwd.string() + "' && exec '" + dancerl_exe() + "' " + args +
                        " >'" + out_.string() + "' 2>&1")
                  .exit_code;
    });
  }
  ~Background() {
    if (thread_.joinable()) thread_.join();
  }
  int wait() {
    if (thread_.joinable()) thread_.join();
    return code_;
  }
  std::string output() const { return read_text(out_); }

 private:
  std::filesystem::path out_;
  std::thread thread_;
  int code_ = -1;
};

// Polls `done` every 100 ms; false after `timeout`.
inline bool wait_until(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return done();
}

// Row counts of one run read-only (-1 each when the file cannot be read).
struct ArchiveRows {
  int64_t iterations = -1, evaluations = -1, samples = -1;
  std::map<int64_t, int64_t> learner_samples;  // version -> samples the iteration used
  std::map<int64_t, std::set<int64_t>> tasks;  // version -> distinct tasks archived
  std::map<int64_t, int64_t> rows;             // version -> sample rows
  std::set<int64_t> evaluated;                 // versions
};
inline ArchiveRows archive_rows(const std::string& db, const std::string& run) {
  ArchiveRows a;
  auto store = metrics_store::MetricsStore::open(db, {.read_only = true, .busy_timeout_ms = 100});
  if (!store) return a;
  const auto iterations = store->iterations(run);
  const auto evaluations = store->evaluations(run);
  const auto samples = store->samples(run);
  if (!iterations || !evaluations || !samples) return a;
  a.iterations = static_cast<int64_t>(iterations->size());
  a.evaluations = static_cast<int64_t>(evaluations->size());
  a.samples = static_cast<int64_t>(samples->size());
  for (const auto& it : *iterations) a.learner_samples[it.version] = it.samples;
  for (const auto& ev : *evaluations) a.evaluated.insert(ev.version);
  for (const auto& s : *samples) {
    a.tasks[s.version].insert(s.task_id);
    ++a.rows[s.version];
  }
  return a;
}

// Every iteration of versions 0 .. versions-1 archived once, each with one row per sample the
// learner used (its count), and no other sample row.
inline void expect_complete(const ArchiveRows& a, int versions, int per_iter) {
  EXPECT_EQ(a.iterations, versions);
  int64_t expected = 0;
  for (int v = 0; v < versions; ++v) {
    ASSERT_TRUE(a.learner_samples.count(v)) << "no iteration row of version " << v;
    EXPECT_EQ(a.learner_samples.at(v), per_iter) << "version " << v;
    EXPECT_EQ(a.tasks.count(v) ? a.tasks.at(v).size() : 0u, static_cast<size_t>(per_iter))
        << "version " << v;
    EXPECT_EQ(a.rows.count(v) ? a.rows.at(v) : 0, per_iter) << "sample rows of version " << v;
    expected += per_iter;
  }
  EXPECT_EQ(a.samples, expected) << "sample rows in all";
}

// The pid of the running `dancerl ROLE ...` process whose command line holds `marker`; -1.
inline pid_t find_process(const std::string& role, const std::string& marker) {
  for (const auto& entry : std::filesystem::directory_iterator("/proc")) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = read_text(entry.path() / "cmdline");
    std::vector<std::string> args;
    for (size_t start = 0; start < cmdline.size();) {
      const size_t end = cmdline.find('\0', start);
      args.push_back(
          cmdline.substr(start, end == std::string::npos ? std::string::npos : end - start));
      if (end == std::string::npos) break;
      start = end + 1;
    }
    if (args.size() > 1 && args[1] == role && cmdline.find(marker) != std::string::npos)
      return std::stoi(name);
  }
  return -1;
}

}  // namespace dancerl::testing
