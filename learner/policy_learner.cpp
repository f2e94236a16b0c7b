#include "learner/policy_learner.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "core/control/training_state.hpp"
#include "core/physics/tracking_env.hpp"
#include "core/policy/serial_trainer.hpp"
#include "idl/bus/bus.hpp"
#include "idl/policyPubSubTypes.h"
#include "idl/rlPubSubTypes.h"
#include "idl/statusPubSubTypes.h"
#include "idl/wire/policy_wire.hpp"
#include "learner/last_iteration.hpp"
#include "learner/policy_record.hpp"
#include "storage/corpus/references.hpp"

namespace dancerl::learner {

namespace {

namespace fs = std::filesystem;
using nn::Matrix;

Result<policy::ReferenceSet> load_training_clips(const std::string& dir) {
  auto corpus = corpus::load_corpus(dir);
  if (!corpus) return std::unexpected(corpus.error());
  return corpus::load_references(*corpus, corpus::Split::kTrain);
}

policy::NetworkConfig networks_of(const PolicyLearnerOptions& o) {
  policy::NetworkConfig n;
  if (o.tiny) n = policy::tiny_networks();
  if (!o.amp) n.disc_hidden.clear();
  return n;
}

// The run's state: a new one, or the saved one (its run and environment checked).
Result<control::TrainingState> start_state(const PolicyLearnerOptions& o, const std::string& path,
                                           physics::TrackingEnvConfig& env_config,
                                           const policy::ReferenceSet& clips,
                                           const Matrix<float>& real) {
  if (o.resume) {
    auto state = control::load_training_state(path);
    if (!state) return state;
    const policy::RunInfo info = policy::run_info_from_bytes(state->extra);
    if (info.run_id != o.run)
      return fail_file(path, "belongs to run '" + info.run_id + "', not '" + o.run + "'");
    if (auto s = policy::take_state_dynamics(*state, o.physics_hz, o.residual_force_max_bw,
                                             env_config, path);
        !s)
      return std::unexpected(s.error());
    if (auto s = policy::check_state_environment(*state, env_config, clips.height_m, path); !s)
      return std::unexpected(s.error());
    return state;
  }
  if (fs::exists(path))
    return fail_file(
        path, "exists: pass --resume to continue run '" + o.run + "', or choose another --run");
  auto state = policy::new_training_state(networks_of(o), env_config, clips, real, o.seed);
  if (!state) return state;
  // The learner's identity: the run, the seed and when it started, kept by --resume.
  const policy::RunInfo info{.run_id = o.run,
                             .learner_id = wire::process_id() + "@" +
                                           std::to_string(static_cast<int64_t>(wire::unix_now()))};
  state->extra = policy::run_info_to_bytes(info);
  return state;
}

// The rollouts of one version, one per task: accepts the first valid rollout of each task and
// counts every other by why it was dropped.
class Collector {
 public:
  Collector(const std::string& run, const std::string& learner_id, uint32_t version,
            const wire::PolicyWork& work, const wire::RolloutShape& shape)
      : run_(run),
        learner_id_(learner_id),
        version_(version),
        work_(work),
        shape_(shape),
        slots_(work.tasks.size()),
        origins_(work.tasks.size()) {}

  // Takes one message; true when it was accepted.
  bool offer(const msg::Rollout& m) {
    if (m.run_id() != run_) return drop("run", "run '" + m.run_id() + "'");
    if (m.learner_id() != learner_id_)
      return drop("learner", "made with weights of learner '" + m.learner_id() + "'");
    if (m.version() != version_) return drop("stale", "version " + std::to_string(m.version()));
    if (m.task_id() >= slots_.size()) return drop("task", "task " + std::to_string(m.task_id()));
    if (slots_[m.task_id()]) return drop("duplicate", "task " + std::to_string(m.task_id()));
    if (m.seed() != work_.tasks[m.task_id()].seed())
      return drop("seed", "task " + std::to_string(m.task_id()));
    wire::Refusal refusal;
    auto r = wire::read_rollout(m, run_, shape_, refusal);
    if (!r) return drop(refusal.kind, refusal.detail);
    slots_[m.task_id()] = std::move(*r);
    origins_[m.task_id()] = {m.actor_id(), wire::unix_now()};
    ++accepted_;
    return true;
  }

  bool complete() const { return accepted_ == slots_.size(); }
  size_t accepted() const { return accepted_; }
  std::vector<uint32_t> done() const {
    std::vector<uint32_t> ids;
    for (size_t k = 0; k < slots_.size(); ++k)
      if (slots_[k]) ids.push_back(static_cast<uint32_t>(k));
    return ids;
  }
  std::vector<policy::Rollout> take() {
    std::vector<policy::Rollout> out;
    for (auto& s : slots_) out.push_back(std::move(*s));
    return out;
  }
  // Who sent each accepted rollout (task order, as take()).
  const std::vector<RolloutOrigin>& origins() const { return origins_; }
  const std::map<std::string, int64_t>& dropped() const { return dropped_; }

 private:
  bool drop(const std::string& kind, const std::string& detail) {
    if (++dropped_[kind] == 1)
      std::fprintf(
          stderr,
          "dancerl policy-learner: dropped a rollout (%s): %s (logged once per kind and version)\n",
          kind.c_str(), detail.c_str());
    return false;
  }

  std::string run_, learner_id_;
  uint32_t version_;
  const wire::PolicyWork& work_;
  wire::RolloutShape shape_;
  std::vector<std::optional<policy::Rollout>> slots_;
  std::vector<RolloutOrigin> origins_;
  size_t accepted_ = 0;
  std::map<std::string, int64_t> dropped_;
};

struct Bus {
  std::shared_ptr<bus::Participant> participant;
  std::unique_ptr<bus::Writer<msg::MotionCatalogPubSubType>> motions;
  std::unique_ptr<bus::Writer<msg::PolicyWeightsPubSubType>> weights;
  std::unique_ptr<bus::Writer<msg::ProgressPubSubType>> progress;
  std::unique_ptr<bus::Writer<msg::IterationPubSubType>> iterations;
  std::unique_ptr<bus::Writer<msg::StatusPubSubType>> status;
  std::unique_ptr<bus::Reader<msg::RolloutPubSubType>> rollouts;
  std::unique_ptr<bus::Reader<msg::StatusPubSubType>> statuses;
};

Result<Bus> open_bus(const PolicyLearnerOptions& o) {
  Bus b;
  auto p = bus::Participant::create(
      {.domain = o.domain, .name = "dancerl policy-learner", .security = o.security});
  if (!p) return std::unexpected(p.error());
  b.participant = *p;
  auto motions = bus::Writer<msg::MotionCatalogPubSubType>::create(
      b.participant, wire::kMotionsTopic, "catalog_writer");
  if (!motions) return std::unexpected(motions.error());
  auto weights = bus::Writer<msg::PolicyWeightsPubSubType>::create(
      b.participant, wire::kPolicyWeightsTopic, "weights_writer");
  if (!weights) return std::unexpected(weights.error());
  auto progress = bus::Writer<msg::ProgressPubSubType>::create(
      b.participant, wire::kPolicyProgressTopic, "progress_writer");
  if (!progress) return std::unexpected(progress.error());
  auto iterations = bus::Writer<msg::IterationPubSubType>::create(
      b.participant, wire::kIterationsTopic, "iteration_writer");
  if (!iterations) return std::unexpected(iterations.error());
  auto status = bus::Writer<msg::StatusPubSubType>::create(b.participant, wire::kStatusTopic,
                                                           "status_writer");
  if (!status) return std::unexpected(status.error());
  auto rollouts = bus::Reader<msg::RolloutPubSubType>::create(b.participant, wire::kRolloutsTopic,
                                                              "trajectory_reader");
  if (!rollouts) return std::unexpected(rollouts.error());
  b.motions = std::move(*motions);
  b.weights = std::move(*weights);
  b.progress = std::move(*progress);
  b.iterations = std::move(*iterations);
  b.status = std::move(*status);
  b.rollouts = std::move(*rollouts);
  auto statuses = bus::Reader<msg::StatusPubSubType>::create(b.participant, wire::kStatusTopic,
                                                             "status_reader");
  if (!statuses) return std::unexpected(statuses.error());
  b.statuses = std::move(*statuses);
  return b;
}

msg::Progress progress_message(const std::string& run, uint32_t version, size_t tasks,
                               const std::vector<uint32_t>& done) {
  msg::Progress p;
  p.run_id(run);
  p.version(version);
  p.tasks(static_cast<uint32_t>(tasks));
  p.done(done);
  return p;
}

// Waits until an evaluator of `run` says on the status topic that it holds weights `version`
// or newer, at most `seconds`, or until stopped; says so when it gives up.
void hold_for_evaluator(bus::Reader<msg::StatusPubSubType>& statuses, const std::string& run,
                        double seconds, uint32_t version, const std::atomic<bool>& stop) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!stop.load() && std::chrono::steady_clock::now() < deadline) {
    statuses.wait(std::chrono::milliseconds(100));
    std::vector<msg::Status> seen;
    statuses.take(seen);
    for (const msg::Status& st : seen)
      if (st.role() == "evaluator" && st.run_id() == run &&
          st.weights_version() >= static_cast<int64_t>(version))
        return;
  }
  if (!stop.load())
    std::fprintf(stderr,
                 "dancerl policy-learner: no evaluator took version %u within %g s; going on "
                 "without\n",
                 version, seconds);
}

// Heartbeats on dancerl/status from their own thread (an update takes seconds).
class Heart {
 public:
  Heart(bus::Writer<msg::StatusPubSubType>& writer, std::string run)
      : writer_(writer), run_(std::move(run)) {
    thread_ = std::thread([this] {
      uint64_t seq = 0;
      while (beating_.load()) {
        wire::Counters now;
        {
          std::lock_guard lock(mutex_);
          now = counters_;
        }
        (void)writer_.write(wire::make_status(run_, "learner", seq++, version_.load(),
                                              updating_.load() ? "updating" : "collecting", now));
        for (int i = 0; i < 10 && beating_.load(); ++i)
          std::this_thread::sleep_for(std::chrono::milliseconds(100));
      }
    });
  }
  ~Heart() {
    beating_.store(false);
    thread_.join();
  }
  void set(uint32_t version, bool updating, wire::Counters counters) {
    version_.store(version);
    updating_.store(updating);
    std::lock_guard lock(mutex_);
    counters_ = std::move(counters);
  }

 private:
  bus::Writer<msg::StatusPubSubType>& writer_;
  std::string run_;
  std::atomic<bool> beating_{true}, updating_{false};
  std::atomic<uint32_t> version_{0};
  std::mutex mutex_;
  wire::Counters counters_;
  std::thread thread_;
};

}  // namespace

Result<PolicyLearnerReport> run_policy_learner(const PolicyLearnerOptions& o,
                                               const std::atomic<bool>& stop,
                                               const PolicyIterationCallback& on_iteration) {
  if (o.run.empty()) return fail("policy-learner: --run is required");
  if (o.rollouts_per_iteration < 1 || o.steps < 1 || o.episode_steps < 1)
    return fail("policy-learner: rollouts, steps and episode steps must be positive");
  if (!(o.style_weight >= 0 && o.style_weight <= 1))
    return fail("policy-learner: --style-weight must be in [0, 1]");
  const std::string state_path =
      o.state.empty() ? (fs::path("runs") / o.run / "policy.state").string() : o.state;
  const std::string model_path = (fs::path(state_path).parent_path() / "policy.model").string();
  auto clips = load_training_clips(o.corpus_dir);
  if (!clips) return std::unexpected(clips.error());
  auto real = policy::reference_transitions(*clips);
  if (!real) return std::unexpected(real.error());
  physics::TrackingEnvConfig env_config;
  env_config.root_pd = o.root_pd;
  // As the layout records them: what the actors rebuild from it.
  env_config = policy::with_requested_dynamics(env_config, o.physics_hz, o.residual_force_max_bw);
  auto state = start_state(o, state_path, env_config, *clips, *real);
  if (!state) return std::unexpected(state.error());
  std::error_code ec;
  fs::create_directories(fs::path(state_path).parent_path(), ec);
  policy::RunInfo info = policy::run_info_from_bytes(state->extra);
  auto save = [&]() -> Status {
    state->extra = policy::run_info_to_bytes(info);
    if (auto s = control::save_training_state(state_path, *state); !s) return s;
    return control::save_policy_model(model_path, state->policy_model());
  };

  auto bus = open_bus(o);
  if (!bus) return std::unexpected(bus.error());
  if (auto w = bus->motions->write(wire::make_motion_catalog(o.run, *clips)); !w)
    return std::unexpected(w.error());
  // The record of the iteration that made the saved state, once more (learner/last_iteration.hpp).
  if (o.resume)
    if (auto last = load_last_iteration(state_path, o.run, static_cast<uint32_t>(state->iteration)))
      (void)bus->iterations->write(*last);
  Heart heart(*bus->status, o.run);

  policy::TrainerConfig trainer;
  trainer.style_weight = o.amp ? o.style_weight : 0.0;
  trainer.goal_weight = o.amp ? 1.0 - o.style_weight : 1.0;
  trainer.ppo.policy_adam.learning_rate = o.learning_rate;
  if (o.tiny) policy::use_tiny_batches(trainer);
  const std::vector<std::pair<std::string, double>> params = {
      {"rollouts_per_iteration", static_cast<double>(o.rollouts_per_iteration)},
      {"steps", static_cast<double>(o.steps)},
      {"episode_steps", static_cast<double>(o.episode_steps)},
      {"lr", o.learning_rate},
      {"style_weight", trainer.style_weight},
      {"root_pd", o.root_pd ? 1.0 : 0.0},
      {"physics_hz", env_config.physics_hz},
      {"residual_force_max_bw", env_config.residual_force_max_bw},
      {"seed", static_cast<double>(state->rng.seed)}};
  PolicyLearnerReport report;
  while ((o.iterations == 0 || state->iteration < o.iterations) && !stop.load()) {
    const auto t0 = std::chrono::steady_clock::now();
    const uint32_t version = static_cast<uint32_t>(state->iteration);
    wire::PolicyWork work;
    work.version = version;
    work.learner_id = info.learner_id;
    work.model = state->policy_model();
    work.rollout = {.steps = o.steps, .max_episode_steps = o.episode_steps};
    for (int k = 0; k < o.rollouts_per_iteration; ++k) {
      msg::RolloutTask t;
      t.id(static_cast<uint32_t>(k));
      t.seed(policy::rollout_seed(state->rng.seed, state->iteration, static_cast<uint32_t>(k)));
      work.tasks.push_back(t);
    }
    if (auto w = bus->weights->write(wire::make_policy_weights(o.run, work)); !w)
      return std::unexpected(w.error());
    if (report.iterations == 0 && o.wait_for_evaluator_s > 0)
      hold_for_evaluator(*bus->statuses, o.run, o.wait_for_evaluator_s, version, stop);
    const wire::RolloutShape shape{state->policy_config.observations, state->policy_config.actions,
                                   state->discriminator_config ? state->discriminator_config->in / 2
                                                               : physics::kAmpFeatureSize,
                                   o.steps};
    Collector collector(o.run, info.learner_id, version, work, shape);
    (void)bus->progress->write(progress_message(o.run, version, work.tasks.size(), {}));
    while (!collector.complete() && !stop.load()) {
      heart.set(version, false,
                {{"collected", static_cast<double>(collector.accepted())},
                 {"needed", static_cast<double>(work.tasks.size())},
                 {"iterations", static_cast<double>(report.iterations)}});
      bus->rollouts->wait(std::chrono::milliseconds(200));
      std::vector<msg::Rollout> messages;
      bus->rollouts->take(messages);
      bool accepted = false;
      for (const msg::Rollout& m : messages) accepted = collector.offer(m) || accepted;
      if (accepted)
        (void)bus->progress->write(
            progress_message(o.run, version, work.tasks.size(), collector.done()));
    }
    for (const auto& [kind, n] : collector.dropped()) report.dropped += n;
    if (!collector.complete()) break;  // stopped while collecting: the version is redone on resume
    heart.set(version, true, {{"iterations", static_cast<double>(report.iterations)}});
    const std::vector<policy::Rollout> rollouts = collector.take();
    auto stats = policy::train_iteration(trainer, *state, rollouts, *real);
    if (!stats) return std::unexpected(stats.error());
    stats->wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    info.steps += stats->steps;
    info.wall_s += stats->wall_seconds;
    report.accepted += static_cast<int64_t>(rollouts.size());
    ++report.iterations;

    PolicyRecordInput record{.run_id = o.run,
                             .learner_key = wire::policy_learner_key(info.learner_id),
                             .version = version,
                             .stats = &*stats,
                             .rollouts = rollouts,
                             .origins = collector.origins(),
                             .dropped = {collector.dropped().begin(), collector.dropped().end()},
                             .params = params};
    msg::Iteration it = policy_iteration_record(record, wire::unix_now());
    (void)bus->iterations->write(it);
    save_last_iteration(state_path, it);
    // The record reaches the evaluator before the next version's work reaches the actors (up
    // to 1 s; no matched evaluator: at once), so that a learner killed while they collect
    // does not take an unacknowledged record with it.
    (void)bus->iterations->dds()->wait_for_acknowledgments({1, 0});
    if (o.checkpoint_every > 0 && state->iteration % o.checkpoint_every == 0)
      if (auto s = save(); !s) return std::unexpected(s.error());
    if (on_iteration) {
      int64_t dropped = 0;
      for (const auto& [kind, n] : collector.dropped()) dropped += n;
      on_iteration(PolicyIterationSummary{*stats, dropped});
    }
  }
  if (auto s = save(); !s) return std::unexpected(s.error());
  // The last version, without work: the evaluator's held-out evaluation of the policy the run
  // ends with (actors only idle on it; a resumed run replaces it with its tasks).
  if (!stop.load() && o.iterations > 0 && state->iteration >= o.iterations) {
    wire::PolicyWork last;
    last.version = static_cast<uint32_t>(state->iteration);
    last.learner_id = info.learner_id;
    last.model = state->policy_model();
    last.rollout = {.steps = o.steps, .max_episode_steps = o.episode_steps};
    if (auto w = bus->weights->write(wire::make_policy_weights(o.run, last)); !w)
      return std::unexpected(w.error());
    if (o.wait_for_evaluator_s > 0)
      hold_for_evaluator(*bus->statuses, o.run, o.wait_for_evaluator_s, last.version, stop);
    (void)bus->weights->dds()->wait_for_acknowledgments({10, 0});
  }
  // Let the evaluator take the last iteration record before the writers go.
  (void)bus->iterations->dds()->wait_for_acknowledgments({10, 0});
  report.iteration = state->iteration;
  report.interrupted = stop.load();
  return report;
}

}  // namespace dancerl::learner
