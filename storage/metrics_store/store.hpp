#pragma once
// MetricsStore: the evaluator's SQLite archive of runs, samples, iterations, evaluations
// and the processes seen, and the queries that `dancerl query` / `dancerl plot` print.
// The schema (MLflow's runs / params / metrics layout plus samples and actors tables) is
// documented in storage/metrics_store/README.md; it is readable with the sqlite3 shell.
//
// Writes are transactions (a failed call leaves nothing behind) and are idempotent on the
// unique keys of records.hpp, so a replayed DDS message never makes a second row. The file
// is in WAL mode: readers (another process running `dancerl query`) never block the
// writer, and never see half a batch. Nothing here throws; a locked, missing or corrupt
// file is an Error naming the file and what went wrong.
//
// One MetricsStore is one SQLite connection, used by one thread at a time. Several
// processes may open the same file; the evaluator is meant to be its only writer.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/error.hpp"
#include "storage/metrics_store/records.hpp"

namespace dancerl::metrics_store {

// PRAGMA user_version of the files this code writes; a file of another version is refused.
inline constexpr int kSchemaVersion = 1;
// PRAGMA application_id of our files ("dncr"), so a foreign SQLite file is refused.
inline constexpr int kApplicationId = 0x646e6372;

struct OpenOptions {
  bool read_only = false;      // queries only: never creates, migrates or writes the file
  int busy_timeout_ms = 5000;  // how long to wait for another connection's lock
};

// One row of a metric curve: the value at one weights version.
struct CurvePoint {
  int64_t version = 0;
  double value = 0;   // NaN when every value at this version was NaN (stored as NULL)
  int64_t count = 0;  // how many values it summarizes (samples averaged; 1 otherwise)
};

// A run and how far it got.
struct RunSummary {
  RunRecord run;              // started_unix_s is NaN until the run record arrives
  int64_t iterations = 0;     // iteration rows
  int64_t last_version = -1;  // newest version with any row (-1: none)
  int64_t samples = 0;        // sample rows, accepted or not
  int64_t accepted_samples = 0;
  int64_t evaluations = 0;
  int64_t actors = 0;  // processes seen
};

// Row counts, of one run or of the whole file.
struct Counts {
  int64_t runs = 0, samples = 0, accepted_samples = 0, sample_metrics = 0, iterations = 0,
          evaluations = 0, actors = 0;
};

// What append() refuses in a sample: an empty run_id or actor_id, a metric with an empty
// name or given twice. The evaluator can call it to drop one bad record before batching.
Status check_sample(const SampleRecord& sample);

class MetricsStore {
 public:
  // Opens (and unless read-only, creates) the database at `path`: creates the schema in an
  // empty file, refuses a file of another schema version or another application or one
  // that PRAGMA quick_check finds damaged, and sets
  // WAL journal mode, synchronous=NORMAL (a power cut may lose the last commits, never
  // corrupt the file), foreign keys and the busy timeout.
  static Result<MetricsStore> open(const std::string& path, const OpenOptions& options = {});

  MetricsStore(MetricsStore&&) noexcept;
  MetricsStore& operator=(MetricsStore&&) noexcept;
  ~MetricsStore();

  // --- writes (each one transaction) ---

  // All samples in one transaction. The key (run_id, version, task_id, actor_id) already
  // stored: the sample is skipped (the first copy wins). Records are checked first (empty
  // ids, empty or repeated metric keys): one bad record refuses the whole batch and its
  // error names the record's index.
  Status append(std::span<const SampleRecord> samples);
  // The samples the learner used for the update of `version` (its iteration record's
  // accepted samples): each is added unless its key is stored already, and every other
  // sample row of (run_id, version) is removed, so a version holds exactly the learner's
  // samples, one per task, whatever the evaluator had seen of the trajectories (missed ones,
  // copies from a second actor, the work of a redone version). One transaction.
  Status settle(std::string_view run_id, int64_t version, std::span<const SampleRecord> accepted);
  // The run and its params. The run's start time is the earliest one seen; params are
  // updated to the newest values (a resumed run may change them).
  Status put(const RunRecord& run);
  // Key (run_id, version): a newer record replaces the older one with its metrics and
  // dropped counts (a learner resumed from an older checkpoint redoes versions; a replay is
  // identical and changes nothing).
  Status put(const IterationRecord& iteration);
  // A learner's iteration record as one transaction: put(run), put(iteration) and, where the
  // record carries the samples the learner used (`accepted`; nullopt: a record without that
  // list, whose version's rows then stay as they are), settle(). Nothing is written unless all
  // of it is: a version is never left with its iteration row but unsettled samples.
  Status put_iteration(const RunRecord& run, const IterationRecord& iteration,
                       std::optional<std::span<const SampleRecord>> accepted);
  // Key (run_id, version): replaced as for iterations.
  Status put(const EvaluationRecord& evaluation);
  // Key (run_id, actor_id): role and host are the newest; first_seen is the earliest,
  // last_seen the largest seen (a replayed, older heartbeat never goes back). samples is not
  // read: the store keeps it at the actor's rows in `samples` (counted when the row is first
  // written, then moved by every append() and settle() that adds or removes one of its rows),
  // so it is the same whoever archived them and after any restart.
  Status upsert(const ActorRecord& actor);

  // --- queries ---

  // Runs `read` (which makes any of the queries below) inside one read transaction, so that a
  // report reading several tables sees one state of the file: what a writer commits meanwhile
  // shows in the next call only. What `read` returns is returned.
  Status read_together(const std::function<Status()>& read) const;

  // Every run in the file (with any row), oldest first.
  Result<std::vector<RunSummary>> runs() const;
  // (version, value) rows of a metric, ascending version. Names (README.md):
  //   iter.<key>       an iteration metric ("iter.loss"); also iter.samples, iter.skipped,
  //                    iter.dropped (all reasons) and iter.dropped.<reason>
  //   eval.<key>       an evaluation metric ("eval.penetration_rate"); also eval.samples
  //   sample.<key>     the per-version mean over accepted samples: r_imit, r_anti,
  //                    r_policy, failed (the fraction that fell), sample_seconds,
  //                    score_seconds or a per-sample metric ("sample.pfc"); also
  //                    sample.count (accepted) and sample.refused (count)
  //   <key>            without a prefix: sample.<key> ("r_imit")
  // An unknown prefix or an empty key is an error; a metric with no rows is an empty curve.
  Result<std::vector<CurvePoint>> curve(std::string_view metric, std::string_view run_id) const;
  // The curve names that have rows in `run_id`, sorted.
  Result<std::vector<std::string>> curve_names(std::string_view run_id) const;
  // Ascending version; metrics sorted by key.
  Result<std::vector<EvaluationRecord>> evaluations(std::string_view run_id) const;
  Result<std::vector<IterationRecord>> iterations(std::string_view run_id) const;
  // Ordered by (version, task_id, actor_id); metrics sorted by key.
  Result<std::vector<SampleRecord>> samples(std::string_view run_id) const;
  Result<std::vector<ActorRecord>> actors(std::string_view run_id) const;
  // Of one run, or of the whole file when run_id is empty.
  Result<Counts> counts(std::string_view run_id = {}) const;

  const std::string& path() const;
  // SQLite's primary result code of the last failed write (SQLITE_OK when it failed for
  // another reason, e.g. a refused record): SQLITE_BUSY and SQLITE_LOCKED pass with time.
  int last_failure() const;

 private:
  struct Impl;
  explicit MetricsStore(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace dancerl::metrics_store
