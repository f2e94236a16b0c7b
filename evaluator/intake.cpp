#include "evaluator/intake.hpp"

#include <cmath>
#include <cstdio>

#include "core/common/number.hpp"

namespace dancerl::evaluator {

namespace {

// A sample row of (run_id, version) from a trajectory or an iteration record's accepted
// sample (wire::read_trajectory, wire::read_accepted_sample).
metrics_store::SampleRecord sample_of(const std::string& run_id, uint32_t version,
                                      const wire::TrajectoryData& d, double received_unix_s) {
  metrics_store::SampleRecord s;
  s.run_id = run_id;
  s.version = version;
  s.task_id = d.task_id;
  s.actor_id = d.actor_id;
  s.track_id = d.track_id;
  s.start_frame = d.start_frame;
  s.seed = d.seed;
  s.r_imit = d.r_imit;
  s.r_anti = d.r_anti;
  s.r_policy = d.r_policy;
  s.failed = d.failed;
  s.metrics = d.metrics;
  s.sample_seconds = d.sample_seconds;
  s.score_seconds = d.score_seconds;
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
  job.settle = it.accepted().size() == it.samples();
  if (job.settle)
    for (const msg::AcceptedSample& a : it.accepted())
      job.samples.push_back(
          sample_of(it.run_id(), it.version(), wire::read_accepted_sample(a), a.received_unix_s()));
  return job;
}

}  // namespace

bool evaluation_due(const EvaluatorOptions& o, uint32_t version) {
  const bool last =
      o.exit_after_version >= 0 && version == static_cast<uint32_t>(o.exit_after_version);
  return (o.eval_every > 0 && version % static_cast<uint32_t>(o.eval_every) == 0) || last;
}

bool Intake::same_learner(RunState& r, const std::string& run_id, uint64_t learner_id,
                          const char* what) {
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

void Intake::on_catalog(msg::Catalog& c) {
  if (!wanted(c.run_id())) return;
  if (auto ok = wire::check_catalog(c); !ok) return log_once("catalog", ok.error().message);
  runs[c.run_id()].catalog = std::move(c);
}

void Intake::on_weights(const msg::Weights& w) {
  if (!wanted(w.run_id())) return;
  RunState& r = runs[w.run_id()];
  if (!same_learner(r, w.run_id(), w.learner_id(), "weights")) return;
  auto model = wire::read_weights(w);
  if (!model) return log_once("weights", model.error().message);
  r.version = w.version();
  r.tasks = w.tasks();
  // Queued by version as the weights arrive: the next version replaces them on the topic.
  if (evaluation_due(o_, w.version()) && !r.evaluated.count(w.version()) &&
      !r.queued.count(w.version())) {
    r.pending.emplace(w.version(), *model);
    r.queued.insert(w.version());
  }
  r.model = std::move(*model);
}

void Intake::on_trajectory(const msg::Trajectory& t) {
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
  const auto data = wire::read_trajectory(t, t.run_id(), r.model->config, r.model->sampler.steps);
  if (!data) {
    ++report.refused;
    return log_once("refused_" + data.error().kind,
                    "refused a trajectory (" + data.error().kind + "): " + data.error().detail);
  }
  metrics_store::SampleRecord s = sample_of(t.run_id(), t.version(), *data, wire::unix_now());
  if (auto ok = metrics_store::check_sample(s); !ok) return log_once("sample", ok.error().message);
  batch.push_back(std::move(s));
}

void Intake::on_iteration(const msg::Iteration& it) {
  if (!wanted(it.run_id())) return;
  RunState& r = runs[it.run_id()];
  if (!same_learner(r, it.run_id(), it.learner_id(), "iteration records")) return;
  flush();  // live rows of the version go before the record settles it
  r.settled.insert(it.version());
  writer_.push(iteration_job(it));
}

void Intake::on_status(const msg::Status& st) {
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

void Intake::flush() {
  if (batch.empty()) return;
  ArchiveJob job;
  job.kind = ArchiveJob::Kind::kSamples;
  job.samples = std::move(batch);
  batch.clear();
  writer_.push(std::move(job));
}

void Intake::push_actors() {
  ArchiveJob job;
  job.kind = ArchiveJob::Kind::kActors;
  for (const auto& [key, a] : actors) job.actors.push_back(a);
  if (!job.actors.empty()) writer_.push(std::move(job));
}

void Intake::log_once(const std::string& kind, const std::string& message) {
  if (logged_.insert(kind).second)
    std::fprintf(stderr, "dancerl evaluator: %s (logged once)\n", message.c_str());
}

}  // namespace dancerl::evaluator
