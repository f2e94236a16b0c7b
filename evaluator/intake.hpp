#pragma once
// What the evaluator makes of the topics, without the bus: every message of the runs it
// archives turned into writer jobs (archive_writer.hpp), the weights to evaluate queued by
// version, a second learner under a run's id refused. One thread (the evaluator's loop,
// evaluator.cpp) hands it the messages it takes.

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "evaluator/archive_writer.hpp"
#include "evaluator/evaluator.hpp"
#include "idl/rl.h"
#include "idl/status.h"
#include "idl/wire/wire.hpp"
#include "storage/metrics_store/records.hpp"

namespace dancerl::evaluator {

// What the evaluator holds of one run.
struct RunState {
  std::optional<msg::Catalog> catalog;
  std::optional<wire::WireModel> model;  // newest weights
  uint32_t version = 0;
  uint64_t learner_id = 0;       // the learner whose weights are taken (0: none yet)
  std::vector<msg::Task> tasks;  // of `version`
  std::set<uint32_t> evaluated, queued, settled;  // settled: an iteration record was taken
  std::map<uint32_t, wire::WireModel> pending;    // versions waiting for the worker
};

// Whether the weights of `version` are evaluated: every --eval-every versions (version 0
// too) and the --exit-after-version one.
bool evaluation_due(const EvaluatorOptions& o, uint32_t version);

// What the topics bring, turned into writer jobs.
class Intake {
 public:
  Intake(const EvaluatorOptions& o, ArchiveWriter& writer) : o_(o), writer_(writer) {}

  // Whether `run` is archived (--run, or every run).
  bool wanted(const std::string& run) const { return o_.run.empty() || run == o_.run; }
  // False (and a conflict counted and said) when `learner_id` is not the run's learner.
  bool same_learner(RunState& r, const std::string& run_id, uint64_t learner_id, const char* what);
  void on_catalog(msg::Catalog& c);
  void on_weights(const msg::Weights& w);
  // A trajectory of the open version of the run's learner, for its task, is shown at once;
  // the iteration record settles the version to what the learner used.
  void on_trajectory(const msg::Trajectory& t);
  void on_iteration(const msg::Iteration& it);
  void on_status(const msg::Status& st);
  // The samples of `batch` as one writer job; the processes seen as another.
  void flush();
  void push_actors();
  // A message once per `kind` on stderr ("dancerl evaluator: ... (logged once)").
  void log_once(const std::string& kind, const std::string& message);

  std::map<std::string, RunState> runs;
  std::map<std::pair<std::string, std::string>, metrics_store::ActorRecord> actors;
  std::vector<metrics_store::SampleRecord> batch;
  EvaluatorReport report;

 private:
  const EvaluatorOptions& o_;
  ArchiveWriter& writer_;
  std::set<std::string> logged_;
  std::set<uint64_t> conflicts_logged_;
};

}  // namespace dancerl::evaluator
