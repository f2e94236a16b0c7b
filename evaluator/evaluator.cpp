#include "evaluator/evaluator.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "core/common/number.hpp"
#include "core/motion/skeleton.hpp"
#include "core/physics/score.hpp"
#include "core/policy/policy_imitator.hpp"
#include "evaluator/archive_writer.hpp"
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
  uint64_t learner_id = 0;       // the learner whose weights are taken (0: none yet)
  std::vector<msg::Task> tasks;  // of `version`
  std::set<uint32_t> evaluated, queued, settled;  // settled: an iteration record was taken
  std::map<uint32_t, wire::WireModel> pending;  // versions waiting for the worker
};

// A sample row of (run_id, version) from a trajectory or an iteration record's accepted
// sample (the two messages name their common fields alike).
template <class Message>
metrics_store::SampleRecord sample_of(const std::string& run_id, uint32_t version, const Message& m,
                                      double received_unix_s) {
  metrics_store::SampleRecord s;
  s.run_id = run_id;
  s.version = version;
  s.task_id = m.task_id();
  s.actor_id = m.actor_id();
  s.track_id = m.track_id();
  s.start_frame = m.start_frame();
  s.seed = m.seed();
  s.r_imit = m.r_imit();
  s.r_anti = m.r_anti();
  s.r_policy = m.r_policy();
  s.failed = m.failed();
  for (const msg::NamedValue& v : m.metrics()) s.metrics.emplace_back(v.name(), v.value());
  s.sample_seconds = m.sample_seconds();
  s.score_seconds = m.score_seconds();
  s.received_unix_s = received_unix_s;
  return s;
}

// The iteration record as a writer job: the run and its params, the iteration, and the
// samples the learner used (the version's rows are settled to these).
ArchiveJob iteration_job(const msg::Iteration& it) {
  ArchiveJob job;
  job.kind = ArchiveJob::Kind::kIteration;
  job.run.run_id = it.run_id();
  job.run.started_unix_s = it.time_unix_s();
  for (const msg::NamedValue& p : it.params())
    job.run.params.emplace_back(p.name(), shortest_number(p.value()));
  metrics_store::IterationRecord& rec = job.iteration;
  rec.run_id = it.run_id();
  rec.version = it.version();
  rec.samples = it.samples();
  rec.skipped = it.skipped();
  for (const msg::NamedValue& v : it.metrics())
    if (std::isfinite(v.value())) rec.metrics.emplace_back(v.name(), v.value());
  for (const msg::Count& c : it.dropped())
    rec.dropped.emplace_back(c.name(), static_cast<int64_t>(c.value()));
  rec.finished_unix_s = it.time_unix_s();
  // A learner older than the accepted list sends none: the live rows then stay as they are.
  if (it.accepted().size() == it.samples())
    for (const msg::AcceptedSample& a : it.accepted())
      job.samples.push_back(sample_of(it.run_id(), it.version(), a, a.received_unix_s()));
  return job;
}

// What the topics bring, turned into writer jobs; one thread (the evaluator's loop).
class Intake {
 public:
  Intake(const EvaluatorOptions& o, ArchiveWriter& writer) : o_(o), writer_(writer) {}

  bool wanted(const std::string& run) const { return o_.run.empty() || run == o_.run; }

  // False (and a conflict counted and said) when `learner_id` is not the run's learner.
  bool same_learner(RunState& r, const std::string& run_id, uint64_t learner_id, const char* what) {
    if (r.learner_id == 0) r.learner_id = learner_id;
    if (learner_id == r.learner_id) return true;
    ++report.conflicts;
    if (conflicts_logged_.insert(learner_id).second)
      std::fprintf(stderr,
                   "dancerl evaluator: CONFLICT: a second learner (id %016llx) publishes %s under "
                   "run '%s', whose "
                   "learner is %016llx: refused (start runs with distinct --run ids; --secure "
                   "keeps others out)\n",
                   static_cast<unsigned long long>(learner_id), what, run_id.c_str(),
                   static_cast<unsigned long long>(r.learner_id));
    return false;
  }

  void on_catalog(msg::Catalog& c) {
    if (!wanted(c.run_id())) return;
    if (auto ok = wire::check_catalog(c); !ok) return log_once("catalog", ok.error().message);
    runs[c.run_id()].catalog = std::move(c);
  }

  void on_weights(const msg::Weights& w) {
    if (!wanted(w.run_id())) return;
    RunState& r = runs[w.run_id()];
    if (!same_learner(r, w.run_id(), w.learner_id(), "weights")) return;
    auto model = wire::read_weights(w);
    if (!model) return log_once("weights", model.error().message);
    r.version = w.version();
    r.tasks = w.tasks();
    const bool last =
        o_.exit_after_version >= 0 && w.version() == static_cast<uint32_t>(o_.exit_after_version);
    // Queued by version as the weights arrive: the next version replaces them on the topic.
    if (((o_.eval_every > 0 && w.version() % static_cast<uint32_t>(o_.eval_every) == 0) || last) &&
        !r.evaluated.count(w.version()) && !r.queued.count(w.version())) {
      r.pending.emplace(w.version(), *model);
      r.queued.insert(w.version());
    }
    r.model = std::move(*model);
  }

  // A trajectory of the open version of the run's learner, for its task, is shown at once;
  // the iteration record settles the version to what the learner used.
  void on_trajectory(const msg::Trajectory& t) {
    if (!wanted(t.run_id())) return;
    RunState& r = runs[t.run_id()];
    if (!r.model || !same_learner(r, t.run_id(), t.learner_id(), "trajectories")) return;
    // The version launch stops at gets no update: its samples would never be settled.
    const bool last =
        o_.exit_after_version >= 0 && t.version() >= static_cast<uint32_t>(o_.exit_after_version);
    if (last || t.version() != r.version || r.settled.count(t.version()) ||
        t.task_id() >= r.tasks.size())
      return;
    const msg::Task& task = r.tasks[t.task_id()];
    if (t.track_id() != task.track_id() || t.start_frame() != task.start_frame() ||
        t.seed() != task.seed())
      return;
    if (auto refusal =
            wire::check_trajectory(t, t.run_id(), r.model->config, r.model->sampler.steps)) {
      ++report.refused;
      return log_once("refused_" + refusal->kind,
                      "refused a trajectory (" + refusal->kind + "): " + refusal->detail);
    }
    metrics_store::SampleRecord s = sample_of(t.run_id(), t.version(), t, wire::unix_now());
    if (auto ok = metrics_store::check_sample(s); !ok)
      return log_once("sample", ok.error().message);
    for (auto& [key, a] : actors)
      if (key.first == s.run_id && key.second == s.actor_id) ++a.samples;
    batch.push_back(std::move(s));
  }

  void on_iteration(const msg::Iteration& it) {
    if (!wanted(it.run_id())) return;
    RunState& r = runs[it.run_id()];
    if (!same_learner(r, it.run_id(), it.learner_id(), "iteration records")) return;
    flush();  // live rows of the version go before the record settles it
    r.settled.insert(it.version());
    writer_.push(iteration_job(it));
  }

  void on_status(const msg::Status& st) {
    if (st.run_id().empty() || !wanted(st.run_id())) return;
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

  void flush() {
    if (batch.empty()) return;
    ArchiveJob job;
    job.kind = ArchiveJob::Kind::kSamples;
    job.samples = std::move(batch);
    batch.clear();
    writer_.push(std::move(job));
  }

  void push_actors() {
    ArchiveJob job;
    job.kind = ArchiveJob::Kind::kActors;
    for (const auto& [key, a] : actors) job.actors.push_back(a);
    if (!job.actors.empty()) writer_.push(std::move(job));
  }

  void log_once(const std::string& kind, const std::string& message) {
    if (logged_.insert(kind).second)
      std::fprintf(stderr, "dancerl evaluator: %s (logged once)\n", message.c_str());
  }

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

// The report at exit: the writer's committed counts and what is missing.
void finish_report(EvaluatorReport& report, const ArchiveWriter& writer) {
  const ArchiveCounts c = writer.counts();
  report.samples = c.samples;
  report.iterations = c.iterations;
  report.evaluations = c.evaluations;
  report.unwritten = c.queued + c.refused;
  report.lost = c.lost;
  report.last_error = c.last_error;
  report.complete = report.unwritten == 0 && report.lost == 0 && report.failed_evaluations == 0;
}

}  // namespace

Result<EvaluatorReport> run_evaluator(const EvaluatorOptions& o, const std::atomic<bool>& stop) {
  if (o.db.empty()) return fail("evaluator: --db names the database file");
  if (auto ok = diffusion::check_foot_guidance(o.foot_guidance); !ok)
    return fail("evaluator: " + ok.error().message);
  EvaluationOptions evaluation{.windows_per_track = o.windows_per_track,
                               .corpus_dir = o.corpus_dir,
                               .foot_guidance = o.foot_guidance,
                               .hold_contacts = o.hold_contacts};
  if (!o.imitator.empty()) {
    auto imitator = policy::PolicyImitator::load(
        o.imitator, motion::make_skeleton(physics::ScoreConfig{}.height_m));
    if (!imitator) return std::unexpected(imitator.error());
    evaluation.imitator = std::move(*imitator);
  }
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
  auto trajectory_reader = bus::Reader<msg::TrajectoryPubSubType>::create(
      *participant, wire::kTrajectoriesTopic, "trajectory_reader", /*best_effort=*/true);
  if (!trajectory_reader) return std::unexpected(trajectory_reader.error());
  auto iteration_reader = bus::Reader<msg::IterationPubSubType>::create(*participant, wire::kIterationsTopic, "iteration_reader");
  if (!iteration_reader) return std::unexpected(iteration_reader.error());
  auto status_reader = bus::Reader<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_reader");
  if (!status_reader) return std::unexpected(status_reader.error());
  auto status_writer = bus::Writer<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_writer");
  if (!status_writer) return std::unexpected(status_writer.error());

  ArchiveWriter writer(std::move(*store), o.queue_capacity);
  EvaluationWorker worker(o.threads, std::move(evaluation), truth ? &*truth : nullptr);
  Intake in(o, writer);
  auto last_flush = Clock::now();
  auto last_beat = Clock::now() - std::chrono::seconds(10);
  uint64_t seq = 0;
  bool finished = false;
  std::optional<Clock::time_point> finish_at;  // a last second of reading, then exit

  while (!stop.load() && !finished) {
    (*iteration_reader)->wait(std::chrono::milliseconds(100));
    std::vector<msg::Catalog> catalogs;
    (*catalog_reader)->take(catalogs);
    for (msg::Catalog& c : catalogs) in.on_catalog(c);
    std::vector<msg::Weights> weights;
    (*weights_reader)->take(weights);
    for (const msg::Weights& w : weights) in.on_weights(w);
    std::vector<msg::Trajectory> trajectories;
    (*trajectory_reader)->take(trajectories);
    for (const msg::Trajectory& t : trajectories) in.on_trajectory(t);
    std::vector<msg::Iteration> iterations;
    (*iteration_reader)->take(iterations);
    for (const msg::Iteration& it : iterations) in.on_iteration(it);
    std::vector<msg::Status> statuses;
    (*status_reader)->take(statuses);
    for (const msg::Status& st : statuses) in.on_status(st);
    // Samples: one transaction every second (or 64 rows); processes with them.
    if (in.batch.size() >= 64 || Clock::now() - last_flush > std::chrono::seconds(1)) in.flush();
    if (Clock::now() - last_flush > std::chrono::seconds(1)) {
      in.push_actors();
      last_flush = Clock::now();
    }
    // Evaluations.
    if (auto done = worker.take()) {
      if (!*done) {
        ++in.report.failed_evaluations;
        std::fprintf(stderr, "dancerl evaluator: ARCHIVE INCOMPLETE: evaluation failed: %s\n",
                     done->error().message.c_str());
      } else {
        in.runs[(*done)->run_id].evaluated.insert(static_cast<uint32_t>((*done)->version));
        if (o.verbose) std::fprintf(stderr, "dancerl evaluator: evaluated v%lld of %s\n",
                                    static_cast<long long>((*done)->version), (*done)->run_id.c_str());
        ArchiveJob job;
        job.kind = ArchiveJob::Kind::kEvaluation;
        job.evaluation = std::move(**done);
        writer.push(std::move(job));
      }
    }
    if (!worker.busy())
      for (auto& [run_id, r] : in.runs)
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
      if (const auto r = in.runs.find(o.run);
          !o.run.empty() && r != in.runs.end() && r->second.model)
        holds = r->second.version;
      const ArchiveCounts c = writer.counts();
      const char* state = c.retrying      ? "database failing"
                          : worker.busy() ? "evaluating"
                                          : "archiving";
      const msg::Status s =
          wire::make_status(o.run, "evaluator", seq++, holds, state,
                            {{"samples", static_cast<double>(c.samples)},
                             {"iterations", static_cast<double>(c.iterations)},
                             {"evaluations", static_cast<double>(c.evaluations)},
                             {"refused", static_cast<double>(in.report.refused)},
                             {"queued", static_cast<double>(c.queued)},
                             {"lost", static_cast<double>(c.lost)},
                             {"db_failures", static_cast<double>(c.failures)},
                             {"conflicts", static_cast<double>(in.report.conflicts)}});
      (void)(*status_writer)->write(s);
      last_beat = Clock::now();
    }
    if (o.exit_after_version >= 0 && !finish_at)
      for (const auto& [run_id, r] : in.runs)
        if (r.version >= static_cast<uint32_t>(o.exit_after_version) && !worker.busy() &&
            r.pending.empty() && in.batch.empty() &&
            r.evaluated.count(static_cast<uint32_t>(o.exit_after_version)))
          finish_at = Clock::now() + std::chrono::seconds(1);
    if (finish_at && Clock::now() > *finish_at) finished = true;
  }
  in.flush();
  in.push_actors();
  const auto ms = [](double s) {
    return std::chrono::milliseconds(static_cast<int64_t>(s * 1000));
  };
  if (!writer.drain(ms(o.drain_s), ms(o.lock_wait_s)))
    std::fprintf(stderr, "dancerl evaluator: gave up writing %s: %s\n", o.db.c_str(),
                 writer.counts().last_error.c_str());
  finish_report(in.report, writer);
  return in.report;
}

}  // namespace dancerl::evaluator
