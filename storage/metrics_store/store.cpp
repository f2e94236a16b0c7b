// MetricsStore: opening (schema creation and checks) and the writes. Queries are in
// store_queries.cpp; the schema is in schema.hpp and README.md.

#include <bit>
#include <cstdio>
#include <map>
#include <set>

#include "storage/metrics_store/schema.hpp"
#include "storage/metrics_store/store_impl.hpp"

namespace dancerl::metrics_store {
namespace {

using sql::Connection;
using sql::Query;

// One integer from a PRAGMA or a SELECT of one value.
Result<int64_t> read_int(Connection& db, const std::string& sql, std::string_view what) {
  const auto statement = db.prepare(sql, what);
  if (!statement) return std::unexpected(statement.error());
  Query query(db, *statement, what);
  const auto row = query.step();
  if (!row) return std::unexpected(row.error());
  if (!*row) return fail_file(db.path(), std::string(what) + ": no result");
  return query.int64(0);
}

Result<std::string> read_text(Connection& db, const std::string& sql, std::string_view what) {
  const auto statement = db.prepare(sql, what);
  if (!statement) return std::unexpected(statement.error());
  Query query(db, *statement, what);
  const auto row = query.step();
  if (!row) return std::unexpected(row.error());
  if (!*row) return fail_file(db.path(), std::string(what) + ": no result");
  return query.text(0);
}

std::string hex(int64_t value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%08llx", static_cast<unsigned long long>(value));
  return buf;
}

// Creates the schema in an empty file (re-checked inside the transaction: two processes
// may race to create it).
Status create_schema(Connection& db) {
  return db.transaction(
      [&]() -> Status {
        const auto tables =
            read_int(db, "SELECT count(*) FROM sqlite_schema", "reading the schema");
        if (!tables) return std::unexpected(tables.error());
        if (*tables != 0) return {};
        if (auto s = db.exec(kSchemaSql, "creating the schema"); !s) return s;
        const std::string pragmas = "PRAGMA application_id = " + std::to_string(kApplicationId) +
                                    "; PRAGMA user_version = " + std::to_string(kSchemaVersion);
        return db.exec(pragmas.c_str(), "setting the schema version");
      },
      "creating the schema");
}

Status configure(Connection& db, bool read_only) {
  if (auto s = db.exec("PRAGMA foreign_keys = ON", "enabling foreign keys"); !s) return s;
  if (read_only) return {};
  const auto mode = read_text(db, "PRAGMA journal_mode = WAL", "setting WAL journal mode");
  if (!mode) return std::unexpected(mode.error());
  if (*mode != "wal" && *mode != "memory")
    return fail_file(db.path(), "cannot use WAL journal mode (got '" + *mode +
                                    "'; is it on a network file system?)");
  return db.exec("PRAGMA synchronous = NORMAL", "setting synchronous = NORMAL");
}

// Refuses a file that is not ours or not of our schema version; creates the schema in an
// empty writable file.
Status check_schema(Connection& db, bool read_only) {
  // The first read of a file that is not SQLite fails here with "file is not a database".
  auto tables = read_int(db, "SELECT count(*) FROM sqlite_schema", "reading the schema");
  if (!tables) return std::unexpected(tables.error());
  auto application = read_int(db, "PRAGMA application_id", "reading the application id");
  if (!application) return std::unexpected(application.error());
  if (*tables == 0 && *application == 0) {
    if (read_only) return fail_file(db.path(), "empty file: no metrics recorded in it yet");
    // WAL before the tables: creating them then needs no fsync of a rollback journal.
    if (auto s = configure(db, false); !s) return s;
    if (auto s = create_schema(db); !s) return s;
    application = read_int(db, "PRAGMA application_id", "reading the application id");
    if (!application) return std::unexpected(application.error());
  }
  if (*application != kApplicationId)
    return fail_file(db.path(), "not a dancerl metrics database (a SQLite file with " +
                                    std::to_string(*tables) + " tables and application_id " +
                                    hex(*application) + ", expected " + hex(kApplicationId) + ")");
  const auto version = read_int(db, "PRAGMA user_version", "reading the schema version");
  if (!version) return std::unexpected(version.error());
  if (*version != kSchemaVersion)
    return fail_file(db.path(), "metrics schema version " + std::to_string(*version) +
                                    "; this dancerl reads version " +
                                    std::to_string(kSchemaVersion));
  // A damaged file can still answer the reads above and serve wrong rows later.
  const auto check = read_text(db, "PRAGMA quick_check(1)", "checking the file");
  if (!check) return std::unexpected(check.error());
  if (*check != "ok")
    return fail_file(db.path(), "damaged metrics database (quick_check: " + *check +
                                    "): restore it or start a new database");
  return {};
}

Status check_id(std::string_view value, std::string_view field, std::string_view record) {
  if (value.empty()) return fail(std::string(record) + ": empty " + std::string(field));
  return {};
}

Status check_keys(const NamedValues& values, std::string_view record) {
  std::set<std::string_view> seen;
  for (const auto& [key, value] : values) {
    if (key.empty()) return fail(std::string(record) + ": a metric with an empty name");
    if (!seen.insert(key).second)
      return fail(std::string(record) + ": metric '" + key + "' given twice");
  }
  return {};
}

Status check_sample(const SampleRecord& s, std::string_view record) {
  if (auto c = check_id(s.run_id, "run_id", record); !c) return c;
  if (auto c = check_id(s.actor_id, "actor_id", record); !c) return c;
  return check_keys(s.metrics, record);
}

// A run row for every run id a record mentions, so foreign keys hold and runs() lists it.
Status ensure_run(Connection& db, std::string_view run_id) {
  const auto statement = db.prepare(
      "INSERT INTO runs (run_id) VALUES (?) ON CONFLICT (run_id) DO NOTHING", "adding a run");
  if (!statement) return std::unexpected(statement.error());
  return Query(db, *statement, "adding a run").arg(run_id).run();
}

Status run_sql(Connection& db, const std::string& sql_text, std::string_view what,
               const auto&... args) {
  const auto statement = db.prepare(sql_text, what);
  if (!statement) return std::unexpected(statement.error());
  Query query(db, *statement, what);
  (query.arg(args), ...);
  return query.run();
}

// Replaces the metrics of (run, source, version) by `values`.
Status put_metrics(Connection& db, std::string_view run_id, std::string_view source,
                   int64_t version, const NamedValues& values, double timestamp_unix_s) {
  if (auto s = run_sql(db, "DELETE FROM metrics WHERE run_id = ? AND source = ? AND version = ?",
                       "replacing metrics", run_id, source, version);
      !s)
    return s;
  for (const auto& [key, value] : values)
    if (auto s = run_sql(db,
                         "INSERT INTO metrics (run_id, source, key, version, value, "
                         "timestamp_unix_s) VALUES (?, ?, ?, ?, ?, ?)",
                         "writing a metric", run_id, source, std::string_view(key), version, value,
                         timestamp_unix_s);
        !s)
      return s;
  return {};
}

// One sample row and its metrics; a stored key is left as it is (the first copy wins).
// Adds the sample unless its key is stored already; true when it was added.
Result<bool> insert_sample(Connection& db, const SampleRecord& s) {
  if (auto e = ensure_run(db, s.run_id); !e) return std::unexpected(e.error());
  const auto insert = db.prepare(
      "INSERT INTO samples (run_id, version, task_id, actor_id, track_id, start_frame, "
      "seed, accepted, refusal, failed, r_imit, r_anti, r_policy, sample_seconds, "
      "score_seconds, received_unix_s) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, "
      "?, ?) ON CONFLICT (run_id, version, task_id, actor_id) DO NOTHING",
      "writing a sample");
  if (!insert) return std::unexpected(insert.error());
  Query query(db, *insert, "writing a sample");
  query.arg(s.run_id).arg(s.version).arg(s.task_id).arg(s.actor_id).arg(s.track_id);
  query.arg(s.start_frame).arg(std::bit_cast<int64_t>(s.seed)).arg(s.accepted);
  query.arg(s.refusal).arg(s.failed).arg(s.r_imit).arg(s.r_anti).arg(s.r_policy);
  query.arg(s.sample_seconds).arg(s.score_seconds).arg(s.received_unix_s);
  if (auto r = query.run(); !r) return std::unexpected(r.error());
  if (query.changes() == 0) return false;  // a replay: the first copy stays
  const int64_t sample_id = sqlite3_last_insert_rowid(db.handle());
  for (const auto& [key, value] : s.metrics)
    if (auto r = run_sql(db, "INSERT INTO sample_metrics (sample_id, key, value) VALUES (?, ?, ?)",
                         "writing a sample metric", sample_id, std::string_view(key), value);
        !r)
      return std::unexpected(r.error());
  return true;
}

// Rows added (+) or removed (-) per (run, actor), for the actors' `samples` column.
using ActorDeltas = std::map<std::pair<std::string, std::string>, int64_t>;

// Moves each actor's `samples` by its delta (an actor without a row yet gets its count when its
// row is first written, upsert()).
Status apply_actor_deltas(Connection& db, const ActorDeltas& deltas) {
  for (const auto& [key, delta] : deltas)
    if (delta != 0)
      if (auto r = run_sql(db,
                           "UPDATE actors SET samples = samples + ? WHERE run_id = ? AND actor_id = ?",
                           "counting an actor's samples", delta, std::string_view(key.first),
                           std::string_view(key.second));
          !r)
        return r;
  return {};
}

}  // namespace

Status check_sample(const SampleRecord& sample) {
  return check_sample(sample, "sample");
}

MetricsStore::MetricsStore(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MetricsStore::MetricsStore(MetricsStore&&) noexcept = default;
MetricsStore& MetricsStore::operator=(MetricsStore&&) noexcept = default;
MetricsStore::~MetricsStore() = default;

const std::string& MetricsStore::path() const {
  return impl_->db->path();
}

int MetricsStore::last_failure() const {
  return impl_->db->last_failure();
}

Result<MetricsStore> MetricsStore::open(const std::string& path, const OpenOptions& options) {
  if (path.empty()) return fail("metrics database: empty path");
  if (options.busy_timeout_ms < 0)
    return fail_file(path, "negative busy timeout " + std::to_string(options.busy_timeout_ms));
  auto db = Connection::open(path, options.read_only, options.busy_timeout_ms);
  if (!db) return std::unexpected(db.error());
  if (auto s = check_schema(**db, options.read_only); !s) return std::unexpected(s.error());
  if (auto s = configure(**db, options.read_only); !s) return std::unexpected(s.error());
  auto impl = std::make_unique<Impl>();
  impl->db = std::move(*db);
  impl->options = options;
  return MetricsStore(std::move(impl));
}

Status MetricsStore::append(std::span<const SampleRecord> samples) {
  impl_->db->forget_failure();
  for (size_t i = 0; i < samples.size(); ++i)
    if (auto c = check_sample(samples[i], "sample " + std::to_string(i) + " of the batch"); !c)
      return fail_file(path(), "refused a batch of " + std::to_string(samples.size()) +
                                   " samples: " + c.error().message);
  if (samples.empty()) return {};
  Connection& db = *impl_->db;
  return db.transaction(
      [&]() -> Status {
        ActorDeltas added;
        for (const SampleRecord& s : samples) {
          const auto inserted = insert_sample(db, s);
          if (!inserted) return std::unexpected(inserted.error());
          if (*inserted) ++added[{s.run_id, s.actor_id}];
        }
        return apply_actor_deltas(db, added);
      },
      "writing " + std::to_string(samples.size()) + " samples");
}

Status MetricsStore::settle(std::string_view run_id, int64_t version,
                            std::span<const SampleRecord> accepted) {
  impl_->db->forget_failure();
  const std::string record =
      "the samples of version " + std::to_string(version) + " of '" + std::string(run_id) + "'";
  std::set<std::pair<int64_t, std::string>> keep;
  for (size_t i = 0; i < accepted.size(); ++i) {
    const SampleRecord& s = accepted[i];
    if (auto c = check_sample(s, "sample " + std::to_string(i) + " of " + record); !c)
      return fail_file(path(), c.error().message);
    if (s.run_id != run_id || s.version != version)
      return fail_file(path(), record + ": sample " + std::to_string(i) + " is of another version");
    keep.emplace(s.task_id, s.actor_id);
  }
  Connection& db = *impl_->db;
  return db.transaction(
      [&]() -> Status {
        if (auto e = ensure_run(db, run_id); !e) return e;
        ActorDeltas deltas;
        for (const SampleRecord& s : accepted) {
          const auto inserted = insert_sample(db, s);
          if (!inserted) return std::unexpected(inserted.error());
          if (*inserted) ++deltas[{s.run_id, s.actor_id}];
        }
        const auto rows = db.prepare(
            "SELECT sample_id, task_id, actor_id FROM samples WHERE run_id = ? AND version = ?",
            "reading a version's samples");
        if (!rows) return std::unexpected(rows.error());
        std::vector<int64_t> others;
        {
          Query query(db, *rows, "reading a version's samples");
          query.arg(run_id).arg(version);
          while (true) {
            const auto row = query.step();
            if (!row) return std::unexpected(row.error());
            if (!*row) break;
            if (!keep.count({query.int64(1), query.text(2)})) {
              others.push_back(query.int64(0));
              --deltas[{std::string(run_id), query.text(2)}];
            }
          }
        }
        for (const int64_t id : others) {
          if (auto e = run_sql(db, "DELETE FROM sample_metrics WHERE sample_id = ?",
                               "removing a sample's metrics", id);
              !e)
            return e;
          if (auto e =
                  run_sql(db, "DELETE FROM samples WHERE sample_id = ?", "removing a sample", id);
              !e)
            return e;
        }
        return apply_actor_deltas(db, deltas);
      },
      "writing " + record);
}

Status MetricsStore::put(const RunRecord& run) {
  impl_->db->forget_failure();
  if (auto c = check_id(run.run_id, "run_id", "run record"); !c)
    return fail_file(path(), c.error().message);
  std::set<std::string_view> seen;
  for (const auto& [key, value] : run.params)
    if (key.empty() || !seen.insert(key).second)
      return fail_file(path(), "run record '" + run.run_id + "': param '" + key +
                                   (key.empty() ? "' has an empty name" : "' given twice"));
  Connection& db = *impl_->db;
  return db.transaction(
      [&]() -> Status {
        if (auto s = run_sql(db,
                             "INSERT INTO runs (run_id, started_unix_s) VALUES (?, ?) "
                             "ON CONFLICT (run_id) DO UPDATE SET started_unix_s = "
                             "coalesce(min(started_unix_s, excluded.started_unix_s), "
                             "excluded.started_unix_s)",
                             "writing a run", std::string_view(run.run_id), run.started_unix_s);
            !s)
          return s;
        for (const auto& [key, value] : run.params)
          if (auto s = run_sql(db,
                               "INSERT INTO params (run_id, key, value) VALUES (?, ?, ?) "
                               "ON CONFLICT (run_id, key) DO UPDATE SET value = excluded.value",
                               "writing a param", std::string_view(run.run_id),
                               std::string_view(key), std::string_view(value));
              !s)
            return s;
        return {};
      },
      "writing run '" + run.run_id + "'");
}

Status MetricsStore::put(const IterationRecord& it) {
  impl_->db->forget_failure();
  const std::string record = "iteration " + std::to_string(it.version) + " of '" + it.run_id + "'";
  if (auto c = check_id(it.run_id, "run_id", record); !c)
    return fail_file(path(), c.error().message);
  if (auto c = check_keys(it.metrics, record); !c) return fail_file(path(), c.error().message);
  std::set<std::string_view> reasons;
  for (const auto& [reason, count] : it.dropped)
    if (reason.empty() || !reasons.insert(reason).second)
      return fail_file(path(), record + ": dropped reason '" + reason +
                                   (reason.empty() ? "' is empty" : "' given twice"));
  Connection& db = *impl_->db;
  return db.transaction(
      [&]() -> Status {
        const std::string_view run_id = it.run_id;
        if (auto s = ensure_run(db, run_id); !s) return s;
        if (auto s = run_sql(db,
                             "INSERT INTO iterations (run_id, version, samples, skipped, "
                             "finished_unix_s) VALUES (?, ?, ?, ?, ?) ON CONFLICT (run_id, "
                             "version) DO UPDATE SET samples = excluded.samples, skipped = "
                             "excluded.skipped, finished_unix_s = excluded.finished_unix_s",
                             "writing an iteration", run_id, it.version, it.samples, it.skipped,
                             it.finished_unix_s);
            !s)
          return s;
        if (auto s = put_metrics(db, run_id, "iter", it.version, it.metrics, it.finished_unix_s);
            !s)
          return s;
        if (auto s = run_sql(db, "DELETE FROM dropped WHERE run_id = ? AND version = ?",
                             "replacing dropped counts", run_id, it.version);
            !s)
          return s;
        for (const auto& [reason, count] : it.dropped)
          if (auto s = run_sql(db,
                               "INSERT INTO dropped (run_id, version, reason, count) "
                               "VALUES (?, ?, ?, ?)",
                               "writing a dropped count", run_id, it.version,
                               std::string_view(reason), count);
              !s)
            return s;
        return {};
      },
      "writing " + record);
}

Status MetricsStore::put_iteration(const RunRecord& run, const IterationRecord& it,
                                   std::optional<std::span<const SampleRecord>> accepted) {
  impl_->db->forget_failure();
  return impl_->db->transaction(
      [&]() -> Status {
        if (auto s = put(run); !s) return s;
        if (auto s = put(it); !s) return s;
        if (accepted)
          if (auto s = settle(it.run_id, it.version, *accepted); !s) return s;
        return {};
      },
      "writing iteration " + std::to_string(it.version) + " of '" + it.run_id + "'");
}

Status MetricsStore::put(const EvaluationRecord& ev) {
  impl_->db->forget_failure();
  const std::string record = "evaluation " + std::to_string(ev.version) + " of '" + ev.run_id + "'";
  if (auto c = check_id(ev.run_id, "run_id", record); !c)
    return fail_file(path(), c.error().message);
  if (auto c = check_keys(ev.metrics, record); !c) return fail_file(path(), c.error().message);
  Connection& db = *impl_->db;
  return db.transaction(
      [&]() -> Status {
        const std::string_view run_id = ev.run_id;
        if (auto s = ensure_run(db, run_id); !s) return s;
        if (auto s = run_sql(db,
                             "INSERT INTO evaluations (run_id, version, samples, "
                             "finished_unix_s) VALUES (?, ?, ?, ?) ON CONFLICT (run_id, version) "
                             "DO UPDATE SET samples = excluded.samples, finished_unix_s = "
                             "excluded.finished_unix_s",
                             "writing an evaluation", run_id, ev.version, ev.samples,
                             ev.finished_unix_s);
            !s)
          return s;
        return put_metrics(db, run_id, "eval", ev.version, ev.metrics, ev.finished_unix_s);
      },
      "writing " + record);
}

Status MetricsStore::upsert(const ActorRecord& a) {
  impl_->db->forget_failure();
  const std::string record = "actor '" + a.actor_id + "' of '" + a.run_id + "'";
  if (auto c = check_id(a.run_id, "run_id", record); !c)
    return fail_file(path(), c.error().message);
  if (auto c = check_id(a.actor_id, "actor_id", record); !c)
    return fail_file(path(), c.error().message);
  Connection& db = *impl_->db;
  return db.transaction(
      [&]() -> Status {
        if (auto s = ensure_run(db, a.run_id); !s) return s;
        return run_sql(
            db,
            "INSERT INTO actors (run_id, actor_id, role, host, first_seen_unix_s, "
            "last_seen_unix_s, samples) VALUES (?1, ?2, ?3, ?4, ?5, ?6, (SELECT count(*) FROM "
            "samples WHERE run_id = ?1 AND actor_id = ?2)) ON CONFLICT (run_id, "
            "actor_id) DO UPDATE SET role = excluded.role, host = excluded.host, "
            "first_seen_unix_s = coalesce(min(first_seen_unix_s, excluded.first_seen_unix_s), "
            "excluded.first_seen_unix_s), last_seen_unix_s = "
            "coalesce(max(last_seen_unix_s, excluded.last_seen_unix_s), "
            "excluded.last_seen_unix_s)",
            "writing an actor", std::string_view(a.run_id), std::string_view(a.actor_id),
            std::string_view(a.role), std::string_view(a.host), a.first_seen_unix_s,
            a.last_seen_unix_s);
      },
      "writing " + record);
}

}  // namespace dancerl::metrics_store
