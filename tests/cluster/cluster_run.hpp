#pragma once
// One RL run of the cluster tests on Hosts: the roles as real processes of the dancerl
// binary, a tiny model and a small corpus (made once per test binary), a run folder of its
// own, and read-only looks at the evaluator's SQLite database while it runs.

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "storage/metrics_store/records.hpp"
#include "tests/cluster/netns.hpp"

namespace dancerl::testing {

// The corpus (10 tracks, 2 dancers) and tiny base model every cluster test shares; "" and an error
// in `error` when they could not be made.
struct Assets {
  std::filesystem::path dir, corpus, model;
  std::string error;
};
const Assets& cluster_assets();

struct RunConfig {
  std::string tag;   // names the run and its folder
  int domain = 216;  // 216..223
  int samples_per_iter = 4;
  int samples_per_track = 2;
  int ddim_steps = 4;
  std::string profiles;  // DANCERL_PROFILES for every role ("" : the built-in profiles)
};

class ClusterRun {
 public:
  ClusterRun(Hosts& hosts, RunConfig config);
  ~ClusterRun();

  const std::filesystem::path& dir() const { return dir_; }
  std::string db() const { return (dir_ / "metrics.db").string(); }
  std::string state() const { return (dir_ / "learner.state").string(); }
  const std::string& run_id() const { return config_.tag; }
  std::string log_path(const std::string& name) const { return (dir_ / (name + ".log")).string(); }
  std::string log(const std::string& name) const;

  // `iterations` more updates; `resume` continues from the state file.
  pid_t start_learner(int host, int iterations, bool resume = false,
                      const std::vector<std::string>& env = {});
  pid_t start_evaluator(int host, const std::vector<std::string>& env = {});
  // Actor `name` (its log is NAME.log), verbose: one line per published sample.
  pid_t start_actor(int host, const std::string& name, const std::vector<std::string>& env = {});

  // Reads the database (read-only; empty on any error, e.g. before the evaluator made it).
  std::vector<metrics_store::IterationRecord> iterations() const;
  std::vector<metrics_store::SampleRecord> samples() const;
  // PRAGMA integrity_check's answer ("ok" when sound).
  std::string integrity_check() const;
  // Rows of `SELECT ... GROUP BY key HAVING count(*) > 1` for the samples and iterations keys.
  int duplicate_rows() const;

  // Polls `done` every 100 ms; false after `timeout`.
  static bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds timeout);
  // Waits until NAME.log contains `text`.
  bool wait_log(const std::string& name, const std::string& text,
                std::chrono::milliseconds timeout) const;
  // Waits until the evaluator has archived at least `n` iterations; on timeout a failure
  // that says how many it has, with the evaluator's and the learner's logs.
  ::testing::AssertionResult archived_iterations(size_t n, std::chrono::milliseconds timeout) const;

  Hosts& hosts() { return hosts_; }

 private:
  std::vector<std::string> env_with(const std::vector<std::string>& env) const;
  Hosts& hosts_;
  RunConfig config_;
  std::filesystem::path dir_;
};

// Seconds since `t0`, for the figures the tests print.
double seconds_since(std::chrono::steady_clock::time_point t0);
double unix_now();

}  // namespace dancerl::testing
