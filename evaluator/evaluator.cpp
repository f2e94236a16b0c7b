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
#include "evaluator/evaluation_wire.hpp"
#include "evaluator/intake.hpp"
#include "evaluator/policy_archive.hpp"
#include "idl/bus/bus.hpp"
#include "idl/rlPubSubTypes.h"
#include "idl/statusPubSubTypes.h"
#include "idl/wire/wire.hpp"
#include "storage/metrics_store/store.hpp"

namespace dancerl::evaluator {

namespace {

using Clock = std::chrono::steady_clock;

// One evaluation at a time on a worker thread; its result is picked up by the main loop.
class EvaluationWorker {
 public:
  EvaluationWorker(int threads, EvaluationOptions options, const GroundTruth* truth)
      : pool_(threads), options_(std::move(options)), truth_(truth) {}
  ~EvaluationWorker() { wait(); }
  bool busy() const { return busy_.load(); }
  // Waits for the evaluation that is running, if one is (its result is then there to take).
  void wait() {
    if (thread_.joinable()) thread_.join();
  }
  // Evaluates version `version` of run `run`: the catalog's tracks and the weights' model,
  // converted here (evaluation_wire.hpp), then evaluated on the worker thread.
  void start(const msg::Catalog& catalog, wire::WireModel model, std::string run,
             uint32_t version) {
    wait();
    busy_.store(true);
    const diffusion::SamplerConfig sampler = model.sampler;
    thread_ = std::thread([this, tracks = evaluation_tracks(catalog),
                           checkpoint = evaluation_checkpoint(std::move(model)), sampler,
                           run = std::move(run), version] {
      auto e = evaluate(tracks, checkpoint, sampler, options_, truth_, pool_);
      Result<metrics_store::EvaluationRecord> r =
          e ? Result<metrics_store::EvaluationRecord>(
                  evaluation_record(std::move(*e), run, version, wire::unix_now()))
            : std::unexpected(e.error());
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

// The report at exit: the writer's committed counts and what is missing.
void finish_report(EvaluatorReport& report, const ArchiveWriter& writer) {
  const ArchiveCounts c = writer.counts();
  report.samples = c.samples;
  report.iterations = c.iterations;
  report.evaluations = c.evaluations;
  report.unwritten = c.queued + c.refused;
  report.lost = c.lost;
  report.last_error = c.last_error;
  report.complete = report.unwritten == 0 && report.lost == 0 && report.failed_evaluations == 0 &&
                    report.unmade_evaluations == 0;
}

}  // namespace

namespace {

// What the evaluations sample and score with: the options' windows, guidance and contact
// hold, and the policy file of --imitator (refused before the evaluator joins the domain).
Result<EvaluationOptions> evaluation_options(const EvaluatorOptions& o) {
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
  return evaluation;
}

}  // namespace

Result<EvaluatorReport> run_evaluator(const EvaluatorOptions& o, const std::atomic<bool>& stop) {
  if (o.db.empty()) return fail("evaluator: --db names the database file");
  auto evaluation = evaluation_options(o);
  if (!evaluation) return std::unexpected(evaluation.error());
  auto store = metrics_store::MetricsStore::open(o.db);
  if (!store) return std::unexpected(store.error());
  std::optional<GroundTruth> truth;
  if (!o.corpus_dir.empty() && std::filesystem::exists(o.corpus_dir)) {
    auto gt = load_ground_truth(o.corpus_dir);
    if (!gt) return std::unexpected(gt.error());
    truth = std::move(*gt);
  }
  auto participant = bus::Participant::create(
      {.domain = o.domain, .name = "dancerl evaluator", .security = o.security});
  if (!participant) return std::unexpected(participant.error());
  auto catalog_reader = bus::Reader<msg::CatalogPubSubType>::create(
      *participant, wire::kCatalogTopic, "catalog_reader");
  if (!catalog_reader) return std::unexpected(catalog_reader.error());
  auto weights_reader = bus::Reader<msg::WeightsPubSubType>::create(
      *participant, wire::kWeightsTopic, "weights_reader");
  if (!weights_reader) return std::unexpected(weights_reader.error());
  auto trajectory_reader = bus::Reader<msg::TrajectoryPubSubType>::create(
      *participant, wire::kTrajectoriesTopic, "trajectory_reader", /*best_effort=*/true);
  if (!trajectory_reader) return std::unexpected(trajectory_reader.error());
  auto iteration_reader = bus::Reader<msg::IterationPubSubType>::create(
      *participant, wire::kIterationsTopic, "iteration_reader");
  if (!iteration_reader) return std::unexpected(iteration_reader.error());
  auto status_reader =
      bus::Reader<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_reader");
  if (!status_reader) return std::unexpected(status_reader.error());
  auto status_writer =
      bus::Writer<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_writer");
  if (!status_writer) return std::unexpected(status_writer.error());

  // The policy job's held-out tracking evaluations (policy_archive.hpp).
  auto policy = PolicyTracking::create({.run = o.run,
                                        .eval_every = o.eval_every,
                                        .exit_after_version = o.exit_after_version,
                                        .windows_per_track = o.windows_per_track,
                                        .threads = o.threads,
                                        .corpus_dir = o.corpus_dir},
                                       *participant);
  if (!policy) return std::unexpected(policy.error());

  ArchiveWriter writer(std::move(*store), o.queue_capacity);
  EvaluationWorker worker(o.threads, std::move(*evaluation), truth ? &*truth : nullptr);
  Intake in(o, writer);
  auto last_flush = Clock::now();
  auto last_beat = Clock::now() - std::chrono::seconds(10);
  uint64_t seq = 0;
  bool finished = false;
  std::optional<Clock::time_point> finish_at;  // a last second of reading, then exit

  // The worker's finished evaluation, if there is one, to the writer.
  auto archive_evaluation = [&] {
    auto done = worker.take();
    if (!done) return;
    if (!*done) {
      ++in.report.failed_evaluations;
      std::fprintf(stderr, "dancerl evaluator: ARCHIVE INCOMPLETE: evaluation failed: %s\n",
                   done->error().message.c_str());
      return;
    }
    in.runs[(*done)->run_id].evaluated.insert(static_cast<uint32_t>((*done)->version));
    if (o.verbose)
      std::fprintf(stderr, "dancerl evaluator: evaluated v%lld of %s\n",
                   static_cast<long long>((*done)->version), (*done)->run_id.c_str());
    ArchiveJob job;
    job.kind = ArchiveJob::Kind::kEvaluation;
    job.evaluation = std::move(**done);
    writer.push(std::move(job));
  };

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
    archive_evaluation();
    archive_policy_evaluations(**policy, writer, in.report.failed_evaluations, o.verbose);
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
      if (!o.run.empty()) holds = std::max(holds, (*policy)->holds(o.run));  // the policy job's
      const ArchiveCounts c = writer.counts();
      const char* state = c.retrying                           ? "database failing"
                          : worker.busy() || (*policy)->busy() ? "evaluating"
                                                               : "archiving";
      const msg::Status s = wire::make_status(
          o.run, "evaluator", seq++, holds, state,
          {{"samples", static_cast<double>(c.samples)},
           {"iterations", static_cast<double>(c.iterations)},
           {"evaluations", static_cast<double>(c.evaluations)},
           {"refused", static_cast<double>(in.report.refused)},
           {"queued", static_cast<double>(c.queued)},
           {"lost", static_cast<double>(c.lost)},
           {"db_failures", static_cast<double>(c.failures)},
           {"conflicts", static_cast<double>(in.report.conflicts + (*policy)->conflicts())}});
      (void)(*status_writer)->write(s);
      last_beat = Clock::now();
    }
    if (o.exit_after_version >= 0 && !finish_at)
      for (const auto& [run_id, r] : in.runs)
        if (r.version >= static_cast<uint32_t>(o.exit_after_version) && !worker.busy() &&
            r.pending.empty() && in.batch.empty() &&
            r.evaluated.count(static_cast<uint32_t>(o.exit_after_version)))
          finish_at = Clock::now() + std::chrono::seconds(1);
    if (o.exit_after_version >= 0 && !finish_at && in.batch.empty() &&
        (*policy)->finished(static_cast<uint32_t>(o.exit_after_version)))
      finish_at = Clock::now() + std::chrono::seconds(1);
    if (finish_at && Clock::now() > *finish_at) finished = true;
  }
  // Stopped: the evaluation that is running is finished and archived, not thrown away; the
  // ones still waiting are not made, and the report says so (the archive is incomplete).
  worker.wait();
  archive_evaluation();
  archive_policy_evaluations(**policy, writer, in.report.failed_evaluations, o.verbose);
  for (const auto& [run_id, r] : in.runs)
    in.report.unmade_evaluations += static_cast<int64_t>(r.pending.size());
  in.report.unmade_evaluations += (*policy)->waiting();
  if (in.report.unmade_evaluations > 0)
    std::fprintf(stderr,
                 "dancerl evaluator: ARCHIVE INCOMPLETE: stopped with %lld evaluations due "
                 "and not made\n",
                 static_cast<long long>(in.report.unmade_evaluations));
  in.flush();
  in.push_actors();
  const auto ms = [](double s) {
    return std::chrono::milliseconds(static_cast<int64_t>(s * 1000));
  };
  if (!writer.drain(ms(o.drain_s), ms(o.lock_wait_s)))
    std::fprintf(stderr, "dancerl evaluator: gave up writing %s: %s\n", o.db.c_str(),
                 writer.counts().last_error.c_str());
  in.report.conflicts += (*policy)->conflicts();
  finish_report(in.report, writer);
  return in.report;
}

}  // namespace dancerl::evaluator
