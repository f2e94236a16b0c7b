#pragma once
// The SQL schema of the metrics database, version kSchemaVersion (store.hpp). Documented,
// table by table, in storage/metrics_store/README.md: change both together, and bump the version.

namespace dancerl::metrics_store {

inline constexpr const char* kSchemaSql = R"sql(
CREATE TABLE runs (
  run_id          TEXT PRIMARY KEY NOT NULL,
  started_unix_s  REAL                    -- NULL until the run record arrives
);
CREATE TABLE params (
  run_id  TEXT NOT NULL REFERENCES runs(run_id),
  key     TEXT NOT NULL,
  value   TEXT NOT NULL,
  PRIMARY KEY (run_id, key)
) WITHOUT ROWID;
CREATE TABLE iterations (
  run_id           TEXT NOT NULL REFERENCES runs(run_id),
  version          INTEGER NOT NULL,      -- the update made from samples of this version
  samples          INTEGER NOT NULL,
  skipped          INTEGER NOT NULL,      -- 1: non-finite update, weights kept
  finished_unix_s  REAL,
  PRIMARY KEY (run_id, version)
) WITHOUT ROWID;
CREATE TABLE dropped (
  run_id   TEXT NOT NULL REFERENCES runs(run_id),
  version  INTEGER NOT NULL,
  reason   TEXT NOT NULL,
  count    INTEGER NOT NULL,
  PRIMARY KEY (run_id, version, reason)
) WITHOUT ROWID;
CREATE TABLE evaluations (
  run_id           TEXT NOT NULL REFERENCES runs(run_id),
  version          INTEGER NOT NULL,
  samples          INTEGER NOT NULL,
  finished_unix_s  REAL,
  PRIMARY KEY (run_id, version)
) WITHOUT ROWID;
CREATE TABLE metrics (
  run_id            TEXT NOT NULL REFERENCES runs(run_id),
  source            TEXT NOT NULL CHECK (source IN ('iter', 'eval')),
  key               TEXT NOT NULL,
  version           INTEGER NOT NULL,     -- MLflow's step
  value             REAL,                 -- NULL: NaN
  timestamp_unix_s  REAL,
  PRIMARY KEY (run_id, source, key, version)
) WITHOUT ROWID;
CREATE TABLE samples (
  sample_id        INTEGER PRIMARY KEY,
  run_id           TEXT NOT NULL REFERENCES runs(run_id),
  version          INTEGER NOT NULL,
  task_id          INTEGER NOT NULL,
  actor_id         TEXT NOT NULL,
  track_id         TEXT NOT NULL,
  start_frame      INTEGER NOT NULL,
  seed             INTEGER NOT NULL,      -- the uint64 seed's bits as a signed integer
  accepted         INTEGER NOT NULL,      -- 0: refused by the evaluator's checks
  refusal          TEXT NOT NULL,         -- why ('' when accepted)
  failed           INTEGER NOT NULL,      -- 1: the imitation fell
  r_imit           REAL,
  r_anti           REAL,
  r_policy         REAL,
  sample_seconds   REAL,
  score_seconds    REAL,
  received_unix_s  REAL,
  UNIQUE (run_id, version, task_id, actor_id)
);
CREATE TABLE sample_metrics (
  sample_id  INTEGER NOT NULL REFERENCES samples(sample_id),
  key        TEXT NOT NULL,
  value      REAL,                        -- NULL: NaN
  PRIMARY KEY (sample_id, key)
) WITHOUT ROWID;
CREATE INDEX sample_metrics_by_key ON sample_metrics (key, sample_id);
CREATE TABLE actors (
  run_id             TEXT NOT NULL REFERENCES runs(run_id),
  actor_id           TEXT NOT NULL,       -- "host:pid"
  role               TEXT NOT NULL,
  host               TEXT NOT NULL,
  first_seen_unix_s  REAL,
  last_seen_unix_s   REAL,
  samples            INTEGER NOT NULL,
  PRIMARY KEY (run_id, actor_id)
) WITHOUT ROWID;
CREATE VIEW sample_means AS
  SELECT run_id, version, COUNT(*) AS samples, AVG(r_imit) AS r_imit, AVG(r_anti) AS r_anti,
         AVG(r_policy) AS r_policy, AVG(failed) AS failed
  FROM samples WHERE accepted = 1 GROUP BY run_id, version;
)sql";

}  // namespace dancerl::metrics_store
