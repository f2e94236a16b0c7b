#include "learner/learner.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <numeric>
#include <optional>
#include <random>
#include <set>
#include <thread>

#include "core/common/binary_io.hpp"
#include "core/music/features.hpp"
#include "core/nn/random.hpp"
#include "idl/bus/bus.hpp"
#include "idl/rlPubSubTypes.h"
#include "idl/statusPubSubTypes.h"
#include "idl/wire/wire.hpp"
#include "learner/advantage.hpp"
#include "learner/iteration.hpp"
#include "learner/last_iteration.hpp"
#include "learner/rl_state.hpp"
#include "learner/rl_update.hpp"
#include "learner/style_prior.hpp"
#include "storage/corpus/manifest.hpp"

namespace dancerl::learner {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

constexpr uint64_t kShuffleStream = 0x5f1eULL;

// Waits until an evaluator of the run says (on the status topic) that it has taken weights
// `version` or newer, at most `seconds`, or until stopped; says so when it gives up.
void hold_for_evaluator(const std::shared_ptr<bus::Participant>& participant, const std::string& run, double seconds,
                        uint32_t version, const std::atomic<bool>& stop) {
  auto statuses = bus::Reader<msg::StatusPubSubType>::create(participant, wire::kStatusTopic, "status_reader");
  if (!statuses) {
    std::fprintf(stderr, "dancerl learner: cannot wait for an evaluator: %s\n", statuses.error().message.c_str());
    return;
  }
  const auto deadline = Clock::now() + std::chrono::duration<double>(seconds);
  std::vector<msg::Status> seen;
  while (!stop.load() && Clock::now() < deadline) {
    (void)(*statuses)->wait(std::chrono::milliseconds(100));
    seen.clear();
    (*statuses)->take(seen);
    for (const msg::Status& st : seen)
      if (st.role() == "evaluator" && st.run_id() == run && st.weights_version() >= static_cast<int64_t>(version))
        return;
  }
  if (!stop.load())
    std::fprintf(stderr, "dancerl learner: no evaluator took version %u within %g s; going on without\n", version,
                 seconds);
}

}  // namespace

std::optional<double> anti_freezing_reward(const std::string& source, double r_anti,
                                           const std::vector<std::pair<std::string, double>>& metrics) {
  if (source == "r_anti") return r_anti;
  const auto& sources = anti_freezing_sources();
  if (std::find(sources.begin(), sources.end(), source) == sources.end()) return std::nullopt;
  return find_metric(metrics, source);
}

std::optional<double> imitation_reward(const std::string& source, double r_imit,
                                       const std::vector<std::pair<std::string, double>>& metrics) {
  if (source == "r_imit") return r_imit;
  const char* name = source == "penetration" ? "penetration_rate" : source == "self_contact" ? "self_contact_force" : nullptr;
  if (name == nullptr) return std::nullopt;
  const std::optional<double> value = find_metric(metrics, name);
  return value ? std::optional<double>(-*value) : std::nullopt;
}

std::vector<double> shuffled_within_tracks(const std::vector<std::string>& track_ids,
                                           const std::vector<double>& advantages, uint64_t seed) {
  std::map<std::string, std::vector<size_t>> by_track;
  for (size_t i = 0; i < track_ids.size(); ++i) by_track[track_ids[i]].push_back(i);
  std::vector<double> out = advantages;
  uint64_t counter = 0;
  for (const auto& [id, slots] : by_track) {
    std::vector<size_t> order = slots;
    for (size_t j = order.size(); j-- > 1;)
      std::swap(order[j], order[nn::random_bits(seed, kShuffleStream, counter++) % (j + 1)]);
    for (size_t k = 0; k < slots.size(); ++k) out[slots[k]] = advantages[order[k]];
  }
  return out;
}

namespace {

// The state the run starts from: the saved one (--resume), or the base model's sampling
// weights with a fresh optimizer (a new run).
Result<RlState> start_state(const LearnerOptions& o, const std::string& state_path) {
  RlState rl;
  if (o.resume) {
    auto loaded = load_rl_state(state_path);
    if (!loaded) return std::unexpected(loaded.error());
    if (loaded->run_id != o.run)
      return fail_file(state_path, "belongs to run '" + loaded->run_id + "', not '" + o.run + "'");
    rl = std::move(*loaded);
  } else {
    if (std::filesystem::exists(state_path))
      return fail_file(state_path, "exists: pass --resume to continue run '" + o.run +
                                       "', or choose another --run");
    auto base = diffusion::load_checkpoint(o.base);
    if (!base) return std::unexpected(base.error());
    if (!o.preset.empty()) {
      auto preset = diffusion::DenoiserConfig::preset(o.preset);
      if (!preset) return std::unexpected(preset.error());
      if (auto same = diffusion::check_config(*base, *preset, o.base); !same) return std::unexpected(same.error());
    }
    rl.run_id = o.run;
    rl.seed = o.seed;
    rl.version = 0;
    rl.model = std::move(*base);
    // Fine-tuning starts from the weights the base model samples with (its EMA).
    const std::span<const float> start = rl.model.inference_params();
    rl.model.state.params.assign(start.begin(), start.end());
    rl.model.state.ema.clear();
    rl.model.state.adam = nn::AdamState<float>::zeros(static_cast<Index>(rl.model.state.params.size()));
    rl.model.state.step = 0;
  }
  // The identity of this learner on the topics (Weights::learner_id), kept in the state: a
  // random draw that touches neither the model nor the run's seeds.
  while (rl.learner_id == 0)
    rl.learner_id = (static_cast<uint64_t>(std::random_device{}()) << 32) ^ std::random_device{}();
  return rl;
}

// The learner's writers and readers.
struct Topics {
  std::shared_ptr<bus::Participant> participant;
  std::unique_ptr<bus::Writer<msg::CatalogPubSubType>> catalog;
  std::unique_ptr<bus::Writer<msg::WeightsPubSubType>> weights;
  std::unique_ptr<bus::Writer<msg::ProgressPubSubType>> progress;
  std::unique_ptr<bus::Writer<msg::IterationPubSubType>> iterations;
  std::unique_ptr<bus::Reader<msg::TrajectoryPubSubType>> trajectories;
  std::unique_ptr<bus::Writer<msg::StatusPubSubType>> status;
};

Result<Topics> open_topics(const LearnerOptions& o) {
  Topics t;
  auto participant = bus::Participant::create({.domain = o.domain, .name = "dancerl learner", .security = o.security});
  if (!participant) return std::unexpected(participant.error());
  t.participant = *participant;
  auto catalog_writer = bus::Writer<msg::CatalogPubSubType>::create(*participant, wire::kCatalogTopic, "catalog_writer");
  if (!catalog_writer) return std::unexpected(catalog_writer.error());
  t.catalog = std::move(*catalog_writer);
  auto weights_writer = bus::Writer<msg::WeightsPubSubType>::create(*participant, wire::kWeightsTopic, "weights_writer");
  if (!weights_writer) return std::unexpected(weights_writer.error());
  t.weights = std::move(*weights_writer);
  auto progress_writer = bus::Writer<msg::ProgressPubSubType>::create(*participant, wire::kProgressTopic, "progress_writer");
  if (!progress_writer) return std::unexpected(progress_writer.error());
  t.progress = std::move(*progress_writer);
  auto iteration_writer = bus::Writer<msg::IterationPubSubType>::create(*participant, wire::kIterationsTopic, "iteration_writer");
  if (!iteration_writer) return std::unexpected(iteration_writer.error());
  t.iterations = std::move(*iteration_writer);
  auto trajectory_reader = bus::Reader<msg::TrajectoryPubSubType>::create(*participant, wire::kTrajectoriesTopic, "trajectory_reader");
  if (!trajectory_reader) return std::unexpected(trajectory_reader.error());
  t.trajectories = std::move(*trajectory_reader);
  auto status_writer = bus::Writer<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_writer");
  if (!status_writer) return std::unexpected(status_writer.error());
  t.status = std::move(*status_writer);
  return t;
}

// Heartbeats from their own thread (a gradient step takes seconds), once a second, with what
// the collecting loop sets: the version shown, collecting or updating, the counters.
class Heartbeat {
 public:
  Heartbeat(const std::string& run, bus::Writer<msg::StatusPubSubType>& writer, uint32_t version)
      : version(version), thread_([this, run, &writer] {
          uint64_t seq = 0;
          while (beating_.load()) {
            wire::Counters now;
            {
              std::lock_guard lock(mutex_);
              now = counters_;
            }
            const msg::Status s =
                wire::make_status(run, "learner", seq++, this->version.load(),
                                  updating.load() ? "updating" : "collecting", now);
            (void)writer.write(s);
            for (int i = 0; i < 10 && beating_.load(); ++i)
              std::this_thread::sleep_for(std::chrono::milliseconds(100));
          }
        }) {}
  ~Heartbeat() {
    beating_.store(false);
    if (thread_.joinable()) thread_.join();
  }
  void set_counters(wire::Counters counters) {
    std::lock_guard lock(mutex_);
    counters_ = std::move(counters);
  }
  std::atomic<uint32_t> version;
  std::atomic<bool> updating{false};

 private:
  std::atomic<bool> beating_{true};
  std::mutex mutex_;
  wire::Counters counters_;
  std::thread thread_;  // last: starts once the rest is there
};

// Collects one valid trajectory per task of `collection` from the topic until it is complete
// or stopped; tells the actors every task accepted (`progress`); `counters` after each take.
void collect(Topics& bus, Collection& collection, msg::Progress& progress, int64_t& received,
             const std::atomic<bool>& stop, const std::function<void()>& counters) {
  std::vector<msg::Trajectory> incoming;
  while (!collection.complete() && !stop.load()) {
    if (!bus.trajectories->wait(std::chrono::milliseconds(200))) continue;
    incoming.clear();
    bus.trajectories->take(incoming);
    received += static_cast<int64_t>(incoming.size());
    bool changed = false;
    for (const msg::Trajectory& t : incoming)
      if (collection.offer(t)) {
        progress.done().push_back(t.task_id());
        changed = true;
      }
    if (changed) (void)bus.progress->write(progress);
    counters();
  }
}

// Let late readers take the last weights, and the evaluator the last iteration record,
// before the participant goes (a reliable sample not yet acknowledged dies with it). A
// learner resumed for a short run can end before the evaluator has even matched its
// record writer (acknowledgments are then "complete" at once): give it up to 3 s to match.
// The weights get 2 s (an actor killed earlier stays matched until its lease ends and never
// acknowledges); the record up to 10 s, as it is the evaluator's only copy (one sent before
// the reader had matched arrives with a later heartbeat: ClusterFaults.LearnerKilledThenResumed
// under CI load). Each returns as soon as every matched reader has acknowledged.
void let_readers_take_the_last(Topics& bus) {
  for (int i = 0; i < 30 && bus.iterations->matched() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  (void)bus.weights->dds()->wait_for_acknowledgments({2, 0});
  (void)bus.iterations->dds()->wait_for_acknowledgments({10, 0});
}

// The run's dance prior when it has a style weight: its saved one, --style-prior's or fresh.
Result<std::optional<StylePrior>> open_style_prior(const LearnerOptions& o, const RlState& rl,
                                                   const std::string& state_path) {
  if (o.style_weight <= 0) return std::optional<StylePrior>();
  auto opened = StylePrior::open(o.corpus_dir, rl.style_prior, state_path, o.style_prior, rl.seed);
  if (!opened) return std::unexpected(opened.error());
  return std::optional<StylePrior>(std::move(*opened));
}

// The dance prior in the state (for --resume) and on its own beside it, runs/RUN/style.prior
// (for --style-prior of a later run).
Status save_style_prior(const StylePrior& style, const std::string& state_path, RlState& rl) {
  rl.style_prior = control::dance_prior_to_bytes(style.prior());
  const auto path = std::filesystem::path(state_path).parent_path() / "style.prior";
  return write_file_atomic(path.string(), rl.style_prior);
}

// The dance prior's step on the collected samples: their r_style among their metrics
// (nothing without a prior).
Result<std::optional<StyleStep>> style_rewards(std::optional<StylePrior>& style, Collection& collection,
                                               nn::ThreadPool& pool) {
  if (!style) return std::optional<StyleStep>();
  auto made = style->step(collection.motions(), &pool);
  if (!made) return std::unexpected(made.error());
  for (size_t i = 0; i < made->rewards.size(); ++i) collection.add_metric(i, "r_style", made->rewards[i]);
  return std::optional<StyleStep>(std::move(*made));
}

// The dance prior's figures of the iteration (its D's steps on the iteration's samples).
void add_style_metrics(msg::Iteration& it, const StyleStep& step) {
  std::vector<msg::NamedValue> metrics = it.metrics();
  for (const auto& [name, value] : {std::pair{"style_disc_loss", step.train.loss},
                                    std::pair{"style_disc_penalty", step.train.gradient_penalty},
                                    std::pair{"style_disc_real", step.train.real_mean},
                                    std::pair{"style_disc_fake", step.train.fake_mean},
                                    std::pair{"style_disc_accuracy", step.train.accuracy},
                                    std::pair{"style_warmup_steps", static_cast<double>(step.warmup_steps)}}) {
    msg::NamedValue v;
    v.name(name);
    v.value(value);
    metrics.push_back(std::move(v));
  }
  it.metrics(std::move(metrics));
}

}  // namespace

Result<LearnerReport> run_learner(const LearnerOptions& o, const std::atomic<bool>& stop,
                                  const IterationCallback& on_iteration) {
  const auto sources = check_learner_options(o);
  if (!sources) return std::unexpected(sources.error());
  const std::string state_path =
      o.state.empty() ? (std::filesystem::path("runs") / o.run / "learner.state").string()
                      : o.state;
  auto started = start_state(o, state_path);
  if (!started) return std::unexpected(started.error());
  RlState& rl = *started;
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(state_path).parent_path(), ec);

  auto music = load_music(o.corpus_dir, o.run);
  if (!music) return std::unexpected(music.error());
  // --style-weight: the dance prior, trained as samples arrive (a --style-prior file that does
  // not fit the motion layout is refused here, before the learner joins the domain).
  auto style = open_style_prior(o, rl, state_path);
  if (!style) return std::unexpected(style.error());
  auto topics = open_topics(o);
  if (!topics) return std::unexpected(topics.error());
  Topics& bus = *topics;

  if (auto w = bus.catalog->write(music->catalog); !w) return std::unexpected(w.error());
  if (o.resume)
    if (auto last = load_last_iteration(state_path, o.run, rl.version))
      (void)bus.iterations->write(*last);

  const diffusion::Denoiser<float> model(rl.model.config);
  nn::ThreadPool pool(o.threads);
  diffusion::SamplerConfig sampler{.steps = o.ddim_steps, .eta = o.eta, .guidance = o.guidance};
  UpdateConfig update;
  update.adam.learning_rate = o.learning_rate;
  update.max_grad_norm = o.max_grad_norm;
  update.skip_final_steps = o.skip_final_steps;
  RewardTerms terms(o, rl);

  Heartbeat shown(o.run, *bus.status, rl.version);

  const NamedValues params = run_params(o, rl, *sources);
  wire::WireModel wire_model;
  wire_model.config = rl.model.config;
  wire_model.motion_normalizer = rl.model.normalizer;
  wire_model.music_normalizer = rl.model.music_normalizer;
  wire_model.sampler = sampler;
  wire_model.score_steps = actor_score_steps(o, model.parameter_count());

  LearnerReport report;
  DropLog drops;
  int64_t received = 0;
  // Collected of needed for the current version, iterations done, drops by reason and by actor.
  auto set_counters = [&](size_t collected, size_t needed) {
    wire::Counters c = {{"iterations", static_cast<double>(report.iterations)},
                        {"collected", static_cast<double>(collected)},
                        {"needed", static_cast<double>(needed)},
                        {"received", static_cast<double>(received)}};
    for (const auto& [kind, n] : drops.total)
      c.emplace_back("dropped." + kind, static_cast<double>(n));
    for (const auto& [actor_id, n] : drops.by_actor)
      c.emplace_back("rejected." + actor_id, static_cast<double>(n));
    shown.set_counters(std::move(c));
  };
  auto save = [&]() -> Status {
    terms.save_to(rl);
    rl.model.state.step = rl.version;
    if (*style)
      if (auto saved = save_style_prior(**style, state_path, rl); !saved) return saved;
    return save_rl_state(state_path, rl);
  };

  // The new versions to publish: --until-version counts the saved ones, --iterations does not.
  const int wanted = o.until_version > 0
                         ? std::max(0, o.until_version - static_cast<int>(rl.version))
                         : o.iterations;
  const bool bounded = o.until_version > 0 || o.iterations > 0;
  int iterations = 0;
  while (true) {
    // Publish the current version and its work.
    const auto t_publish = Clock::now();
    const std::vector<msg::Task> tasks = make_tasks(*music, o, rl.seed, rl.version);
    wire_model.params = rl.model.state.params;
    msg::Weights weights = wire::make_weights(o.run, rl.version, wire_model, tasks);
    weights.learner_id(rl.learner_id);
    if (auto w = bus.weights->write(weights); !w) return std::unexpected(w.error());
    msg::Progress progress;
    progress.run_id(o.run);
    progress.version(rl.version);
    progress.tasks(static_cast<uint32_t>(tasks.size()));
    (void)bus.progress->write(progress);
    shown.version.store(rl.version);
    const double publish_s = seconds_since(t_publish);
    report.version = rl.version;
    if (bounded && iterations >= wanted) break;

    // Collect one valid trajectory per task.
    shown.updating.store(false);
    const auto t_wait = Clock::now();
    Collection collection(o, rl, *music, terms, tasks, drops);
    set_counters(collection.accepted(), tasks.size());
    collect(bus, collection, progress, received, stop,
            [&] { set_counters(collection.accepted(), tasks.size()); });
    if (stop.load()) {
      report.interrupted = true;
      break;
    }
    const double wait_s = seconds_since(t_wait);

    // Advantages and the step.
    shown.updating.store(true);
    const auto t_grad = Clock::now();
    const std::vector<Sample>& samples = collection.samples();
    const auto style_step = style_rewards(*style, collection, pool);  // nullopt without a prior
    if (!style_step) return std::unexpected(style_step.error());
    const Advantages a = advantages(o, rl, samples, collection.sample_metrics(), terms);
    update.verify = o.verify_gradients_every > 0 && rl.version % o.verify_gradients_every == 0;
    const UpdateReport step = policy_gradient_step(model, sampler, pool, update, samples, a.values,
                                                   rl.model.state.params, rl.model.state.adam);
    if (step.checks.mismatch)
      std::fprintf(stderr, "dancerl learner: v%u: an actor's score gradient differs from the replay "
                           "(relative %g, log p by %g); every chain of the iteration replayed\n",
                   rl.version, step.checks.score_gradient_diff, step.max_log_prob_diff);
    const double gradient_s = seconds_since(t_grad);
    if (step.skipped)
      std::fprintf(stderr, "dancerl learner: v%u: the update is not finite (objective %g, gradient norm %g); "
                           "step skipped, weights kept\n", rl.version, step.objective, step.grad_norm);

    // The iteration's record.
    const IterationSummary summary =
        summarize(rl.version, step, a, collection,
                  {.wait_s = wait_s, .gradient_s = gradient_s, .publish_s = publish_s});
    msg::Iteration it = iteration_record(o, rl, summary, step, a, terms, collection, params);
    if (*style_step) add_style_metrics(it, **style_step);
    (void)bus.iterations->write(it);
    save_last_iteration(state_path, it);
    // The record reaches the evaluator before the next version's weights reach the actors
    // (up to 1 s): a learner killed while the actors sample that version would otherwise
    // take an unacknowledged record with it (ClusterFaults.LearnerKilledThenResumed, under
    // load). No matched evaluator: returns at once.
    (void)bus.iterations->dds()->wait_for_acknowledgments({1, 0});
    if (on_iteration) on_iteration(summary);
    if (iterations == 0 && o.wait_for_evaluator_s > 0)
      hold_for_evaluator(bus.participant, o.run, o.wait_for_evaluator_s, rl.version, stop);

    ++rl.version;
    ++iterations;
    report.iterations = iterations;
    if (iterations % o.checkpoint_every == 0)
      if (auto saved = save(); !saved) return std::unexpected(saved.error());
  }
  if (auto saved = save(); !saved) return std::unexpected(saved.error());
  let_readers_take_the_last(bus);
  return report;
}

}  // namespace dancerl::learner
