#pragma once
// What the dashboard and the report show, read from the metrics database (opened
// read-only: SQLITE_OPEN_READONLY, so nothing here can write it): the runs, and for one run
// its training curves (per weights version), its held-out evaluations over versions, the
// base-vs-last table (the first evaluated version against the last, as `launch local`
// prints it), its parameters and the processes the evaluator saw.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/common/error.hpp"
#include "storage/metrics_store/store.hpp"

namespace dancerl::dashboard {

// One metric of one run over weights versions.
struct Chart {
  std::string metric;  // the store's curve name: "iter.mean_r_imit", "eval.pfc", ...
  std::string title;   // what the reader sees: "r_imit (mean of the iteration's samples)"
  std::vector<std::pair<double, double>> points;  // (version, value); value NaN: missing
};

struct TableRow {
  std::string metric;
  double first = 0, last = 0;  // NaN: not measured at that version
};

struct BaseVsLast {
  int64_t first_version = 0, last_version = 0;
  int64_t samples = 0;  // held-out samples of the last evaluation
  std::vector<TableRow> rows;
};

struct RunDetail {
  metrics_store::RunSummary summary;
  std::vector<Chart> training;    // per iteration
  std::vector<Chart> evaluation;  // per evaluated version
  std::optional<BaseVsLast> base_vs_last;
  std::vector<metrics_store::ActorRecord> actors;
};

struct DashboardData {
  std::string db_path;
  double read_unix_s = 0;
  std::vector<metrics_store::RunSummary> runs;  // oldest first
  std::optional<RunDetail> run;                 // the run shown (none when the file has none)
};

// The training and evaluation curves drawn when the run has them, in this order (any other
// eval.* metric the run has follows).
const std::vector<std::pair<std::string, std::string>>& training_metrics();
const std::vector<std::pair<std::string, std::string>>& evaluation_metrics();

// Opens `db_path` read-only and reads everything for `run` (empty: the newest run). A file
// that is not a dancerl metrics database, or a run that is not in it, is an error naming
// the file.
Result<DashboardData> read_dashboard(const std::string& db_path, const std::string& run = {});

// The same from an open store.
Result<DashboardData> read_dashboard(const metrics_store::MetricsStore& store,
                                     const std::string& run);

}  // namespace dancerl::dashboard
