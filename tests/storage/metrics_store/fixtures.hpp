#pragma once
// Records and temporary database files for the tests of storage/metrics_store.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "storage/metrics_store/records.hpp"

namespace dancerl::metrics_store::testing {

// A fresh folder for this test, removed when the object goes away.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = std::filesystem::temp_directory_path() /
            ("dancerl_metrics_" + std::to_string(getpid()) + "_" + info->test_suite_name() + "_" +
             info->name());
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

inline SampleRecord make_sample(const std::string& run, int64_t version, int64_t task,
                                const std::string& actor, double r_imit) {
  SampleRecord s;
  s.run_id = run;
  s.version = version;
  s.task_id = task;
  s.actor_id = actor;
  s.track_id = "track" + std::to_string(task % 3);
  s.start_frame = 30 * task;
  s.seed = 0xfedcba9876543210ULL + static_cast<uint64_t>(task);  // above 2^63: bit cast
  s.r_imit = r_imit;
  s.r_anti = 0.1 * static_cast<double>(task);
  s.r_policy = r_imit - 0.05;
  s.metrics = {{"penetration_rate", 0.01 * static_cast<double>(task)}, {"pfc", 1.5}};
  s.sample_seconds = 2.5;
  s.score_seconds = 0.25;
  s.received_unix_s = 1.7e9 + static_cast<double>(task);
  return s;
}

}  // namespace dancerl::metrics_store::testing
