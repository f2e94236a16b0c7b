// ArchiveWriter: a record waits through a lock and is written once it ends, the counts are
// of committed rows only, a full queue refuses and counts what it cannot hold, and a record
// the store refuses does not block the ones behind it, and a record delivered twice counts
// once.
#include "evaluator/archive_writer.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>

namespace dancerl::evaluator {
namespace {

using namespace std::chrono_literals;

struct TempFile {
  std::filesystem::path dir = std::filesystem::temp_directory_path() /
                              ("dancerl_writer_" + std::to_string(getpid()) + "_" +
                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
  TempFile() {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  ~TempFile() { std::filesystem::remove_all(dir); }
  std::string db() const { return (dir / "m.db").string(); }
};

// BEGIN EXCLUSIVE on a connection of its own (another process's lock) until release().
class Lock {
 public:
  explicit Lock(const std::string& path) {
    EXPECT_EQ(sqlite3_open(path.c_str(), &db_), SQLITE_OK);
    EXPECT_EQ(sqlite3_exec(db_, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  }
  ~Lock() { release(); }
  void release() {
    if (db_ == nullptr) return;
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    sqlite3_close(db_);
    db_ = nullptr;
  }

 private:
  sqlite3* db_ = nullptr;
};

ArchiveJob iteration(int64_t version, int samples) {
  ArchiveJob job;
  job.kind = ArchiveJob::Kind::kIteration;
  job.run.run_id = job.iteration.run_id = "run";
  job.iteration.version = version;
  job.iteration.samples = samples;
  for (int i = 0; i < samples; ++i) {
    metrics_store::SampleRecord s;
    s.run_id = "run";
    s.version = version;
    s.task_id = i;
    s.actor_id = "h:1";
    s.track_id = "t01";
    s.r_imit = 0.1 * i;
    job.samples.push_back(s);
  }
  return job;
}

TEST(ArchiveWriter, ARecordWaitsThroughALockAndIsWrittenOnce) {
  TempFile f;
  auto store = metrics_store::MetricsStore::open(f.db(), {.busy_timeout_ms = 20});
  ASSERT_TRUE(store);
  Lock lock(f.db());
  ArchiveWriter writer(std::move(*store), 16);
  ASSERT_TRUE(writer.push(iteration(0, 3)));
  ASSERT_TRUE(writer.push(iteration(1, 2)));
  EXPECT_FALSE(writer.drain(300ms, 300ms));  // the lock holds it
  ArchiveCounts c = writer.counts();
  EXPECT_EQ(c.iterations, 0);
  EXPECT_EQ(c.samples, 0);
  EXPECT_EQ(c.queued, 2);
  EXPECT_TRUE(c.retrying);
  EXPECT_GT(c.failures, 0);
  EXPECT_NE(c.last_error.find("database is locked"), std::string::npos) << c.last_error;
  lock.release();
  EXPECT_TRUE(writer.drain(10s, 10s));
  c = writer.counts();
  EXPECT_EQ(c.iterations, 2);
  EXPECT_EQ(c.samples, 5);
  EXPECT_EQ(c.queued, 0);
  EXPECT_FALSE(c.retrying);
  auto read = metrics_store::MetricsStore::open(f.db(), {.read_only = true});
  ASSERT_TRUE(read);
  EXPECT_EQ(read->counts("run")->samples, 5);
  EXPECT_EQ(read->counts("run")->iterations, 2);
}

TEST(ArchiveWriter, AFullQueueRefusesAndCountsWhatItCannotHold) {
  TempFile f;
  auto store = metrics_store::MetricsStore::open(f.db(), {.busy_timeout_ms = 20});
  ASSERT_TRUE(store);
  Lock lock(f.db());
  ArchiveWriter writer(std::move(*store), 2);
  EXPECT_TRUE(writer.push(iteration(0, 1)));
  EXPECT_TRUE(writer.push(iteration(1, 1)));
  EXPECT_FALSE(writer.push(iteration(2, 1)));
  EXPECT_EQ(writer.counts().lost, 1);
  lock.release();
  EXPECT_TRUE(writer.drain(10s, 10s));
  EXPECT_EQ(writer.counts().iterations, 2);
}

TEST(ArchiveWriter, ARefusedRecordDoesNotBlockTheOthers) {
  TempFile f;
  auto store = metrics_store::MetricsStore::open(f.db());
  ASSERT_TRUE(store);
  ArchiveWriter writer(std::move(*store), 8);
  ArchiveJob bad = iteration(0, 1);
  bad.iteration.metrics = {{"loss", 1.0}, {"loss", 2.0}};  // a metric given twice
  ASSERT_TRUE(writer.push(std::move(bad)));
  ASSERT_TRUE(writer.push(iteration(1, 2)));
  EXPECT_TRUE(writer.drain(10s, 10s));
  const ArchiveCounts c = writer.counts();
  EXPECT_EQ(c.refused, 1);
  EXPECT_EQ(c.iterations, 1);
  EXPECT_EQ(c.samples, 2);
}

// The same record delivered again (a resumed learner republishing it, a redone version with
// other samples) replaces its rows and counts once, with the newest samples.
TEST(ArchiveWriter, ARecordDeliveredAgainCountsOnce) {
  TempFile f;
  auto store = metrics_store::MetricsStore::open(f.db());
  ASSERT_TRUE(store);
  ArchiveWriter writer(std::move(*store), 8);
  ASSERT_TRUE(writer.push(iteration(0, 3)));
  ASSERT_TRUE(writer.push(iteration(0, 3)));
  ASSERT_TRUE(writer.push(iteration(1, 2)));
  ASSERT_TRUE(writer.push(iteration(1, 1)));  // redone with fewer samples
  EXPECT_TRUE(writer.drain(10s, 10s));
  const ArchiveCounts c = writer.counts();
  EXPECT_EQ(c.iterations, 2);
  EXPECT_EQ(c.samples, 4);
  auto read = metrics_store::MetricsStore::open(f.db(), {.read_only = true});
  ASSERT_TRUE(read);
  EXPECT_EQ(read->counts("run")->samples, 4);
  EXPECT_EQ(read->counts("run")->iterations, 2);
}

}  // namespace
}  // namespace dancerl::evaluator
