#pragma once
// `dancerl evaluator --db FILE`: the only writer of the metrics database. Archives every
// iteration with the samples the learner used for it (the iteration record carries them:
// what the learner accepted is what the archive holds, once, even for trajectories the
// evaluator never saw), every process seen on dancerl/status, and every `eval_every`
// versions runs the fixed-seed evaluation (evaluation.hpp) on a thread of its own. The
// trajectories it reads (best effort: an actor never waits for it) only show the samples of
// the open version early. The topics are read by one thread and the file written by
// another (archive_writer.hpp), so a locked or failing file never stops the reading.
//
// Weights, records and trajectories of one learner per run are taken (Weights::learner_id,
// the first seen): a second learner publishing under the run's id is refused and counted as
// a conflict, shown on the status topic.

#include <atomic>
#include <cstdint>
#include <string>

#include "core/common/error.hpp"
#include "core/diffusion/foot_guidance.hpp"
#include "idl/bus/security.hpp"

namespace dancerl::evaluator {

struct EvaluatorOptions {
  std::string db;
  int domain = 0;
  std::string run;           // only this run (empty: every run)
  int eval_every = 5;        // versions between evaluations (0: never); version 0 always
  int windows_per_track = 4;
  int threads = 1;
  std::string corpus_dir = "corpus";  // ground truth for Div/FID ("" or missing: skipped)
  int exit_after_version = -1;        // exit once this version is evaluated and archived
  bool verbose = false;
  size_t queue_capacity = 4096;       // records waiting for the file at most (archive_writer.hpp)
  double drain_s = 15;                // at exit: how long a failing file (not a lock) is retried
  double lock_wait_s = 600;           // at exit: how long a locked file is waited for
  std::string imitator;  // --imitator FILE: a policy file scores (empty: the PD tracker)
  diffusion::FootGuidanceConfig foot_guidance;  // --fgd-guidance: sample as the actors do
  bool hold_contacts = false;                   // --hold-contacts
  bus::SecurityOptions security;      // --secure DIR: DDS-Security (identity "evaluator")
  bool operator==(const EvaluatorOptions&) const = default;  // a flag round trip (cli/) compares
};

// Committed rows only. `complete` is false when anything the evaluator took was not written
// (the queue was full, the file kept failing at exit) or an evaluation failed.
struct EvaluatorReport {
  int64_t samples = 0, iterations = 0, evaluations = 0, refused = 0;
  int64_t unwritten = 0, lost = 0, failed_evaluations = 0, conflicts = 0;
  int64_t unmade_evaluations = 0;  // due but not made when the evaluator was stopped
  bool complete = true;
  std::string last_error;  // of the file, when it failed
};

Result<EvaluatorReport> run_evaluator(const EvaluatorOptions& options, const std::atomic<bool>& stop);

}  // namespace dancerl::evaluator
