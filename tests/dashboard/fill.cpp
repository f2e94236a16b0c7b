#include "tests/dashboard/fill.hpp"

#include "storage/metrics_store/store.hpp"

namespace dancerl::dashboard::testing {

Status fill_run(const std::string& db, const std::string& run, int iterations) {
  auto store = metrics_store::MetricsStore::open(db);
  if (!store) return std::unexpected(store.error());
  const double t0 = 1.8e9;
  if (auto ok = store->put(
          metrics_store::RunRecord{run, t0, {{"lr", "1e-05"}, {"samples_per_iter", "4"}}});
      !ok)
    return ok;
  for (int v = 0; v < iterations; ++v) {
    std::vector<metrics_store::SampleRecord> samples;
    for (int k = 0; k < 4; ++k) {
      metrics_store::SampleRecord s;
      s.run_id = run;
      s.version = v;
      s.task_id = k;
      s.actor_id = "host:" + std::to_string(100 + k % 2);
      s.track_id = "t0" + std::to_string(k);
      s.r_imit = 0.5 + 0.01 * v;
      s.r_anti = 0.3;
      s.metrics = {{"penetration_rate", 0.2 - 0.005 * v}, {"pfc", 0.9}, {"magnitude", 0.4}};
      samples.push_back(s);
    }
    if (auto ok = store->append(samples); !ok) return ok;
    metrics_store::IterationRecord it;
    it.run_id = run;
    it.version = v;
    it.samples = 4;
    it.metrics = {{"mean_r_imit", 0.5 + 0.01 * v},
                  {"mean_r_anti", 0.3 - 0.002 * v},
                  {"objective", 0.01 * (v % 3)},
                  {"grad_norm", 1.0 / (1 + v)}};
    it.finished_unix_s = t0 + 20 * v;
    if (auto ok = store->put(it); !ok) return ok;
    if (v % 5 == 0 || v == iterations - 1) {
      metrics_store::EvaluationRecord e;
      e.run_id = run;
      e.version = v;
      e.samples = 20;
      e.metrics = {{"penetration_rate", 0.2 - 0.005 * v},
                   {"pfc", 0.8 + 0.001 * v},
                   {"magnitude", 0.4},
                   {"mean_r_imit", 0.5 + 0.01 * v},
                   {"bas", 0.25},
                   {"fid_k", 30.0 - v},
                   {"div_k", 8.0}};
      e.finished_unix_s = t0 + 20 * v + 10;
      if (auto ok = store->put(e); !ok) return ok;
    }
  }
  for (const char* role : {"learner", "evaluator", "actor"})
    if (auto ok = store->upsert({run, std::string("host:") + role, role, "host", t0, t0 + 100, 0});
        !ok)
      return ok;
  return {};
}

}  // namespace dancerl::dashboard::testing
