#include "evaluator/evaluator.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "core/common/number.hpp"
#include "evaluator/evaluation.hpp"
#include "idl/bus/bus.hpp"
#include "idl/rlPubSubTypes.h"
#include "idl/statusPubSubTypes.h"
#include "idl/wire/wire.hpp"
#include "storage/metrics/store.hpp"

namespace dancerl::evaluator {

namespace {

using Clock = std::chrono::steady_clock;

// One evaluation at a time on a worker thread; its result is picked up by the main loop.
class EvaluationWorker {
 public:
  EvaluationWorker(int threads, EvaluationOptions options, const GroundTruth* truth)
      : pool_(threads), options_(std::move(options)), truth_(truth) {}
  ~EvaluationWorker() {
    if (thread_.joinable()) thread_.join();
  }
  bool busy() const { return busy_.load(); }
  void start(msg::Catalog catalog, wire::WireModel model, std::string run, uint32_t version) {
    if (thread_.joinable()) thread_.join();
    busy_.store(true);
    thread_ = std::thread([this, catalog = std::move(catalog), model = std::move(model),
                           run = std::move(run), version] {
      auto r = evaluate(catalog, model, run, version, options_, truth_, pool_);
      std::lock_guard lock(mutex_);
      result_ = std::move(r);
      busy_.store(false);
    });
  }
  std::optional<Result<metrics_store::EvaluationRecord>> take() {
    std::lock_guard lock(mutex_);
    auto r = std::move(result_);
    result_.reset();
    return r;
  }

 private:
  nn::ThreadPool pool_;
  EvaluationOptions options_;
  const GroundTruth* truth_;
  std::thread thread_;
  std::atomic<bool> busy_{false};
  std::mutex mutex_;
  std::optional<Result<metrics_store::EvaluationRecord>> result_;
};

struct RunState {
  std::optional<msg::Catalog> catalog;
  std::optional<wire::WireModel> model;  // newest weights
  uint32_t version = 0;
  std::set<uint32_t> evaluated, queued;
  std::map<uint32_t, wire::WireModel> pending;  // versions waiting for the worker
};

}  // namespace

Result<EvaluatorReport> run_evaluator(const EvaluatorOptions& o, const std::atomic<bool>& stop) {
  if (o.db.empty()) return fail("evaluator: --db names the database file");
  auto store = metrics_store::MetricsStore::open(o.db);
  if (!store) return std::unexpected(store.error());
  std::optional<GroundTruth> truth;
  if (!o.corpus_dir.empty() && std::filesystem::exists(o.corpus_dir)) {
    auto gt = load_ground_truth(o.corpus_dir);
    if (!gt) return std::unexpected(gt.error());
    truth = std::move(*gt);
  }
  auto participant = bus::Participant::create({.domain = o.domain, .name = "dancerl evaluator", .security = o.security});
  if (!participant) return std::unexpected(participant.error());
  auto catalog_reader = bus::Reader<msg::CatalogPubSubType>::create(*participant, wire::kCatalogTopic, "catalog_reader");
  if (!catalog_reader) return std::unexpected(catalog_reader.error());
  auto weights_reader = bus::Reader<msg::WeightsPubSubType>::create(*participant, wire::kWeightsTopic, "weights_reader");
  if (!weights_reader) return std::unexpected(weights_reader.error());
  auto trajectory_reader = bus::Reader<msg::TrajectoryPubSubType>::create(*participant, wire::kTrajectoriesTopic, "trajectory_reader");
  if (!trajectory_reader) return std::unexpected(trajectory_reader.error());
  auto iteration_reader = bus::Reader<msg::IterationPubSubType>::create(*participant, wire::kIterationsTopic, "iteration_reader");
  if (!iteration_reader) return std::unexpected(iteration_reader.error());
  auto status_reader = bus::Reader<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_reader");
  if (!status_reader) return std::unexpected(status_reader.error());
  auto status_writer = bus::Writer<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_writer");
  if (!status_writer) return std::unexpected(status_writer.error());

  EvaluationWorker worker(o.threads, {.windows_per_track = o.windows_per_track, .corpus_dir = o.corpus_dir},
                          truth ? &*truth : nullptr);
  EvaluatorReport report;
  std::map<std::string, RunState> runs;
  std::map<std::pair<std::string, std::string>, metrics_store::ActorRecord> actors;
  std::set<std::string> logged;
  auto log_once = [&](const std::string& kind, const std::string& message) {
    if (logged.insert(kind).second) std::fprintf(stderr, "dancerl evaluator: %s (logged once)\n", message.c_str());
  };
  auto wanted = [&](const std::string& run) { return o.run.empty() || run == o.run; };
  std::vector<metrics_store::SampleRecord> batch;
  auto last_flush = Clock::now();
  auto last_beat = Clock::now() - std::chrono::seconds(10);
  uint64_t seq = 0;
  bool finished = false;
  std::optional<Clock::time_point> finish_at;  // a last second of reading, then exit

  while (!stop.load() && !finished) {
    (*trajectory_reader)->wait(std::chrono::milliseconds(100));
    std::vector<msg::Catalog> catalogs;
    (*catalog_reader)->take(catalogs);
    for (msg::Catalog& c : catalogs) {
      if (!wanted(c.run_id())) continue;
      if (auto ok = wire::check_catalog(c); !ok) {
        log_once("catalog", ok.error().message);
        continue;
      }
      runs[c.run_id()].catalog = std::move(c);
    }
    std::vector<msg::Weights> weights;
    (*weights_reader)->take(weights);
    for (const msg::Weights& w : weights) {
      if (!wanted(w.run_id())) continue;
      auto model = wire::read_weights(w);
      if (!model) {
        log_once("weights", model.error().message);
        continue;
      }
      RunState& r = runs[w.run_id()];
      r.version = w.version();
      const bool last = o.exit_after_version >= 0 && w.version() == static_cast<uint32_t>(o.exit_after_version);
      if (((o.eval_every > 0 && w.version() % static_cast<uint32_t>(o.eval_every) == 0) || last) &&
          !r.evaluated.count(w.version()) && !r.queued.count(w.version())) {
        r.pending.emplace(w.version(), *model);
        r.queued.insert(w.version());
      }
      r.model = std::move(*model);
    }
    std::vector<msg::Trajectory> trajectories;
    (*trajectory_reader)->take(trajectories);
    for (const msg::Trajectory& t : trajectories) {
      if (!wanted(t.run_id())) continue;
      metrics_store::SampleRecord s;
      s.run_id = t.run_id();
      s.version = t.version();
      s.task_id = t.task_id();
      s.actor_id = t.actor_id();
      s.track_id = t.track_id();
      s.start_frame = t.start_frame();
      s.seed = t.seed();
      s.r_imit = t.r_imit();
      s.r_anti = t.r_anti();
      s.r_policy = t.r_policy();
      s.failed = t.failed();
      for (const msg::NamedValue& v : t.metrics()) s.metrics.emplace_back(v.name(), v.value());
      s.sample_seconds = t.sample_seconds();
      s.score_seconds = t.score_seconds();
      s.received_unix_s = wire::unix_now();
      const RunState& r = runs[t.run_id()];
      std::optional<wire::Refusal> refusal;
      if (r.model) refusal = wire::check_trajectory(t, t.run_id(), r.model->config, r.model->sampler.steps);
      s.accepted = !refusal.has_value();
      if (refusal) {
        s.refusal = refusal->kind;
        ++report.refused;
        log_once("refused_" + refusal->kind, "refused a trajectory (" + refusal->kind + "): " + refusal->detail);
        // Non-finite values are not archived as numbers.
        if (refusal->kind == "nan") s.r_imit = s.r_anti = s.r_policy = 0, s.metrics.clear();
      }
      batch.push_back(std::move(s));
    }
    std::vector<msg::Iteration> iterations;
    (*iteration_reader)->take(iterations);
    for (const msg::Iteration& it : iterations) {
      if (!wanted(it.run_id())) continue;
      metrics_store::RunRecord run;
      run.run_id = it.run_id();
      run.started_unix_s = it.time_unix_s();
      for (const msg::NamedValue& p : it.params()) run.params.emplace_back(p.name(), shortest_number(p.value()));
      if (auto ok = store->put(run); !ok) log_once("db_run", ok.error().message);
      metrics_store::IterationRecord rec;
      rec.run_id = it.run_id();
      rec.version = it.version();
      rec.samples = it.samples();
      rec.skipped = it.skipped();
      for (const msg::NamedValue& v : it.metrics())
        if (std::isfinite(v.value())) rec.metrics.emplace_back(v.name(), v.value());
      for (const msg::Count& c : it.dropped()) rec.dropped.emplace_back(c.name(), static_cast<int64_t>(c.value()));
      rec.finished_unix_s = it.time_unix_s();
      if (auto ok = store->put(rec); !ok) log_once("db_iteration", ok.error().message);
      else ++report.iterations;
    }
    std::vector<msg::Status> statuses;
    (*status_reader)->take(statuses);
    for (const msg::Status& st : statuses) {
      if (st.run_id().empty() || !wanted(st.run_id())) continue;
      const std::string id = st.host() + ":" + std::to_string(st.pid());
      metrics_store::ActorRecord& a = actors[{st.run_id(), id}];
      const double now = static_cast<double>(st.time_ns()) * 1e-9;
      if (a.actor_id.empty()) a.first_seen_unix_s = now;
      a.run_id = st.run_id();
      a.actor_id = id;
      a.role = st.role();
      a.host = st.host();
      a.last_seen_unix_s = now;
    }
    // Samples: one transaction every second (or 64 rows); actors: with them.
    if (!batch.empty() && (batch.size() >= 64 || Clock::now() - last_flush > std::chrono::seconds(1))) {
      for (const metrics_store::SampleRecord& s : batch)
        for (auto& [key, a] : actors)
          if (key.first == s.run_id && key.second == s.actor_id) ++a.samples;
      if (auto ok = store->append(batch); !ok) log_once("db_samples", ok.error().message);
      else report.samples += static_cast<int64_t>(batch.size());
      batch.clear();
    }
    if (Clock::now() - last_flush > std::chrono::seconds(1)) {
      for (const auto& [key, a] : actors)
        if (auto ok = store->upsert(a); !ok) log_once("db_actor", ok.error().message);
      last_flush = Clock::now();
    }
    // Evaluations.
    if (auto done = worker.take()) {
      if (!*done) {
        log_once("evaluation", "evaluation failed: " + done->error().message);
      } else {
        if (auto ok = store->put(**done); !ok) log_once("db_evaluation", ok.error().message);
        ++report.evaluations;
        runs[(*done)->run_id].evaluated.insert(static_cast<uint32_t>((*done)->version));
        if (o.verbose) std::fprintf(stderr, "dancerl evaluator: evaluated v%lld of %s\n",
                                    static_cast<long long>((*done)->version), (*done)->run_id.c_str());
      }
    }
    if (!worker.busy())
      for (auto& [run_id, r] : runs)
        if (r.catalog && !r.pending.empty()) {
          auto first = r.pending.begin();
          worker.start(*r.catalog, std::move(first->second), run_id, first->first);
          r.pending.erase(first);
          break;
        }
    if (Clock::now() - last_beat > std::chrono::seconds(1)) {
      // The newest weights taken of its run (-1 for none, or when it archives every run): a
      // learner holding its first version (--wait-for-evaluator) waits for this.
      int64_t holds = -1;
      if (const auto r = runs.find(o.run); !o.run.empty() && r != runs.end() && r->second.model) holds = r->second.version;
      const msg::Status s =
          wire::make_status(o.run, "evaluator", seq++, holds, worker.busy() ? "evaluating" : "archiving",
                            {{"samples", static_cast<double>(report.samples)},
                             {"iterations", static_cast<double>(report.iterations)},
                             {"evaluations", static_cast<double>(report.evaluations)},
                             {"refused", static_cast<double>(report.refused)}});
      (void)(*status_writer)->write(s);
      last_beat = Clock::now();
    }
    if (o.exit_after_version >= 0)
      for (const auto& [run_id, r] : runs)
        if (r.version >= static_cast<uint32_t>(o.exit_after_version) && !worker.busy() && r.pending.empty() &&
            batch.empty() && r.evaluated.count(static_cast<uint32_t>(o.exit_after_version)) &&
            !finish_at)
          finish_at = Clock::now() + std::chrono::seconds(1);
    if (finish_at && Clock::now() > *finish_at) finished = true;
  }
  if (!batch.empty())
    if (auto ok = store->append(batch); ok) report.samples += static_cast<int64_t>(batch.size());
  for (const auto& [key, a] : actors) (void)store->upsert(a);
  return report;
}

}  // namespace dancerl::evaluator
