// MetricsStore: opening, the schema checks, round trips of every record, replays that
// must not add rows, a reader beside the writer (WAL), and locked or corrupt files.
#include "storage/metrics_store/store.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <thread>

#include "tests/storage/metrics_store/fixtures.hpp"

namespace dancerl::metrics_store {
namespace {

using testing::make_sample;
using testing::TempDir;

// One value from the file through a plain sqlite3 connection (what a user's shell sees).
std::string raw_query(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* statement = nullptr;
  std::string value = "<error>";
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &statement, nullptr) == SQLITE_OK &&
      sqlite3_step(statement) == SQLITE_ROW) {
    const auto* text = sqlite3_column_text(statement, 0);
    value = text ? reinterpret_cast<const char*>(text) : "NULL";
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  return value;
}

void raw_exec(const std::string& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK)
      << sqlite3_errmsg(db);
  sqlite3_close(db);
}

TEST(MetricsStore, OpenCreatesTheSchemaInWalMode) {
  TempDir dir;
  const std::string path = dir.file("m.db");
  {
    auto store = MetricsStore::open(path);
    ASSERT_TRUE(store) << store.error().message;
    EXPECT_EQ(store->path(), path);
    EXPECT_EQ(raw_query(path, "PRAGMA journal_mode"), "wal");
    EXPECT_EQ(raw_query(path, "PRAGMA user_version"), std::to_string(kSchemaVersion));
    EXPECT_EQ(raw_query(path, "PRAGMA application_id"), std::to_string(kApplicationId));
    EXPECT_EQ(raw_query(path, "SELECT count(*) FROM sqlite_schema WHERE type = 'table'"), "9");
  }
  auto again = MetricsStore::open(path);  // an existing file is opened, not re-created
  ASSERT_TRUE(again) << again.error().message;
  const auto counts = again->counts();
  ASSERT_TRUE(counts);
  EXPECT_EQ(counts->runs, 0);
}

TEST(MetricsStore, SamplesRoundTripWithTheirMetrics) {
  TempDir dir;
  auto store = MetricsStore::open(dir.file("m.db"));
  ASSERT_TRUE(store) << store.error().message;
  std::vector<SampleRecord> batch = {make_sample("run", 0, 1, "h:1", 0.5),
                                     make_sample("run", 0, 2, "h:2", 0.75),
                                     make_sample("run", 1, 1, "h:1", 0.25)};
  batch[1].failed = true;
  batch[2].accepted = false;
  batch[2].refusal = "nan r_anti";
  batch[2].metrics.clear();
  ASSERT_TRUE(store->append(batch));
  const auto back = store->samples("run");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const SampleRecord &a = batch[i], &b = (*back)[i];
    EXPECT_EQ(b.run_id, a.run_id);
    EXPECT_EQ(b.version, a.version);
    EXPECT_EQ(b.task_id, a.task_id);
    EXPECT_EQ(b.actor_id, a.actor_id);
    EXPECT_EQ(b.track_id, a.track_id);
    EXPECT_EQ(b.start_frame, a.start_frame);
    EXPECT_EQ(b.seed, a.seed);  // above 2^63
    EXPECT_EQ(b.accepted, a.accepted);
    EXPECT_EQ(b.refusal, a.refusal);
    EXPECT_EQ(b.failed, a.failed);
    EXPECT_EQ(b.r_imit, a.r_imit);
    EXPECT_EQ(b.r_anti, a.r_anti);
    EXPECT_EQ(b.r_policy, a.r_policy);
    EXPECT_EQ(b.sample_seconds, a.sample_seconds);
    EXPECT_EQ(b.score_seconds, a.score_seconds);
    EXPECT_EQ(b.received_unix_s, a.received_unix_s);
    EXPECT_EQ(b.metrics, a.metrics);
  }
  EXPECT_EQ(raw_query(dir.file("m.db"),
                      "SELECT value FROM sample_metrics m JOIN samples s ON "
                      "s.sample_id = m.sample_id WHERE s.task_id = 2 AND "
                      "m.key = 'penetration_rate'"),
            "0.02");
}

TEST(MetricsStore, AReplayedSampleMakesNoSecondRow) {
  TempDir dir;
  auto store = MetricsStore::open(dir.file("m.db"));
  ASSERT_TRUE(store);
  const std::vector<SampleRecord> batch = {make_sample("run", 3, 1, "h:1", 0.5),
                                           make_sample("run", 3, 2, "h:1", 0.6)};
  ASSERT_TRUE(store->append(batch));
  ASSERT_TRUE(store->append(batch));  // the same message again
  // A replay with different contents inside a batch with one new sample: the first copy
  // stays, the new one is added.
  std::vector<SampleRecord> overlapping = {make_sample("run", 3, 2, "h:1", 0.99),
                                           make_sample("run", 3, 2, "h:2", 0.7)};
  ASSERT_TRUE(store->append(overlapping));
  const auto counts = store->counts("run");
  ASSERT_TRUE(counts);
  EXPECT_EQ(counts->samples, 3);
  EXPECT_EQ(counts->sample_metrics, 6);
  const auto back = store->samples("run");
  ASSERT_TRUE(back);
  ASSERT_EQ(back->size(), 3u);
  EXPECT_EQ((*back)[1].actor_id, "h:1");
  EXPECT_EQ((*back)[1].r_imit, 0.6);
  EXPECT_EQ((*back)[2].actor_id, "h:2");
}

TEST(MetricsStore, ABadRecordRefusesTheWholeBatch) {
  TempDir dir;
  auto store = MetricsStore::open(dir.file("m.db"));
  ASSERT_TRUE(store);
  std::vector<SampleRecord> batch = {make_sample("run", 0, 1, "h:1", 0.5),
                                     make_sample("run", 0, 2, "", 0.5)};
  auto s = store->append(batch);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("sample 1 of the batch: empty actor_id"), std::string::npos)
      << s.error().message;
  const auto alone = check_sample(batch[1]);  // what the evaluator can filter with
  ASSERT_FALSE(alone);
  EXPECT_EQ(alone.error().message, "sample: empty actor_id");
  EXPECT_TRUE(check_sample(batch[0]));
  batch[1].actor_id = "h:2";
  batch[1].metrics.push_back({"pfc", 2.0});
  s = store->append(batch);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("metric 'pfc' given twice"), std::string::npos);
  EXPECT_EQ(store->counts()->samples, 0);
  EXPECT_EQ(store->counts()->runs, 0);
}

TEST(MetricsStore, NanIsStoredAsNullAndReadBackAsNan) {
  TempDir dir;
  auto store = MetricsStore::open(dir.file("m.db"));
  ASSERT_TRUE(store);
  SampleRecord s = make_sample("run", 0, 1, "h:1", std::nan(""));
  s.metrics = {{"pfc", std::nan("")}};
  ASSERT_TRUE(store->append(std::span(&s, 1)));
  EXPECT_EQ(raw_query(dir.file("m.db"), "SELECT r_imit FROM samples"), "NULL");
  const auto back = store->samples("run");
  ASSERT_TRUE(back);
  EXPECT_TRUE(std::isnan((*back)[0].r_imit));
  EXPECT_TRUE(std::isnan((*back)[0].metrics.at(0).second));
}

TEST(MetricsStore, RunsKeepTheEarliestStartAndTheNewestParams) {
  TempDir dir;
  auto store = MetricsStore::open(dir.file("m.db"));
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->put(RunRecord{"run", 200.0, {{"lr", "1e-06"}, {"alpha", "1"}}}));
  ASSERT_TRUE(store->put(RunRecord{"run", 300.0, {{"lr", "5e-07"}}}));  // resumed
  ASSERT_TRUE(store->put(RunRecord{"run", 300.0, {{"lr", "5e-07"}}}));  // replayed
  const auto runs = store->runs();
  ASSERT_TRUE(runs) << runs.error().message;
  ASSERT_EQ(runs->size(), 1u);
  EXPECT_EQ((*runs)[0].run.started_unix_s, 200.0);
  using Params = std::vector<std::pair<std::string, std::string>>;
  EXPECT_EQ((*runs)[0].run.params, (Params{{"alpha", "1"}, {"lr", "5e-07"}}));
  EXPECT_FALSE(store->put(RunRecord{"", 1.0, {}}));
  EXPECT_FALSE(store->put(RunRecord{"run", 1.0, {{"lr", "1"}, {"lr", "2"}}}));
}

TEST(MetricsStore, IterationsRoundTripAndANewerRecordReplacesTheOlder) {
  TempDir dir;
  auto store = MetricsStore::open(dir.file("m.db"));
  ASSERT_TRUE(store);
  IterationRecord it{
      "run", 4, 32, false, {{"loss", 0.5}, {"grad_norm", 2.0}}, {{"stale_version", 3}, {"nan", 1}},
      1000.0};
  ASSERT_TRUE(store->put(it));
  ASSERT_TRUE(store->put(it));  // replayed
  auto back = store->iterations("run");
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->size(), 1u);
  EXPECT_EQ((*back)[0].samples, 32);
  EXPECT_FALSE((*back)[0].skipped);
  EXPECT_EQ((*back)[0].finished_unix_s, 1000.0);
  using Values = NamedValues;
  using Dropped = std::vector<std::pair<std::string, int64_t>>;
  EXPECT_EQ((*back)[0].metrics, (Values{{"grad_norm", 2.0}, {"loss", 0.5}}));
  EXPECT_EQ((*back)[0].dropped, (Dropped{{"nan", 1}, {"stale_version", 3}}));
  // Redone after a resume: skipped, other metrics, no drops.
  ASSERT_TRUE(store->put(IterationRecord{"run", 4, 30, true, {{"loss", 0.7}}, {}, 2000.0}));
  back = store->iterations("run");
  ASSERT_EQ(back->size(), 1u);
  EXPECT_EQ((*back)[0].samples, 30);
  EXPECT_TRUE((*back)[0].skipped);
  EXPECT_EQ((*back)[0].metrics, (Values{{"loss", 0.7}}));
  EXPECT_TRUE((*back)[0].dropped.empty());
  EXPECT_EQ(store->counts("run")->iterations, 1);
}

TEST(MetricsStore, EvaluationsRoundTripAndReplace) {
  TempDir dir;
  auto store = MetricsStore::open(dir.file("m.db"));
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->put(EvaluationRecord{"run", 0, 8, {{"pfc", 1.2}, {"bas", 0.2}}, 10.0}));
  ASSERT_TRUE(store->put(EvaluationRecord{"run", 0, 8, {{"pfc", 1.2}, {"bas", 0.2}}, 10.0}));
  ASSERT_TRUE(store->put(EvaluationRecord{"run", 5, 8, {{"pfc", 0.9}}, 20.0}));
  auto back = store->evaluations("run");
  ASSERT_TRUE(back);
  ASSERT_EQ(back->size(), 2u);
  EXPECT_EQ((*back)[0].metrics, (NamedValues{{"bas", 0.2}, {"pfc", 1.2}}));
  EXPECT_EQ((*back)[1].version, 5);
  EXPECT_EQ((*back)[1].finished_unix_s, 20.0);
  ASSERT_TRUE(store->put(EvaluationRecord{"run", 0, 4, {{"pfc", 1.1}}, 11.0}));
  back = store->evaluations("run");
  EXPECT_EQ((*back)[0].samples, 4);
  EXPECT_EQ((*back)[0].metrics, (NamedValues{{"pfc", 1.1}}));
  EXPECT_EQ(raw_query(dir.file("m.db"), "SELECT count(*) FROM metrics WHERE source = 'eval'"), "2");
}

TEST(MetricsStore, ActorsAreUpdatedInPlaceAndNeverGoBack) {
  TempDir dir;
  auto store = MetricsStore::open(dir.file("m.db"));
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->upsert(ActorRecord{"run", "h:1", "actor", "h", 100, 150, 5}));
  ASSERT_TRUE(store->upsert(ActorRecord{"run", "h:1", "actor", "h", 100, 200, 9}));
  ASSERT_TRUE(store->upsert(ActorRecord{"run", "h:1", "actor", "h", 120, 160, 6}));  // stale
  ASSERT_TRUE(store->upsert(ActorRecord{"run", "h:2", "learner", "h", 90, 95, 0}));
  const auto actors = store->actors("run");
  ASSERT_TRUE(actors);
  ASSERT_EQ(actors->size(), 2u);
  EXPECT_EQ((*actors)[0].first_seen_unix_s, 100);
  EXPECT_EQ((*actors)[0].last_seen_unix_s, 200);
  EXPECT_EQ((*actors)[0].samples, 0);  // counted from the samples table, which has none
  EXPECT_EQ((*actors)[1].role, "learner");
  EXPECT_FALSE(store->upsert(ActorRecord{"run", "", "actor", "h", 1, 1, 0}));
}

// An actor's sample count is its rows in the samples table when its row is written, whatever
// the writer counted itself: an evaluator restarted mid-run (its own count back at 0) still
// writes the whole count, and rows a settle removes leave it.
TEST(MetricsStore, AnActorsSampleCountIsItsArchivedRows) {
  TempDir dir;
  auto store = MetricsStore::open(dir.file("m.db"));
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->append(std::vector<SampleRecord>{make_sample("run", 0, 0, "h:1", 0.5),
                                                      make_sample("run", 0, 1, "h:1", 0.5),
                                                      make_sample("run", 0, 2, "h:2", 0.5)}));
  ASSERT_TRUE(store->upsert(ActorRecord{"run", "h:1", "actor", "h", 100, 150, 7}));
  ASSERT_EQ(store->actors("run")->at(0).samples, 2);
  // A restarted evaluator: its heartbeat record counts 0; the archive holds 3 of h:1's now.
  ASSERT_TRUE(store->append(std::vector<SampleRecord>{make_sample("run", 1, 0, "h:1", 0.5)}));
  ASSERT_TRUE(store->upsert(ActorRecord{"run", "h:1", "actor", "h", 100, 160, 0}));
  EXPECT_EQ(store->actors("run")->at(0).samples, 3);
  // A replayed sample adds no row and no count.
  ASSERT_TRUE(store->append(std::vector<SampleRecord>{make_sample("run", 1, 0, "h:1", 0.5)}));
  EXPECT_EQ(store->actors("run")->at(0).samples, 3);
  // Version 1 settled to another actor's copy of task 0: h:1's copy goes, and so does its count.
  ASSERT_TRUE(store->settle("run", 1, std::vector<SampleRecord>{make_sample("run", 1, 0, "h:2", 0.5)}));
  ASSERT_TRUE(store->upsert(ActorRecord{"run", "h:1", "actor", "h", 100, 170, 0}));
  EXPECT_EQ(store->actors("run")->at(0).samples, 2);
}

// A report's several queries inside read_together see one state of the file: a writer's
// commit between two of them shows only in the next read_together (or a query outside one).
TEST(MetricsStore, QueriesReadTogetherSeeOneMoment) {
  TempDir dir;
  const std::string path = dir.file("m.db");
  auto writer = MetricsStore::open(path);
  ASSERT_TRUE(writer);
  ASSERT_TRUE(writer->put(RunRecord{"a", 1.0, {}}));
  auto reader = MetricsStore::open(path, {.read_only = true, .busy_timeout_ms = 1000});
  ASSERT_TRUE(reader) << reader.error().message;
  size_t first = 0, second = 0;
  ASSERT_TRUE(reader->read_together([&]() -> Status {
    first = reader->runs()->size();
    if (auto s = writer->put(RunRecord{"b", 2.0, {}}); !s) return s;  // commits meanwhile
    second = reader->runs()->size();
    return {};
  }));
  EXPECT_EQ(first, 1u);
  EXPECT_EQ(second, 1u) << "the second query saw a commit made after the first";
  EXPECT_EQ(reader->runs()->size(), 2u);
  // What the body returns comes back.
  const auto failed = reader->read_together([]() -> Status { return fail("stop here"); });
  ASSERT_FALSE(failed);
  EXPECT_EQ(failed.error().message, "stop here");
  // A write does not join a read transaction: it is refused, and nothing of it stays.
  const auto wrote = writer->read_together([&]() -> Status {
    return writer->put(RunRecord{"c", 3.0, {}});
  });
  ASSERT_FALSE(wrote);
  EXPECT_NE(wrote.error().message.find("a write inside a read transaction"), std::string::npos)
      << wrote.error().message;
  EXPECT_EQ(reader->runs()->size(), 2u);
}

TEST(MetricsStore, AReaderBesideTheWriterSeesWholeBatchesOnly) {
  TempDir dir;
  const std::string path = dir.file("m.db");
  auto writer = MetricsStore::open(path);
  ASSERT_TRUE(writer);
  auto reader = MetricsStore::open(path, {.read_only = true, .busy_timeout_ms = 1000});
  ASSERT_TRUE(reader) << reader.error().message;
  constexpr int kBatches = 40, kBatch = 25;
  std::atomic<bool> done{false};
  std::thread writing([&] {
    for (int b = 0; b < kBatches; ++b) {
      std::vector<SampleRecord> batch;
      for (int i = 0; i < kBatch; ++i) batch.push_back(make_sample("run", b, i, "h:1", 0.5));
      EXPECT_TRUE(writer->append(batch));
    }
    done = true;
  });
  int64_t last = 0, reads = 0;
  for (bool finished = false; !finished;) {
    finished = done;  // read before the counts: a read after the last commit follows
    const auto counts = reader->counts();
    ASSERT_TRUE(counts) << counts.error().message;
    EXPECT_EQ(counts->samples % kBatch, 0) << "saw half a batch";
    EXPECT_EQ(counts->sample_metrics, 2 * counts->samples);
    EXPECT_GE(counts->samples, last);
    last = counts->samples;
    ++reads;
  }
  writing.join();
  EXPECT_EQ(last, kBatches * kBatch);
  EXPECT_GT(reads, 1);
}

TEST(MetricsStore, ALockedDatabaseIsAClearErrorNotAHang) {
  TempDir dir;
  const std::string path = dir.file("m.db");
  auto store = MetricsStore::open(path, {.busy_timeout_ms = 20});
  ASSERT_TRUE(store);
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr), SQLITE_OK);
  const SampleRecord s = make_sample("run", 0, 1, "h:1", 0.5);
  const auto locked = store->append(std::span(&s, 1));
  ASSERT_FALSE(locked);
  EXPECT_NE(locked.error().message.find(path), std::string::npos) << locked.error().message;
  EXPECT_NE(locked.error().message.find("database is locked"), std::string::npos)
      << locked.error().message;
  EXPECT_EQ(store->last_failure(), SQLITE_BUSY);  // a lock, which passes with time
  EXPECT_FALSE(store->settle("run", 0, std::span(&s, 1)));
  EXPECT_EQ(store->last_failure(), SQLITE_BUSY);
  EXPECT_TRUE(store->counts());  // readers are not blocked by a writer (WAL)
  sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(other);
  EXPECT_TRUE(store->append(std::span(&s, 1)));
  EXPECT_EQ(store->counts()->samples, 1);
}

TEST(MetricsStore, AFileThatIsNotSqliteIsAClearError) {
  TempDir dir;
  const std::string path = dir.file("garbage.db");
  {
    std::ofstream out(path, std::ios::binary);
    for (int i = 0; i < 8192; ++i) out.put(static_cast<char>((i * 7919) % 251));
  }
  for (bool read_only : {false, true}) {
    const auto store = MetricsStore::open(path, {.read_only = read_only});
    ASSERT_FALSE(store);
    EXPECT_NE(store.error().message.find(path), std::string::npos) << store.error().message;
    EXPECT_NE(store.error().message.find("file is not a database"), std::string::npos)
        << store.error().message;
  }
}

TEST(MetricsStore, AForeignOrNewerDatabaseIsRefused) {
  TempDir dir;
  const std::string foreign = dir.file("foreign.db");
  raw_exec(foreign, "CREATE TABLE t (x)");
  auto store = MetricsStore::open(foreign);
  ASSERT_FALSE(store);
  EXPECT_NE(store.error().message.find("not a dancerl metrics database"), std::string::npos)
      << store.error().message;
  EXPECT_EQ(raw_query(foreign, "PRAGMA journal_mode"), "delete");  // left as it was

  const std::string newer = dir.file("newer.db");
  ASSERT_TRUE(MetricsStore::open(newer));
  raw_exec(newer, "PRAGMA user_version = 7");
  store = MetricsStore::open(newer);
  ASSERT_FALSE(store);
  EXPECT_NE(store.error().message.find("schema version 7; this dancerl reads version 1"),
            std::string::npos)
      << store.error().message;
}

TEST(MetricsStore, DamagedPagesAreErrorsNotCrashes) {
  TempDir dir;
  const std::string path = dir.file("m.db");
  {
    auto store = MetricsStore::open(path);
    ASSERT_TRUE(store);
    std::vector<SampleRecord> batch;
    for (int i = 0; i < 300; ++i) batch.push_back(make_sample("run", i / 10, i, "h:1", 0.5));
    ASSERT_TRUE(store->append(batch));
  }  // closing checkpoints the WAL into the file
  {
    std::fstream file(path, std::ios::binary | std::ios::in | std::ios::out);
    file.seekp(4096);  // every page after the first (the schema) becomes noise
    for (int i = 0; i < 16 * 4096; ++i) file.put(static_cast<char>((i * 31) % 256));
  }
  auto store = MetricsStore::open(path);
  if (!store) {
    EXPECT_NE(store.error().message.find(path), std::string::npos) << store.error().message;
    return;
  }
  const auto samples = store->samples("run");
  ASSERT_FALSE(samples);
  EXPECT_NE(samples.error().message.find("malformed"), std::string::npos)
      << samples.error().message;
  EXPECT_NE(samples.error().message.find("damaged"), std::string::npos);
}

TEST(MetricsStore, ReadOnlyNeverCreatesOrWrites) {
  TempDir dir;
  const std::string missing = dir.file("missing.db");
  const auto absent = MetricsStore::open(missing, {.read_only = true});
  ASSERT_FALSE(absent);
  EXPECT_NE(absent.error().message.find(missing), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(missing));

  const std::string path = dir.file("m.db");
  ASSERT_TRUE(MetricsStore::open(path));
  auto store = MetricsStore::open(path, {.read_only = true});
  ASSERT_TRUE(store) << store.error().message;
  const auto s = store->put(RunRecord{"run", 1.0, {}});
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("readonly"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace dancerl::metrics_store

namespace dancerl::metrics_store {
namespace {

using testing::make_sample;
using testing::TempDir;

// settle(): a version's rows become exactly the learner's samples, whatever was seen before.
TEST(MetricsStoreSettle, AVersionHoldsExactlyTheLearnersSamples) {
  TempDir dir;
  auto store = MetricsStore::open(dir.file("m.db"));
  ASSERT_TRUE(store);
  const std::vector<SampleRecord> seen = {
      make_sample("run", 3, 0, "h:1", 0.5), make_sample("run", 3, 0, "h:2", 0.7),
      make_sample("run", 3, 1, "h:1", 0.6), make_sample("run", 4, 0, "h:1", 0.9)};
  ASSERT_TRUE(store->append(seen));
  // The learner used task 0 of h:2 (h:1's copy came second) and task 2, never seen here.
  const std::vector<SampleRecord> used = {make_sample("run", 3, 0, "h:2", 0.7),
                                          make_sample("run", 3, 2, "h:3", 0.2)};
  for (int replay = 0; replay < 2; ++replay) {
    ASSERT_TRUE(store->settle("run", 3, used)) << replay;
    const auto samples = store->samples("run");
    ASSERT_TRUE(samples);
    ASSERT_EQ(samples->size(), 3u);  // v3: (0, h:2), (2, h:3); v4 untouched
    EXPECT_EQ((*samples)[0].actor_id, "h:2");
    EXPECT_DOUBLE_EQ((*samples)[0].r_imit, 0.7);
    EXPECT_EQ((*samples)[1].task_id, 2);
    EXPECT_EQ((*samples)[1].metrics.size(), 2u);
    EXPECT_EQ((*samples)[2].version, 4);
    EXPECT_EQ(store->counts()->sample_metrics, 6) << "metrics of removed rows remain";
  }
  const SampleRecord other = make_sample("run", 5, 0, "h:1", 0.1);
  EXPECT_FALSE(store->settle("run", 3, std::span(&other, 1)));  // another version's sample
  EXPECT_EQ(store->last_failure(), SQLITE_OK);  // refused, not a failure of the file
}

// An iteration record is written whole or not at all: its run, its iteration row and the
// settling of its samples are one transaction, so a refused settle (here a sample of another
// version) leaves neither the iteration nor the run's params behind; a record without the
// accepted list keeps the version's live rows; one with it settles them.
TEST(MetricsStoreSettle, AnIterationRecordIsWrittenWholeOrNotAtAll) {
  TempDir dir;
  auto store = MetricsStore::open(dir.file("m.db"));
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->append(std::vector<SampleRecord>{make_sample("run", 3, 0, "h:1", 0.5),
                                                      make_sample("run", 3, 1, "h:1", 0.6)}));
  const RunRecord run{"run", 100.0, {{"lr", "0.001"}}};
  const IterationRecord it{"run", 3, 1, false, {{"loss", 0.5}}, {}, 1000.0};
  const SampleRecord other = make_sample("run", 5, 0, "h:1", 0.1);
  EXPECT_FALSE(store->put_iteration(run, it, std::span(&other, 1)));
  EXPECT_EQ(store->last_failure(), SQLITE_OK);  // refused, not a failure of the file
  EXPECT_TRUE(store->iterations("run")->empty());
  EXPECT_EQ(raw_query(dir.file("m.db"), "SELECT count(*) FROM params"), "0");
  EXPECT_EQ(store->samples("run")->size(), 2u);

  ASSERT_TRUE(store->put_iteration(run, it, std::nullopt));  // no accepted list
  EXPECT_EQ(store->iterations("run")->size(), 1u);
  EXPECT_EQ(store->samples("run")->size(), 2u);
  EXPECT_EQ(raw_query(dir.file("m.db"), "SELECT value FROM params WHERE key = 'lr'"), "0.001");

  const SampleRecord used = make_sample("run", 3, 1, "h:1", 0.6);
  ASSERT_TRUE(store->put_iteration(run, it, std::span(&used, 1)));
  const auto samples = store->samples("run");
  ASSERT_EQ(samples->size(), 1u);
  EXPECT_EQ((*samples)[0].task_id, 1);
  EXPECT_EQ(store->iterations("run")->size(), 1u);
}

// A file whose pages are damaged is refused when opened (PRAGMA quick_check), read-only too.
TEST(MetricsStoreSettle, ADamagedFileIsRefusedOnOpen) {
  TempDir dir;
  const std::string path = dir.file("m.db");
  {
    auto store = MetricsStore::open(path);
    ASSERT_TRUE(store);
    std::vector<SampleRecord> batch;
    for (int i = 0; i < 300; ++i) batch.push_back(make_sample("run", i / 10, i, "h:1", 0.5));
    ASSERT_TRUE(store->append(batch));
  }
  {
    std::fstream file(path, std::ios::binary | std::ios::in | std::ios::out);
    file.seekp(5 * 4096);  // pages of the samples' rows, past the schema
    for (int i = 0; i < 4 * 4096; ++i) file.put(static_cast<char>((i * 31) % 256));
  }
  for (bool read_only : {true, false}) {
    const auto store = MetricsStore::open(path, {.read_only = read_only});
    ASSERT_FALSE(store) << read_only;
    EXPECT_NE(store.error().message.find(path), std::string::npos) << store.error().message;
    EXPECT_NE(store.error().message.find("damaged"), std::string::npos) << store.error().message;
  }
}

}  // namespace
}  // namespace dancerl::metrics_store
