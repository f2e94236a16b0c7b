#include "evaluator/policy_archive.hpp"

#include <chrono>
#include <cstdio>

#include "core/physics/tracking_env.hpp"
#include "core/policy/evaluation.hpp"
#include "core/policy/policy_imitator.hpp"
#include "idl/wire/policy_wire.hpp"
#include "storage/corpus/references.hpp"

namespace dancerl::evaluator {

namespace {

constexpr int kWindowFrames = 150;  // 5 s at the corpus's 30 fps, as `dancerl policy eval`

}  // namespace

Result<HeldOutWindows> held_out_windows(const std::string& corpus_dir, int per_clip) {
  auto corpus = corpus::load_corpus(corpus_dir);
  if (!corpus) return std::unexpected(corpus.error());
  auto test = corpus::load_references(*corpus, corpus::Split::kTest);
  if (!test) return std::unexpected(test.error());
  HeldOutWindows out;
  out.height_m = test->height_m;
  for (const motion::Motion& clip : test->clips) {
    const std::vector<motion::Motion> all =
        policy::evaluation_windows(std::span(&clip, 1), kWindowFrames, kWindowFrames);
    // A fixed, evenly spread subset of each clip's windows: every k-th.
    const size_t n = std::min(all.size(), static_cast<size_t>(std::max(1, per_clip)));
    for (size_t i = 0; i < n; ++i) out.windows.push_back(all[i * all.size() / n]);
  }
  if (out.windows.empty())
    return fail_file(corpus_dir, "the test split has no clean clip of " +
                                     std::to_string(kWindowFrames) + " frames to evaluate on");
  return out;
}

Result<metrics_store::EvaluationRecord> evaluate_policy(const control::PolicyModel& model,
                                                        const HeldOutWindows& held_out,
                                                        const std::string& run_id, uint32_t version,
                                                        int threads) {
  const std::string source = "policy weights v" + std::to_string(version);
  auto config = physics::env_config_from_layout(model.observation_layout);
  if (!config) return fail(source + ": " + config.error().message);
  const motion::Skeleton skeleton = motion::make_skeleton(held_out.height_m);
  auto imitator = policy::PolicyImitator::create(model, skeleton, *config, source);
  if (!imitator) return std::unexpected(imitator.error());
  auto e = policy::evaluate_tracking(**imitator, held_out.windows, skeleton, threads);
  if (!e) return std::unexpected(e.error());
  metrics_store::EvaluationRecord rec;
  rec.run_id = run_id;
  rec.version = version;
  rec.samples = e->windows;
  rec.metrics = {{"eval_seconds", e->seconds},
                 {"falls", static_cast<double>(e->falls)},
                 {"mean_body_error_cm", e->mean_body_error_cm},
                 {"mean_r_imit", e->mean_r_imit}};
  rec.finished_unix_s = wire::unix_now();
  return rec;
}

PolicyTracking::PolicyTracking(const PolicyEvaluationOptions& options) : o_(options) {}

PolicyTracking::~PolicyTracking() {
  if (thread_.joinable()) thread_.join();
}

Result<std::unique_ptr<PolicyTracking>> PolicyTracking::create(
    const PolicyEvaluationOptions& options, std::shared_ptr<bus::Participant> participant) {
  std::unique_ptr<PolicyTracking> t(new PolicyTracking(options));
  auto reader = bus::Reader<msg::PolicyWeightsPubSubType>::create(
      std::move(participant), wire::kPolicyWeightsTopic, "weights_reader");
  if (!reader) return std::unexpected(reader.error());
  t->reader_ = std::move(*reader);
  return t;
}

void PolicyTracking::log_once(const std::string& kind, const std::string& message) {
  if (logged_.insert(kind).second)
    std::fprintf(stderr, "dancerl evaluator: %s (logged once)\n", message.c_str());
}

void PolicyTracking::poll() {
  std::vector<msg::PolicyWeights> weights;
  reader_->take(weights);
  for (const msg::PolicyWeights& w : weights) {
    if (!o_.run.empty() && w.run_id() != o_.run) continue;
    Run& r = runs_[w.run_id()];
    if (r.learner_id.empty()) r.learner_id = w.learner_id();
    if (w.learner_id() != r.learner_id) {
      ++conflicts_;
      log_once("conflict " + w.learner_id(),
               "CONFLICT: a second policy learner ('" + w.learner_id() + "') publishes weights " +
                   "under run '" + w.run_id() + "', whose learner is '" + r.learner_id +
                   "': refused");
      continue;
    }
    auto work = wire::read_policy_weights(w);
    if (!work) {
      log_once("policy weights", "refused policy weights: " + work.error().message);
      continue;
    }
    r.version = w.version();
    r.any = true;
    const bool last =
        o_.exit_after_version >= 0 && w.version() == static_cast<uint32_t>(o_.exit_after_version);
    // Queued as the weights arrive: the next version replaces them on the topic.
    const bool due = w.version() == 0 ||
                     (o_.eval_every > 0 && w.version() % static_cast<uint32_t>(o_.eval_every) == 0);
    if ((due || last) && !r.queued.count(w.version())) {
      r.queued.insert(w.version());
      r.pending.emplace(w.version(), std::move(work->model));
    }
  }
  start_next();
}

void PolicyTracking::start_next() {
  if (busy_.load()) return;
  for (auto& [run_id, r] : runs_) {
    if (r.pending.empty()) continue;
    if (!held_out_) held_out_ = held_out_windows(o_.corpus_dir, o_.windows_per_track);
    if (thread_.joinable()) thread_.join();
    auto first = r.pending.begin();
    const uint32_t version = first->first;
    control::PolicyModel model = std::move(first->second);
    r.pending.erase(first);
    busy_.store(true);
    thread_ = std::thread([this, run = run_id, version, model = std::move(model)] {
      Result<metrics_store::EvaluationRecord> rec =
          *held_out_ ? evaluate_policy(model, **held_out_, run, version, o_.threads)
                     : Result<metrics_store::EvaluationRecord>(std::unexpected(held_out_->error()));
      std::lock_guard lock(mutex_);
      result_ = Finished{run, version, std::move(rec)};
      busy_.store(false);
    });
    return;
  }
}

std::optional<Result<metrics_store::EvaluationRecord>> PolicyTracking::take() {
  std::optional<Finished> done;
  {
    std::lock_guard lock(mutex_);
    done = std::move(result_);
    result_.reset();
  }
  if (!done) return std::nullopt;
  runs_[done->run].evaluated.insert(done->version);  // tried: a failure is counted, not retried
  start_next();
  return std::move(done->record);
}

int64_t PolicyTracking::holds(const std::string& run) const {
  const auto r = runs_.find(run);
  return r == runs_.end() || !r->second.any ? -1 : static_cast<int64_t>(r->second.version);
}

int64_t PolicyTracking::waiting() const {
  int64_t n = busy_.load() ? 1 : 0;
  for (const auto& [run_id, r] : runs_) n += static_cast<int64_t>(r.pending.size());
  return n;
}

bool PolicyTracking::finished(uint32_t version) const {
  if (busy_.load()) return false;
  for (const auto& [run_id, r] : runs_)
    if (r.any && r.version >= version && r.evaluated.count(version) && r.pending.empty())
      return true;
  return false;
}

void archive_policy_evaluations(PolicyTracking& tracking, ArchiveWriter& writer, int64_t& failed,
                                bool verbose) {
  tracking.poll();
  auto done = tracking.take();
  if (!done) return;
  if (!*done) {
    ++failed;
    std::fprintf(stderr, "dancerl evaluator: ARCHIVE INCOMPLETE: policy evaluation failed: %s\n",
                 done->error().message.c_str());
    return;
  }
  if (verbose)
    std::fprintf(stderr, "dancerl evaluator: evaluated policy v%lld of %s\n",
                 static_cast<long long>((*done)->version), (*done)->run_id.c_str());
  ArchiveJob job;
  job.kind = ArchiveJob::Kind::kEvaluation;
  job.evaluation = std::move(**done);
  writer.push(std::move(job));
}

}  // namespace dancerl::evaluator
