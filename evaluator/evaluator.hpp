#pragma once
// `dancerl evaluator --db FILE`: the only writer of the metrics database. Archives every
// trajectory (as a sample row), every iteration, every process seen on dancerl/status, and
// every `eval_every` versions runs the fixed-seed evaluation (evaluation.hpp) on a thread
// of its own, so the topics keep being read while it runs.

#include <atomic>
#include <cstdint>
#include <string>

#include "core/common/error.hpp"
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
  bus::SecurityOptions security;      // --secure DIR: DDS-Security (identity "evaluator")
};

struct EvaluatorReport {
  int64_t samples = 0, iterations = 0, evaluations = 0, refused = 0;
};

Result<EvaluatorReport> run_evaluator(const EvaluatorOptions& options, const std::atomic<bool>& stop);

}  // namespace dancerl::evaluator
