// MetricsStore's queries: runs, curves by metric name, evaluations, iterations, samples,
// actors, counts. The metric names are documented in store.hpp and README.md.

#include <algorithm>
#include <bit>
#include <map>

#include "storage/metrics_store/store_impl.hpp"

namespace dancerl::metrics_store {
namespace {

using sql::Connection;
using sql::Query;

// Runs `sql` with `args` bound in order and calls on_row(query) for every row.
template <class OnRow>
Status for_each_row(Connection& db, const std::string& sql_text, std::string_view what,
                    OnRow&& on_row, const auto&... args) {
  const auto statement = db.prepare(sql_text, what);
  if (!statement) return std::unexpected(statement.error());
  Query query(db, *statement, what);
  (query.arg(args), ...);
  while (true) {
    const auto row = query.step();
    if (!row) return std::unexpected(row.error());
    if (!*row) return {};
    on_row(query);
  }
}

// The per-sample values kept in columns of `samples`, by curve key.
constexpr std::string_view kSampleColumns[] = {"r_imit", "r_anti",         "r_policy",
                                               "failed", "sample_seconds", "score_seconds"};

bool is_sample_column(std::string_view key) {
  return std::ranges::find(kSampleColumns, key) != std::end(kSampleColumns);
}

enum class Source { kSample, kIteration, kEvaluation };

struct MetricName {
  Source source;
  std::string key;
};

Result<MetricName> parse_metric(std::string_view metric) {
  const auto dot = metric.find('.');
  MetricName name{Source::kSample, std::string(metric)};
  if (dot != std::string_view::npos) {
    const std::string_view prefix = metric.substr(0, dot);
    name.key = std::string(metric.substr(dot + 1));
    if (prefix == "iter")
      name.source = Source::kIteration;
    else if (prefix == "eval")
      name.source = Source::kEvaluation;
    else if (prefix == "sample")
      name.source = Source::kSample;
    else
      return fail("metric '" + std::string(metric) + "': unknown source '" + std::string(prefix) +
                  "' (use iter.<key>, eval.<key>, sample.<key> or a per-sample key)");
  }
  if (name.key.empty()) return fail("metric '" + std::string(metric) + "': empty metric name");
  return name;
}

// The SQL of one curve and its arguments after the run id (3 columns: version, value,
// count of non-NULL values summarized).
struct CurveSql {
  std::string sql;
  std::string key;  // bound after the run id, when `with_key`
  bool with_key = false;
  bool key_first = false;  // the key is bound before the run id
};

CurveSql curve_sql(const MetricName& name) {
  switch (name.source) {
    case Source::kSample:
      if (name.key == "count")
        return {
            "SELECT version, count(*), count(*) FROM samples WHERE run_id = ? AND accepted = "
            "1 GROUP BY version ORDER BY version"};
      if (name.key == "refused")
        return {
            "SELECT version, sum(accepted = 0), count(*) FROM samples WHERE run_id = ? "
            "GROUP BY version ORDER BY version"};
      if (is_sample_column(name.key))  // a whitelisted column name, never user text in SQL
        return {"SELECT version, avg(" + name.key + "), count(" + name.key +
                ") FROM samples WHERE run_id = ? AND accepted = 1 GROUP BY version ORDER BY "
                "version"};
      return {
          "SELECT s.version, avg(m.value), count(m.value) FROM samples s JOIN "
          "sample_metrics m ON m.sample_id = s.sample_id WHERE s.run_id = ? AND "
          "s.accepted = 1 AND m.key = ? GROUP BY s.version ORDER BY s.version",
          name.key, true};
    case Source::kIteration:
      if (name.key == "samples" || name.key == "skipped")
        return {"SELECT version, " + name.key +
                ", 1 FROM iterations WHERE run_id = ? ORDER BY version"};
      if (name.key == "dropped")
        return {
            "SELECT i.version, coalesce(sum(d.count), 0), 1 FROM iterations i LEFT JOIN "
            "dropped d ON d.run_id = i.run_id AND d.version = i.version WHERE i.run_id = ? "
            "GROUP BY i.version ORDER BY i.version"};
      if (name.key.starts_with("dropped."))
        return {
            "SELECT i.version, coalesce(d.count, 0), 1 FROM iterations i LEFT JOIN dropped "
            "d ON d.run_id = i.run_id AND d.version = i.version AND d.reason = ? WHERE "
            "i.run_id = ? ORDER BY i.version",
            name.key.substr(8), true, true};
      return {
          "SELECT version, value, value IS NOT NULL FROM metrics WHERE run_id = ? AND "
          "source = 'iter' AND key = ? ORDER BY version",
          name.key, true};
    case Source::kEvaluation:
      if (name.key == "samples")
        return {"SELECT version, samples, 1 FROM evaluations WHERE run_id = ? ORDER BY version"};
      return {
          "SELECT version, value, value IS NOT NULL FROM metrics WHERE run_id = ? AND "
          "source = 'eval' AND key = ? ORDER BY version",
          name.key, true};
  }
  return {};
}

Status read_names(Connection& db, const std::string& sql_text, std::string_view prefix,
                  std::string_view run_id, std::vector<std::string>& names) {
  return for_each_row(
      db, sql_text, "listing metric names",
      [&](const Query& q) { names.push_back(std::string(prefix) + q.text(0)); }, run_id);
}

}  // namespace

Status MetricsStore::read_together(const std::function<Status()>& read) const {
  return impl_->db->read_transaction(read, "reading " + path());
}

Result<std::vector<RunSummary>> MetricsStore::runs() const {
  Connection& db = *impl_->db;
  std::vector<RunSummary> runs;
  auto s = for_each_row(
      db,
      "SELECT r.run_id, r.started_unix_s, "
      "(SELECT count(*) FROM iterations WHERE run_id = r.run_id), "
      "max(coalesce((SELECT max(version) FROM iterations WHERE run_id = r.run_id), -1), "
      "coalesce((SELECT max(version) FROM samples WHERE run_id = r.run_id), -1), "
      "coalesce((SELECT max(version) FROM evaluations WHERE run_id = r.run_id), -1)), "
      "(SELECT count(*) FROM samples WHERE run_id = r.run_id), "
      "(SELECT count(*) FROM samples WHERE run_id = r.run_id AND accepted = 1), "
      "(SELECT count(*) FROM evaluations WHERE run_id = r.run_id), "
      "(SELECT count(*) FROM actors WHERE run_id = r.run_id) "
      "FROM runs r ORDER BY r.started_unix_s IS NULL, r.started_unix_s, r.run_id",
      "listing runs", [&](const Query& q) {
        RunSummary run;
        run.run.run_id = q.text(0);
        run.run.started_unix_s = q.real(1);
        run.iterations = q.int64(2);
        run.last_version = q.int64(3);
        run.samples = q.int64(4);
        run.accepted_samples = q.int64(5);
        run.evaluations = q.int64(6);
        run.actors = q.int64(7);
        runs.push_back(std::move(run));
      });
  if (!s) return std::unexpected(s.error());
  for (RunSummary& run : runs) {
    s = for_each_row(
        db, "SELECT key, value FROM params WHERE run_id = ? ORDER BY key", "reading params",
        [&](const Query& q) { run.run.params.emplace_back(q.text(0), q.text(1)); },
        std::string_view(run.run.run_id));
    if (!s) return std::unexpected(s.error());
  }
  return runs;
}

Result<std::vector<CurvePoint>> MetricsStore::curve(std::string_view metric,
                                                    std::string_view run_id) const {
  const auto name = parse_metric(metric);
  if (!name) return fail_file(path(), name.error().message);
  const CurveSql query = curve_sql(*name);
  std::vector<CurvePoint> points;
  const auto on_row = [&](const Query& q) {
    points.push_back(CurvePoint{q.int64(0), q.real(1), q.int64(2)});
  };
  const std::string what = "reading the curve of '" + std::string(metric) + "'";
  Status s;
  if (!query.with_key)
    s = for_each_row(*impl_->db, query.sql, what, on_row, run_id);
  else if (query.key_first)
    s = for_each_row(*impl_->db, query.sql, what, on_row, std::string_view(query.key), run_id);
  else
    s = for_each_row(*impl_->db, query.sql, what, on_row, run_id, std::string_view(query.key));
  if (!s) return std::unexpected(s.error());
  return points;
}

Result<std::vector<std::string>> MetricsStore::curve_names(std::string_view run_id) const {
  Connection& db = *impl_->db;
  const auto run_counts = counts(run_id);
  if (!run_counts) return std::unexpected(run_counts.error());
  std::vector<std::string> names;
  if (run_counts->samples > 0) names.push_back("sample.refused");
  if (run_counts->accepted_samples > 0) {
    names.push_back("sample.count");
    for (std::string_view column : kSampleColumns) names.push_back("sample." + std::string(column));
    if (auto s = read_names(db,
                            "SELECT DISTINCT m.key FROM sample_metrics m JOIN samples s ON "
                            "s.sample_id = m.sample_id WHERE s.run_id = ? AND s.accepted = 1",
                            "sample.", run_id, names);
        !s)
      return std::unexpected(s.error());
  }
  if (run_counts->iterations > 0) {
    names.insert(names.end(), {"iter.samples", "iter.skipped", "iter.dropped"});
    if (auto s = read_names(db, "SELECT DISTINCT reason FROM dropped WHERE run_id = ?",
                            "iter.dropped.", run_id, names);
        !s)
      return std::unexpected(s.error());
  }
  if (auto s =
          read_names(db, "SELECT DISTINCT key FROM metrics WHERE run_id = ? AND source = 'iter'",
                     "iter.", run_id, names);
      !s)
    return std::unexpected(s.error());
  if (run_counts->evaluations > 0) names.push_back("eval.samples");
  if (auto s =
          read_names(db, "SELECT DISTINCT key FROM metrics WHERE run_id = ? AND source = 'eval'",
                     "eval.", run_id, names);
      !s)
    return std::unexpected(s.error());
  std::ranges::sort(names);
  names.erase(std::unique(names.begin(), names.end()), names.end());
  return names;
}

Result<std::vector<EvaluationRecord>> MetricsStore::evaluations(std::string_view run_id) const {
  Connection& db = *impl_->db;
  std::vector<EvaluationRecord> evaluations;
  std::map<int64_t, size_t> by_version;
  auto s = for_each_row(
      db,
      "SELECT version, samples, finished_unix_s FROM evaluations WHERE run_id = ? "
      "ORDER BY version",
      "reading evaluations",
      [&](const Query& q) {
        EvaluationRecord e;
        e.run_id = std::string(run_id);
        e.version = q.int64(0);
        e.samples = q.int64(1);
        e.finished_unix_s = q.real(2);
        by_version[e.version] = evaluations.size();
        evaluations.push_back(std::move(e));
      },
      run_id);
  if (!s) return std::unexpected(s.error());
  s = for_each_row(
      db,
      "SELECT version, key, value FROM metrics WHERE run_id = ? AND source = 'eval' "
      "ORDER BY version, key",
      "reading evaluation metrics",
      [&](const Query& q) {
        if (const auto at = by_version.find(q.int64(0)); at != by_version.end())
          evaluations[at->second].metrics.emplace_back(q.text(1), q.real(2));
      },
      run_id);
  if (!s) return std::unexpected(s.error());
  return evaluations;
}

Result<std::vector<IterationRecord>> MetricsStore::iterations(std::string_view run_id) const {
  Connection& db = *impl_->db;
  std::vector<IterationRecord> iterations;
  std::map<int64_t, size_t> by_version;
  auto s = for_each_row(
      db,
      "SELECT version, samples, skipped, finished_unix_s FROM iterations WHERE run_id = ? "
      "ORDER BY version",
      "reading iterations",
      [&](const Query& q) {
        IterationRecord it;
        it.run_id = std::string(run_id);
        it.version = q.int64(0);
        it.samples = q.int64(1);
        it.skipped = q.int64(2) != 0;
        it.finished_unix_s = q.real(3);
        by_version[it.version] = iterations.size();
        iterations.push_back(std::move(it));
      },
      run_id);
  if (!s) return std::unexpected(s.error());
  s = for_each_row(
      db,
      "SELECT version, key, value FROM metrics WHERE run_id = ? AND source = 'iter' "
      "ORDER BY version, key",
      "reading iteration metrics",
      [&](const Query& q) {
        if (const auto at = by_version.find(q.int64(0)); at != by_version.end())
          iterations[at->second].metrics.emplace_back(q.text(1), q.real(2));
      },
      run_id);
  if (!s) return std::unexpected(s.error());
  s = for_each_row(
      db, "SELECT version, reason, count FROM dropped WHERE run_id = ? ORDER BY version, reason",
      "reading dropped counts",
      [&](const Query& q) {
        if (const auto at = by_version.find(q.int64(0)); at != by_version.end())
          iterations[at->second].dropped.emplace_back(q.text(1), q.int64(2));
      },
      run_id);
  if (!s) return std::unexpected(s.error());
  return iterations;
}

Result<std::vector<SampleRecord>> MetricsStore::samples(std::string_view run_id) const {
  Connection& db = *impl_->db;
  std::vector<SampleRecord> samples;
  std::map<int64_t, size_t> by_id;
  auto s = for_each_row(
      db,
      "SELECT sample_id, version, task_id, actor_id, track_id, start_frame, seed, accepted, "
      "refusal, failed, r_imit, r_anti, r_policy, sample_seconds, score_seconds, "
      "received_unix_s FROM samples WHERE run_id = ? ORDER BY version, task_id, actor_id",
      "reading samples",
      [&](const Query& q) {
        SampleRecord r;
        r.run_id = std::string(run_id);
        r.version = q.int64(1);
        r.task_id = q.int64(2);
        r.actor_id = q.text(3);
        r.track_id = q.text(4);
        r.start_frame = q.int64(5);
        r.seed = std::bit_cast<uint64_t>(q.int64(6));
        r.accepted = q.int64(7) != 0;
        r.refusal = q.text(8);
        r.failed = q.int64(9) != 0;
        r.r_imit = q.real(10);
        r.r_anti = q.real(11);
        r.r_policy = q.real(12);
        r.sample_seconds = q.real(13);
        r.score_seconds = q.real(14);
        r.received_unix_s = q.real(15);
        by_id[q.int64(0)] = samples.size();
        samples.push_back(std::move(r));
      },
      run_id);
  if (!s) return std::unexpected(s.error());
  s = for_each_row(
      db,
      "SELECT m.sample_id, m.key, m.value FROM sample_metrics m JOIN samples s ON s.sample_id = "
      "m.sample_id WHERE s.run_id = ? ORDER BY m.sample_id, m.key",
      "reading sample metrics",
      [&](const Query& q) {
        if (const auto at = by_id.find(q.int64(0)); at != by_id.end())
          samples[at->second].metrics.emplace_back(q.text(1), q.real(2));
      },
      run_id);
  if (!s) return std::unexpected(s.error());
  return samples;
}

Result<std::vector<ActorRecord>> MetricsStore::actors(std::string_view run_id) const {
  std::vector<ActorRecord> actors;
  auto s = for_each_row(
      *impl_->db,
      "SELECT actor_id, role, host, first_seen_unix_s, last_seen_unix_s, samples FROM actors "
      "WHERE run_id = ? ORDER BY actor_id",
      "reading actors",
      [&](const Query& q) {
        actors.push_back(ActorRecord{std::string(run_id), q.text(0), q.text(1), q.text(2),
                                     q.real(3), q.real(4), q.int64(5)});
      },
      run_id);
  if (!s) return std::unexpected(s.error());
  return actors;
}

Result<Counts> MetricsStore::counts(std::string_view run_id) const {
  Counts counts;
  const auto on_row = [&](const Query& q) {
    counts =
        Counts{q.int64(0), q.int64(1), q.int64(2), q.int64(3), q.int64(4), q.int64(5), q.int64(6)};
  };
  Status s;
  if (run_id.empty())
    s = for_each_row(*impl_->db,
                     "SELECT (SELECT count(*) FROM runs), (SELECT count(*) FROM samples), "
                     "(SELECT count(*) FROM samples WHERE accepted = 1), "
                     "(SELECT count(*) FROM sample_metrics), (SELECT count(*) FROM iterations), "
                     "(SELECT count(*) FROM evaluations), (SELECT count(*) FROM actors)",
                     "counting rows", on_row);
  else
    s = for_each_row(
        *impl_->db,
        "SELECT (SELECT count(*) FROM runs WHERE run_id = ?1), "
        "(SELECT count(*) FROM samples WHERE run_id = ?1), "
        "(SELECT count(*) FROM samples WHERE run_id = ?1 AND accepted = 1), "
        "(SELECT count(*) FROM sample_metrics m JOIN samples s ON s.sample_id = m.sample_id "
        "WHERE s.run_id = ?1), (SELECT count(*) FROM iterations WHERE run_id = ?1), "
        "(SELECT count(*) FROM evaluations WHERE run_id = ?1), "
        "(SELECT count(*) FROM actors WHERE run_id = ?1)",
        "counting rows", on_row, run_id);
  if (!s) return std::unexpected(s.error());
  return counts;
}

}  // namespace dancerl::metrics_store
