#include "dashboard/data.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

namespace dancerl::dashboard {
namespace {

using metrics_store::MetricsStore;

std::vector<std::pair<double, double>> points_of(const std::vector<metrics_store::CurvePoint>& c) {
  std::vector<std::pair<double, double>> out;
  out.reserve(c.size());
  for (const auto& p : c) out.emplace_back(static_cast<double>(p.version), p.value);
  return out;
}

// Charts for the names of `wanted` the run has, then (when `prefix` is given) every other
// name of the run with that prefix.
Result<std::vector<Chart>> charts(const MetricsStore& store, const std::string& run,
                                  const std::vector<std::string>& names,
                                  const std::vector<std::pair<std::string, std::string>>& wanted,
                                  const std::string& prefix) {
  std::vector<Chart> out;
  std::set<std::string> shown;
  const auto add = [&](const std::string& metric, const std::string& title) -> Status {
    auto curve = store.curve(metric, run);
    if (!curve) return std::unexpected(curve.error());
    if (!curve->empty()) out.push_back(Chart{metric, title, points_of(*curve)});
    shown.insert(metric);
    return {};
  };
  for (const auto& [metric, title] : wanted)
    if (std::ranges::find(names, metric) != names.end())
      if (auto ok = add(metric, title); !ok) return std::unexpected(ok.error());
  if (!prefix.empty())
    for (const std::string& metric : names)
      if (metric.starts_with(prefix) && metric != prefix + "samples" && !shown.contains(metric))
        if (auto ok = add(metric, metric.substr(prefix.size())); !ok)
          return std::unexpected(ok.error());
  return out;
}

std::optional<BaseVsLast> base_vs_last(const std::vector<metrics_store::EvaluationRecord>& evals) {
  if (evals.empty()) return std::nullopt;
  const auto& first = evals.front();
  const auto& last = evals.back();
  BaseVsLast table{first.version, last.version, last.samples, {}};
  std::set<std::string> names;
  for (const auto& [name, v] : first.metrics) names.insert(name);
  for (const auto& [name, v] : last.metrics) names.insert(name);
  const auto value = [](const metrics_store::EvaluationRecord& e, const std::string& name) {
    for (const auto& [n, v] : e.metrics)
      if (n == name) return v;
    return std::nan("");
  };
  for (const std::string& name : names)
    table.rows.push_back({name, value(first, name), value(last, name)});
  return table;
}

}  // namespace

const std::vector<std::pair<std::string, std::string>>& training_metrics() {
  static const std::vector<std::pair<std::string, std::string>> metrics = {
      {"iter.mean_r_imit", "r_imit, mean of the iteration's samples (eq. 5)"},
      {"iter.mean_r_anti", "r_anti, mean of the iteration's samples (eq. 6)"},
      {"sample.penetration_rate", "penetration rate of the samples"},
      {"sample.pfc", "PFC of the samples"},
      {"sample.fgd", "foot-ground deviation of the samples (cm)"},
      {"sample.magnitude", "magnitude of motion of the samples"},
      {"sample.failed", "share of samples the humanoid fell on"},
      {"iter.objective", "policy-gradient objective"},
      {"iter.grad_norm", "gradient norm (before clipping)"},
      {"iter.dropped", "samples dropped"},
  };
  return metrics;
}

const std::vector<std::pair<std::string, std::string>>& evaluation_metrics() {
  static const std::vector<std::pair<std::string, std::string>> metrics = {
      {"eval.penetration_rate", "penetration rate (held-out)"},
      {"eval.pfc", "PFC (held-out)"},
      {"eval.fgd", "foot-ground deviation, cm (held-out)"},
      {"eval.magnitude", "magnitude of motion (held-out)"},
      {"eval.mean_r_imit", "r_imit (held-out)"},
      {"eval.bas", "BAS, beat alignment (held-out)"},
      {"eval.fid_k", "FID_k (held-out)"},
      {"eval.fid_g", "FID_g (held-out)"},
      {"eval.div_k", "Div_k (held-out)"},
      {"eval.div_g", "Div_g (held-out)"},
  };
  return metrics;
}

namespace {

Result<DashboardData> read_dashboard_now(const MetricsStore& store, const std::string& run) {
  DashboardData data;
  data.db_path = store.path();
  data.read_unix_s =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  auto runs = store.runs();
  if (!runs) return std::unexpected(runs.error());
  data.runs = std::move(*runs);
  if (data.runs.empty()) {
    if (!run.empty()) return fail_file(store.path(), "no run '" + run + "' (the file has none)");
    return data;
  }
  const auto found = std::ranges::find_if(
      data.runs, [&](const auto& r) { return run.empty() ? false : r.run.run_id == run; });
  if (!run.empty() && found == data.runs.end()) {
    std::string names;
    for (const auto& r : data.runs) names += (names.empty() ? "" : ", ") + r.run.run_id;
    return fail_file(store.path(), "no run '" + run + "' (runs: " + names + ")");
  }
  RunDetail detail;
  detail.summary = run.empty() ? data.runs.back() : *found;
  const std::string& id = detail.summary.run.run_id;
  const auto names = store.curve_names(id);
  if (!names) return std::unexpected(names.error());
  auto training = charts(store, id, *names, training_metrics(), "");
  if (!training) return std::unexpected(training.error());
  detail.training = std::move(*training);
  auto evaluation = charts(store, id, *names, evaluation_metrics(), "eval.");
  if (!evaluation) return std::unexpected(evaluation.error());
  detail.evaluation = std::move(*evaluation);
  const auto evals = store.evaluations(id);
  if (!evals) return std::unexpected(evals.error());
  detail.base_vs_last = base_vs_last(*evals);
  auto actors = store.actors(id);
  if (!actors) return std::unexpected(actors.error());
  detail.actors = std::move(*actors);
  data.run = std::move(detail);
  return data;
}

}  // namespace

// One read transaction for the page's queries: the runs, charts and actors of one moment.
Result<DashboardData> read_dashboard(const MetricsStore& store, const std::string& run) {
  Result<DashboardData> data = fail("not read");
  if (auto s = store.read_together([&]() -> Status {
        data = read_dashboard_now(store, run);
        return {};
      });
      !s)
    return std::unexpected(s.error());
  return data;
}

Result<DashboardData> read_dashboard(const std::string& db_path, const std::string& run) {
  const auto store = MetricsStore::open(db_path, {.read_only = true});
  if (!store) return std::unexpected(store.error());
  return read_dashboard(*store, run);
}

}  // namespace dancerl::dashboard
