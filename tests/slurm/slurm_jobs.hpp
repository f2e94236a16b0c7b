#pragma once
// What the tests of `dancerl launch slurm` share (slurm_test.cpp, slurm_policy_test.cpp): the
// small corpus and tiny base model their jobs read, the launch's arguments with the tests'
// small settings, the job id it prints, and the checks of a finished job (COMPLETED, its
// archive whole).

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <string>

#include "tests/slurm/slurm_cluster.hpp"

namespace dancerl::testing {

inline constexpr int kIterations = 3;
inline constexpr int kSamplesPerIter = 4;
inline const int kDomain = 100 + static_cast<int>(getpid() % 100);  // as the other DDS tests

#define SKIP_OR_GET_CLUSTER(cluster)                                                          \
  if (const std::string why = SlurmCluster::skip_reason(); !why.empty()) GTEST_SKIP() << why; \
  SlurmCluster& cluster = SlurmCluster::get();                                                \
  ASSERT_TRUE(cluster.ok()) << cluster.error()

// The corpus (6 tracks) and the tiny base model of the tests here. ctest runs each test in
// a process of its own: they are made once per parent process (one ctest run), in
// dancerl_slurm_assets_<parent pid> (made beside, then renamed), and folders of parents that
// are gone are removed first. The job reads them as files on a shared file system.
struct Assets {
  std::filesystem::path corpus, model;
  std::string error;
};
const Assets& assets(const SlurmCluster& cluster);
// What a dry run and the refusals need: a base model file and a corpus folder, empty (they
// are checked to exist, never read).
const Assets& placeholder_assets(const SlurmCluster& cluster);

// `dancerl launch slurm` for run `run` of this cluster with the tests' small settings;
// `change` replaces some ("" drops the option).
std::string launch_args(const SlurmCluster& cluster, const Assets& a, const std::string& run,
                        const std::map<std::string, std::string>& change = {});
// The job id from launch slurm's "submitted job N: ..." line ("" when there is none).
std::string job_id(const std::string& output);
// What the sqlite3 shell prints for `sql` on `db` opened read-only.
std::string sqlite(const std::filesystem::path& db, const std::string& sql);
// A finished run's database: every version 0..versions-1 once, in order, each update
// made of `per_iter` samples, each of its tasks archived, no row twice, a sound file.
void expect_complete_run(const std::filesystem::path& db, const std::string& run,
                         int per_iter = kSamplesPerIter, int versions = kIterations);
// Waits up to `timeout` for COMPLETED; a failure with the job's logs otherwise.
::testing::AssertionResult completed(const SlurmCluster& cluster, const std::string& id,
                                     const std::filesystem::path& dir,
                                     std::chrono::seconds timeout);
double seconds_since(std::chrono::steady_clock::time_point t0);
double unix_now();

}  // namespace dancerl::testing
