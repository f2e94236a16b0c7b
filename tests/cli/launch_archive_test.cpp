// cli/launch_children: the launch's check of the archive against the learner's iteration
// records, on a real metrics database. A whole archive passes; a missing sample or
// iteration is named; and a run whose learner made its versions while the launch heard none
// of their records fails instead of passing with nothing to check.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "cli/launch_children.hpp"
#include "storage/metrics_store/store.hpp"

namespace dancerl::cli {
namespace {

namespace fs = std::filesystem;

// A database of run "r" with versions 0 and 1 archived, 2 tasks each; read-only again.
metrics_store::MetricsStore archive(const fs::path& path) {
  fs::remove(path);
  auto store = metrics_store::MetricsStore::open(path.string());
  EXPECT_TRUE(store.has_value()) << store.error().message;
  for (int64_t v = 0; v < 2; ++v) {
    EXPECT_TRUE(
        store->put(metrics_store::IterationRecord{.run_id = "r", .version = v, .samples = 2}));
    for (int64_t k = 0; k < 2; ++k)
      EXPECT_TRUE(store->append(std::vector<metrics_store::SampleRecord>{
          {.run_id = "r", .version = v, .task_id = k, .actor_id = "h:1"}}));
  }
  auto read = metrics_store::MetricsStore::open(path.string(), {.read_only = true});
  EXPECT_TRUE(read.has_value()) << read.error().message;
  return std::move(*read);
}

class LaunchArchive : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ =
        fs::temp_directory_path() / ("dancerl_launch_archive_" + std::to_string(getpid()) + ".db");
  }
  void TearDown() override {
    for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(path_.string() + suffix);
  }
  fs::path path_;
};

TEST_F(LaunchArchive, AWholeArchivePasses) {
  const auto store = archive(path_);
  EXPECT_EQ(missing_from_archive(store, "r", {{0, 2}, {1, 2}}, {}, {0, 1}), "");
}

TEST_F(LaunchArchive, WhatIsMissingIsNamed) {
  const auto store = archive(path_);
  EXPECT_EQ(missing_from_archive(store, "r", {{0, 2}, {1, 3}}, {}, {0, 1}),
            "missing 1 of 5 samples");
  EXPECT_EQ(missing_from_archive(store, "r", {{0, 2}, {1, 2}, {2, 2}}, {}, {0, 1, 2}),
            "missing 1 of 3 iterations (v2), missing 2 of 6 samples");
}

TEST_F(LaunchArchive, RecordsNotHeardAreAFailureNotAPass) {
  const auto store = archive(path_);
  // Without the versions made, a launch that heard nothing finds nothing missing ...
  EXPECT_EQ(missing_from_archive(store, "r", {}, {}), "");
  // ... with them, it fails and says what it did not hear.
  EXPECT_EQ(missing_from_archive(store, "r", {}, {}, {0, 1}),
            "no iteration record heard of 2 of the 2 iterations the learner made (v0 v1)");
  EXPECT_EQ(missing_from_archive(store, "r", {{0, 2}}, {}, {0, 1}),
            "no iteration record heard of 1 of the 2 iterations the learner made (v1)");
  EXPECT_FALSE(archive_matches(path_.string(), "r", {}, {}, {0, 1}));
  EXPECT_TRUE(archive_matches(path_.string(), "r", {{0, 2}, {1, 2}}, {}, {0, 1}));
  // No database at all: a failure once versions were made.
  EXPECT_FALSE(archive_matches(path_.string() + ".none", "r", {}, {}, {0}));
}

}  // namespace
}  // namespace dancerl::cli
