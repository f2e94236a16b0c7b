#pragma once
// What the evaluator archives: plain records, filled from the DDS messages by the evaluator
// role and written by MetricsStore (storage/metrics_store/store.hpp). No DDS or SQLite type here.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace dancerl::metrics_store {

using NamedValues = std::vector<std::pair<std::string, double>>;

// A training run (one learner run id). Parameters are the learner's settings as strings
// (MLflow's params: "lr" -> "1e-06", "samples_per_iter" -> "32", ...).
struct RunRecord {
  std::string run_id;
  double started_unix_s = 0;
  std::vector<std::pair<std::string, std::string>> params;
};

// One trajectory an actor published and the evaluator saw. `accepted` is false when the
// evaluator's own checks refused it (wrong shape, NaN...); the learner's decision is not
// known here. Unique key: (run_id, version, task_id, actor_id) — a replayed message is
// never a second row.
struct SampleRecord {
  std::string run_id;
  int64_t version = 0;
  int64_t task_id = 0;
  std::string actor_id;
  std::string track_id;
  int64_t start_frame = 0;
  uint64_t seed = 0;
  double r_imit = 0, r_anti = 0, r_policy = 0;
  bool failed = false;        // the imitation fell
  bool accepted = true;       // false: the evaluator's checks refused it (see `refusal`)
  std::string refusal;        // why it was refused ("nan r_imit", ...); empty when accepted
  NamedValues metrics;        // per-sample metrics: "penetration_rate", "pfc", "bas", ...
  double sample_seconds = 0;  // actor's timings
  double score_seconds = 0;
  double received_unix_s = 0;
};

// One learner iteration: the update made from the samples of `version` (publishing
// version + 1). Unique key: (run_id, version).
struct IterationRecord {
  std::string run_id;
  int64_t version = 0;
  int64_t samples = 0;
  bool skipped = false;  // non-finite update: weights kept
  NamedValues metrics;   // "mean_r_imit", "mean_r_anti", "loss", "grad_norm", "lr",
                         // "wait_s", "gradient_s", "publish_s", ...
  std::vector<std::pair<std::string, int64_t>> dropped;  // reason -> count, this iteration
  double finished_unix_s = 0;
};

// A fixed-seed evaluation of the held-out music at one version. Unique key (run_id, version).
struct EvaluationRecord {
  std::string run_id;
  int64_t version = 0;
  int64_t samples = 0;
  NamedValues metrics;  // "penetration_rate", "pfc", "bas", "div_k", "div_g", "magnitude",
                        // "mean_r_imit", "mean_r_anti", ...
  double finished_unix_s = 0;
};

// A process seen on the status topic. Unique key (run_id, actor_id); updated in place.
struct ActorRecord {
  std::string run_id;
  std::string actor_id;  // "host:pid"
  std::string role;      // actor, learner, evaluator
  std::string host;
  double first_seen_unix_s = 0;
  double last_seen_unix_s = 0;
  int64_t samples = 0;  // its rows in `samples` (kept by the store; not read by upsert)
};

}  // namespace dancerl::metrics_store
