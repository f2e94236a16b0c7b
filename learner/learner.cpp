#include "learner/learner.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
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
#include "learner/rl_state.hpp"
#include "learner/rl_update.hpp"
#include "storage/corpus/manifest.hpp"

namespace dancerl::learner {

namespace {

// The last iteration record, CDR-serialized beside the state file (written like it: a
// temporary file, then renamed). A resumed learner republishes it: the learner can die
// before a late-matching evaluator took the record, and the evaluator upserts iterations.
// It is written every iteration and the state every --checkpoint-every: a learner killed
// between two saves leaves a record newer than its state, which is not the state's (the
// resumed learner redoes that iteration and sends the new record). Loaded only when it is
// the record of the iteration that made the state of `run` at `version`.
std::string last_iteration_path(const std::string& state_path) {
  return state_path + ".last_iteration";
}

void save_last_iteration(const std::string& state_path, msg::Iteration& it) {
  msg::IterationPubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&it)());
  if (!type.serialize(&it, &payload)) return;
  (void)write_file_atomic(last_iteration_path(state_path),
                          std::as_bytes(std::span(payload.data, payload.length)));
}

std::optional<msg::Iteration> load_last_iteration(const std::string& state_path, const std::string& run,
                                                  uint32_t version) {
  const auto bytes = read_file_bytes(last_iteration_path(state_path));
  if (!bytes || bytes->empty()) return std::nullopt;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<uint32_t>(bytes->size()));
  std::memcpy(payload.data, bytes->data(), bytes->size());
  payload.length = static_cast<uint32_t>(bytes->size());
  msg::IterationPubSubType type;
  msg::Iteration it;
  if (!type.deserialize(&payload, &it) || it.run_id() != run || it.version() + 1 != version) return std::nullopt;
  return it;
}


using Clock = std::chrono::steady_clock;
using NamedValues = std::vector<std::pair<std::string, double>>;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

constexpr uint64_t kTrackStream = 0x7ac5ULL, kWindowStream = 0x3d0ULL, kSeedStream = 0x5eedULL,
                   kShuffleStream = 0x5f1eULL;

// Every corpus track with its features and beats (the catalog), the train ones listed.
struct Music {
  msg::Catalog catalog;
  std::vector<std::string> train;  // ids, sorted
  std::map<std::string, Matrix<float>> features;
};

Result<Music> load_music(const std::string& corpus_dir, const std::string& run_id) {
  auto corpus = corpus::load_corpus(corpus_dir);
  if (!corpus) return std::unexpected(corpus.error());
  Music m;
  m.catalog.run_id(run_id);
  std::vector<msg::Track> tracks;
  for (const corpus::TrackInfo& info : corpus->tracks) {
    auto f = music::load_music_features(corpus->track_path(info));
    if (!f) return std::unexpected(f.error());
    if (f->frames < 150) continue;
    msg::Track t;
    t.id(info.id);
    t.style(info.style);
    t.split(std::string(corpus::split_name(info.split)));
    t.bpm(info.bpm);
    t.frames(f->frames);
    t.features(std::vector<float>(f->values.data(), f->values.data() + f->values.size()));
    t.beat_times_s(info.beat_times_s);  // the music's own grid (the corpus made it on it)
    tracks.push_back(std::move(t));
    m.features[info.id] = f->values;
    if (info.split == corpus::Split::kTrain) m.train.push_back(info.id);
  }
  if (m.train.empty()) return fail_file(corpus_dir, "has no training track of 5 s or more");
  std::sort(m.train.begin(), m.train.end());
  m.catalog.tracks(std::move(tracks));
  m.catalog.checksum(wire::catalog_checksum(m.catalog));
  return m;
}

// The tasks of `version`: tracks_per_iter tracks, round-robin over a seeded shuffle of the
// training tracks (so all tracks come up equally often), samples_per_track each.
std::vector<msg::Task> make_tasks(const Music& music, const LearnerOptions& o, uint64_t seed,
                                  uint32_t version) {
  const size_t n = music.train.size();
  const int per_track = std::max(1, o.samples_per_track);
  const int tracks = std::max(1, (o.samples_per_iter + per_track - 1) / per_track);
  std::vector<msg::Task> tasks;
  for (int i = 0; i < tracks && static_cast<int>(tasks.size()) < o.samples_per_iter; ++i) {
    // Round r of the round-robin uses the shuffle of epoch r.
    const uint64_t slot = static_cast<uint64_t>(version) * static_cast<uint64_t>(tracks) + static_cast<uint64_t>(i);
    const uint64_t epoch = slot / n;
    std::vector<size_t> order(n);
    std::iota(order.begin(), order.end(), 0);
    for (size_t j = n - 1; j > 0; --j)
      std::swap(order[j], order[nn::random_bits(seed, kTrackStream + epoch, j) % (j + 1)]);
    const std::string& id = music.train[order[slot % n]];
    const auto frames = music.features.at(id).rows();
    const auto windows = static_cast<uint64_t>((frames - 150) / 15 + 1);
    for (int k = 0; k < per_track && static_cast<int>(tasks.size()) < o.samples_per_iter; ++k) {
      msg::Task t;
      t.id(static_cast<uint32_t>(tasks.size()));
      t.track_id(id);
      const uint64_t counter = (static_cast<uint64_t>(version) << 20) + tasks.size();
      t.start_frame(static_cast<int32_t>(15 * (nn::random_bits(seed, kWindowStream, counter) % windows)));
      t.seed(nn::random_bits(seed, kSeedStream, counter));
      tasks.push_back(t);
    }
  }
  return tasks;
}

// What the iteration record says of a sample it used (the evaluator archives it from this).
msg::AcceptedSample accepted_sample(const msg::Trajectory& t) {
  msg::AcceptedSample a;
  a.task_id(t.task_id());
  a.actor_id(t.actor_id());
  a.track_id(t.track_id());
  a.start_frame(t.start_frame());
  a.seed(t.seed());
  a.r_imit(t.r_imit());
  a.r_anti(t.r_anti());
  a.r_policy(t.r_policy());
  a.failed(t.failed());
  a.metrics(t.metrics());
  a.sample_seconds(t.sample_seconds());
  a.score_seconds(t.score_seconds());
  a.received_unix_s(wire::unix_now());
  return a;
}

msg::NamedValue named(const std::string& name, double value) {
  msg::NamedValue v;
  v.name(name);
  v.value(value);
  return v;
}

// The value of the per-sample metric `name` among a trajectory's metrics.
std::optional<double> metric(const std::vector<std::pair<std::string, double>>& metrics, const std::string& name) {
  for (const auto& [key, value] : metrics)
    if (key == name) return value;
  return std::nullopt;
}

// The index of `value` among an option's `names`, or an error listing them ("a, b or c").
Result<size_t> source_index(const std::string& option, const std::vector<std::string>& names,
                            const std::string& value) {
  const auto found = std::find(names.begin(), names.end(), value);
  if (found != names.end()) return static_cast<size_t>(found - names.begin());
  std::string listed;
  for (size_t i = 0; i < names.size(); ++i)
    listed += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return fail("learner: " + option + " must be " + listed + ", got '" + value + "'");
}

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
  return metric(metrics, source);
}

std::optional<double> imitation_reward(const std::string& source, double r_imit,
                                       const std::vector<std::pair<std::string, double>>& metrics) {
  if (source == "r_imit") return r_imit;
  const char* name = source == "penetration" ? "penetration_rate" : source == "self_contact" ? "self_contact_force" : nullptr;
  if (name == nullptr) return std::nullopt;
  const std::optional<double> value = metric(metrics, name);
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

Result<LearnerReport> run_learner(const LearnerOptions& o, const std::atomic<bool>& stop,
                                  const IterationCallback& on_iteration) {
  if (o.run.empty()) return fail("learner: --run names the run");
  if (o.samples_per_iter < 1 || o.samples_per_track < 1 || o.threads < 1 || o.checkpoint_every < 1 ||
      o.ddim_steps < 1 || !(o.eta > 0) || !(o.learning_rate > 0))
    return fail("learner: --samples-per-iter, --samples-per-track, --threads, --checkpoint-every, "
                "--ddim-steps, --eta and --lr must be positive");
  if (auto ok = diffusion::check_sampler_config({.steps = o.ddim_steps, .eta = o.eta, .guidance = o.guidance}); !ok)
    return fail("learner: " + ok.error().message);
  if (auto ok = check_skip_final_steps(o.skip_final_steps, o.ddim_steps); !ok)
    return fail("learner: " + ok.error().message);
  for (const auto& [name, value] : {std::pair{"--alpha", o.alpha}, std::pair{"--beta", o.beta},
                                    std::pair{"--contact-weight", o.contact_weight},
                                    std::pair{"--magnitude-weight", o.magnitude_weight},
                                    std::pair{"--fgd-weight", o.fgd_weight}})
    if (!std::isfinite(value)) return fail("learner: " + std::string(name) + " must be finite, got " + std::to_string(value));
  const auto anti_source = source_index("--anti-freezing", anti_freezing_sources(), o.anti_freezing);
  if (!anti_source) return std::unexpected(anti_source.error());
  if (o.anti_freezing == "magnitude" && o.magnitude_weight != 0)
    return fail("learner: --magnitude-weight adds the magnitude beside A_anti; with --anti-freezing magnitude "
                "A_anti is the magnitude already (use one or the other)");
  const auto imitation_source = source_index("--imitation", imitation_sources(), o.imitation);
  if (!imitation_source) return std::unexpected(imitation_source.error());
  const std::string state_path =
      o.state.empty() ? (std::filesystem::path("runs") / o.run / "learner.state").string() : o.state;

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
  std::error_code ec;
  std::filesystem::create_directories(std::filesystem::path(state_path).parent_path(), ec);

  auto music = load_music(o.corpus_dir, o.run);
  if (!music) return std::unexpected(music.error());

  auto participant = bus::Participant::create({.domain = o.domain, .name = "dancerl learner", .security = o.security});
  if (!participant) return std::unexpected(participant.error());
  auto catalog_writer = bus::Writer<msg::CatalogPubSubType>::create(*participant, wire::kCatalogTopic, "catalog_writer");
  if (!catalog_writer) return std::unexpected(catalog_writer.error());
  auto weights_writer = bus::Writer<msg::WeightsPubSubType>::create(*participant, wire::kWeightsTopic, "weights_writer");
  if (!weights_writer) return std::unexpected(weights_writer.error());
  auto progress_writer = bus::Writer<msg::ProgressPubSubType>::create(*participant, wire::kProgressTopic, "progress_writer");
  if (!progress_writer) return std::unexpected(progress_writer.error());
  auto iteration_writer = bus::Writer<msg::IterationPubSubType>::create(*participant, wire::kIterationsTopic, "iteration_writer");
  if (!iteration_writer) return std::unexpected(iteration_writer.error());
  auto trajectory_reader = bus::Reader<msg::TrajectoryPubSubType>::create(*participant, wire::kTrajectoriesTopic, "trajectory_reader");
  if (!trajectory_reader) return std::unexpected(trajectory_reader.error());
  auto status_writer = bus::Writer<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_writer");
  if (!status_writer) return std::unexpected(status_writer.error());

  if (auto w = (*catalog_writer)->write(music->catalog); !w) return std::unexpected(w.error());
  if (o.resume)
    if (auto last = load_last_iteration(state_path, o.run, rl.version)) (void)(*iteration_writer)->write(*last);

  const diffusion::Denoiser<float> model(rl.model.config);
  nn::ThreadPool pool(o.threads);
  diffusion::SamplerConfig sampler{.steps = o.ddim_steps, .eta = o.eta, .guidance = o.guidance};
  UpdateConfig update;
  update.adam.learning_rate = o.learning_rate;
  update.max_grad_norm = o.max_grad_norm;
  update.skip_final_steps = o.skip_final_steps;
  const AdvantageConfig advantage_config{.ranks = o.rank_advantages};
  StatTracker imit(advantage_config), anti(advantage_config);
  imit.set_buffers(rl.imit_buffers);
  anti.set_buffers(rl.anti_buffers);
  // The advantages beyond the paper's two, each normalized per track from one sample metric.
  struct ExtraTerm {
    const char* metric;       // the per-sample metric it is made of
    double sign;              // -1: less of it is better
    double weight;
    const char* drop_kind;    // a trajectory without the metric is dropped as this
    const char* fallback;     // the iteration metric counting its batch-normalized samples
    std::map<std::string, std::deque<double>>* buffers;  // its statistics in the learner state
    StatTracker tracker;
    int fallbacks = 0;
  };
  std::array<ExtraTerm, 3> extra = {
      ExtraTerm{"self_contact_force", -1.0, o.contact_weight, "no_self_contact_metric", "fallback_contact",
                &rl.contact_buffers, StatTracker(advantage_config)},
      ExtraTerm{"magnitude", 1.0, o.magnitude_weight, "no_magnitude_metric", "fallback_magnitude",
                &rl.magnitude_buffers, StatTracker(advantage_config)},
      ExtraTerm{"fgd", -1.0, o.fgd_weight, "no_fgd_metric", "fallback_fgd", &rl.fgd_buffers,
                StatTracker(advantage_config)}};
  for (ExtraTerm& e : extra) e.tracker.set_buffers(*e.buffers);

  // Heartbeats from their own thread: a gradient step takes seconds.
  std::atomic<bool> beating{true};
  std::atomic<uint32_t> shown_version{rl.version};
  std::atomic<int> state_code{0};
  std::mutex counters_mutex;
  wire::Counters counters;  // the heartbeat's figures, set by the collecting loop
  std::thread heart([&] {
    uint64_t seq = 0;
    while (beating.load()) {
      wire::Counters now;
      {
        std::lock_guard lock(counters_mutex);
        now = counters;
      }
      const msg::Status s = wire::make_status(o.run, "learner", seq++, shown_version.load(),
                                              state_code.load() == 0 ? "collecting" : "updating", now);
      (void)(*status_writer)->write(s);
      for (int i = 0; i < 10 && beating.load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });
  struct Joiner {
    std::atomic<bool>& flag;
    std::thread& thread;
    ~Joiner() {
      flag.store(false);
      if (thread.joinable()) thread.join();
    }
  } joiner{beating, heart};

  const std::vector<std::pair<std::string, double>> params = {
      {"samples_per_iter", o.samples_per_iter}, {"samples_per_track", o.samples_per_track},
      {"lr", o.learning_rate}, {"alpha", o.alpha}, {"beta", o.beta}, {"contact_weight", o.contact_weight},
      {"magnitude_weight", o.magnitude_weight}, {"fgd_weight", o.fgd_weight},
      {"anti_freezing_source", static_cast<double>(*anti_source)},  // 0 r_anti, 1 velocity, 2 magnitude
      {"imitation_source", static_cast<double>(*imitation_source)},  // 0 r_imit, 1 penetration, 2 self_contact
      {"shuffle_advantages", o.shuffle_advantages ? 1.0 : 0.0},
      {"rank_advantages", o.rank_advantages ? 1.0 : 0.0},
      {"skip_final_steps", o.skip_final_steps},
      {"max_grad_norm", o.max_grad_norm}, {"ddim_steps", o.ddim_steps}, {"eta", o.eta},
      {"guidance", o.guidance}, {"seed", static_cast<double>(rl.seed)},
      {"width", static_cast<double>(rl.model.config.width)},
      {"layers", static_cast<double>(rl.model.config.layers)}};

  wire::WireModel wire_model;
  wire_model.config = rl.model.config;
  wire_model.motion_normalizer = rl.model.normalizer;
  wire_model.music_normalizer = rl.model.music_normalizer;
  wire_model.sampler = sampler;

  LearnerReport report;
  std::map<std::string, int64_t> dropped_total;
  std::map<std::string, int64_t> rejected_by_actor;  // every drop, by the trajectory's actor
  int64_t received = 0;
  std::set<std::string> logged;
  auto drop = [&](std::map<std::string, int64_t>& counts, const std::string& actor_id,
                  const std::string& kind, const std::string& detail) {
    ++counts[kind];
    ++dropped_total[kind];
    ++rejected_by_actor[actor_id];
    if (logged.insert(kind).second)
      std::fprintf(stderr, "dancerl learner: dropped a trajectory (%s): %s (logged once per kind)\n",
                   kind.c_str(), detail.c_str());
  };
  // Collected of needed for the current version, iterations done, drops by reason and by actor.
  auto set_counters = [&](size_t collected, size_t needed) {
    wire::Counters c = {{"iterations", static_cast<double>(report.iterations)},
                        {"collected", static_cast<double>(collected)},
                        {"needed", static_cast<double>(needed)},
                        {"received", static_cast<double>(received)}};
    for (const auto& [kind, n] : dropped_total) c.emplace_back("dropped." + kind, static_cast<double>(n));
    for (const auto& [actor_id, n] : rejected_by_actor)
      c.emplace_back("rejected." + actor_id, static_cast<double>(n));
    std::lock_guard lock(counters_mutex);
    counters = std::move(c);
  };
  auto save = [&]() -> Status {
    rl.imit_buffers = imit.buffers();
    rl.anti_buffers = anti.buffers();
    for (const ExtraTerm& e : extra) *e.buffers = e.tracker.buffers();
    rl.model.state.step = rl.version;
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
    if (auto w = (*weights_writer)->write(weights); !w) return std::unexpected(w.error());
    msg::Progress progress;
    progress.run_id(o.run);
    progress.version(rl.version);
    progress.tasks(static_cast<uint32_t>(tasks.size()));
    (void)(*progress_writer)->write(progress);
    shown_version.store(rl.version);
    const double publish_s = seconds_since(t_publish);
    report.version = rl.version;
    if (bounded && iterations >= wanted) break;

    // Collect one valid trajectory per task.
    state_code.store(0);
    const auto t_wait = Clock::now();
    std::map<std::string, int64_t> dropped;
    std::vector<Sample> samples(tasks.size());
    std::vector<bool> have(tasks.size(), false);
    std::vector<NamedValues> sample_metrics(tasks.size());
    std::vector<msg::AcceptedSample> accepted_samples(tasks.size());  // the iteration record's
    size_t accepted = 0;
    set_counters(accepted, tasks.size());
    std::vector<msg::Trajectory> incoming;
    while (accepted < tasks.size() && !stop.load()) {
      if (!(*trajectory_reader)->wait(std::chrono::milliseconds(200))) continue;
      incoming.clear();
      (*trajectory_reader)->take(incoming);
      received += static_cast<int64_t>(incoming.size());
      bool changed = false;
      for (const msg::Trajectory& t : incoming) {
        if (t.run_id() != o.run) {
          drop(dropped, t.actor_id(), "wrong_run", "run '" + t.run_id() + "' from " + t.actor_id());
          continue;
        }
        if (t.learner_id() != rl.learner_id) {
          drop(dropped, t.actor_id(), "wrong_learner",
               "weights of another learner under run '" + o.run + "', from " + t.actor_id());
          continue;
        }
        if (t.version() != rl.version) {
          drop(dropped, t.actor_id(), "stale", "version " + std::to_string(t.version()) + " while collecting " +
                                     std::to_string(rl.version) + ", from " + t.actor_id());
          continue;
        }
        if (t.task_id() >= tasks.size()) {
          drop(dropped, t.actor_id(), "unknown_task", "task " + std::to_string(t.task_id()) + " from " + t.actor_id());
          continue;
        }
        const msg::Task& task = tasks[t.task_id()];
        if (t.track_id() != task.track_id() || t.start_frame() != task.start_frame() ||
            t.seed() != task.seed()) {
          drop(dropped, t.actor_id(), "unknown_music", "task " + std::to_string(t.task_id()) + " is " +
                                             task.track_id() + ", the trajectory says " + t.track_id());
          continue;
        }
        if (auto refusal = wire::check_trajectory(t, o.run, rl.model.config, o.ddim_steps)) {
          drop(dropped, t.actor_id(), refusal->kind, refusal->detail);
          continue;
        }
        if (have[t.task_id()]) {
          drop(dropped, t.actor_id(), "duplicate", "task " + std::to_string(t.task_id()) + " again, from " + t.actor_id());
          continue;
        }
        std::vector<std::pair<std::string, double>> metrics;
        for (const msg::NamedValue& v : t.metrics()) metrics.emplace_back(v.name(), v.value());
        const std::optional<double> r_anti = anti_freezing_reward(o.anti_freezing, t.r_anti(), metrics);
        if (!r_anti) {
          drop(dropped, t.actor_id(), "no_anti_freezing_metric", "no " + o.anti_freezing + " among its metrics");
          continue;
        }
        const std::optional<double> r_imit = imitation_reward(o.imitation, t.r_imit(), metrics);
        if (!r_imit) {
          drop(dropped, t.actor_id(), "no_imitation_metric", "no " + o.imitation + " metric among its metrics");
          continue;
        }
        const auto lacking = std::find_if(extra.begin(), extra.end(), [&](const ExtraTerm& e) {
          return e.weight != 0 && !metric(metrics, e.metric);
        });
        if (lacking != extra.end()) {
          drop(dropped, t.actor_id(), lacking->drop_kind, std::string("no ") + lacking->metric + " among its metrics");
          continue;
        }
        Sample& s = samples[t.task_id()];
        s.track_id = t.track_id();
        s.latents = wire::trajectory_latents(t);
        s.log_probs = t.log_probs();
        s.mean_shifts = wire::trajectory_mean_shifts(t);
        s.music = diffusion::music_input(
            rl.model, Matrix<float>(music->features.at(t.track_id()).middleRows(t.start_frame(), rl.model.config.frames)));
        s.r_imit = *r_imit;
        s.r_anti = *r_anti;
        accepted_samples[t.task_id()] = accepted_sample(t);
        sample_metrics[t.task_id()] = std::move(metrics);
        have[t.task_id()] = true;
        ++accepted;
        progress.done().push_back(t.task_id());
        changed = true;
      }
      if (changed) (void)(*progress_writer)->write(progress);
      set_counters(accepted, tasks.size());
    }
    if (stop.load()) {
      report.interrupted = true;
      break;
    }
    const double wait_s = seconds_since(t_wait);

    // Advantages and the step.
    state_code.store(1);
    const auto t_grad = Clock::now();
    std::vector<std::string> track_ids;
    std::vector<double> r_imit, r_anti;
    for (const Sample& s : samples) {
      track_ids.push_back(s.track_id);
      r_imit.push_back(s.r_imit);
      r_anti.push_back(s.r_anti);
    }
    int fallback_imit = 0, fallback_anti = 0;
    const std::vector<double> a_imit = imit.update(track_ids, r_imit, &fallback_imit);
    const std::vector<double> a_anti = anti.update(track_ids, r_anti, &fallback_anti);
    std::vector<double> advantages(samples.size());
    for (size_t i = 0; i < samples.size(); ++i) advantages[i] = o.alpha * a_imit[i] + o.beta * a_anti[i];
    for (ExtraTerm& e : extra) {
      if (e.weight == 0) continue;
      std::vector<double> rewards;  // every accepted sample has the metric
      for (const NamedValues& values : sample_metrics) rewards.push_back(e.sign * *metric(values, e.metric));
      e.fallbacks = 0;
      const std::vector<double> a = e.tracker.update(track_ids, rewards, &e.fallbacks);
      for (size_t i = 0; i < samples.size(); ++i) advantages[i] += e.weight * a[i];
    }
    if (o.shuffle_advantages)
      advantages = shuffled_within_tracks(track_ids, advantages, nn::mix64(rl.seed ^ (0x9e37ULL + rl.version)));
    const UpdateReport step = policy_gradient_step(model, sampler, pool, update, samples, advantages,
                                                   rl.model.state.params, rl.model.state.adam);
    const double gradient_s = seconds_since(t_grad);
    if (step.skipped)
      std::fprintf(stderr, "dancerl learner: v%u: the update is not finite (objective %g, gradient norm %g); "
                           "step skipped, weights kept\n", rl.version, step.objective, step.grad_norm);

    // The iteration's record.
    IterationSummary summary;
    summary.version = rl.version;
    summary.samples = static_cast<int>(samples.size());
    summary.mean_r_imit = mean_std(r_imit).mean;
    summary.mean_r_anti = mean_std(r_anti).mean;
    summary.objective = step.objective;
    summary.grad_norm = step.grad_norm;
    summary.skipped = step.skipped;
    summary.wait_s = wait_s;
    summary.gradient_s = gradient_s;
    summary.publish_s = publish_s;
    for (const auto& [kind, n] : dropped) summary.dropped += n;

    msg::Iteration it;
    it.run_id(o.run);
    it.version(rl.version);
    it.samples(static_cast<uint32_t>(samples.size()));
    it.skipped(step.skipped);
    std::vector<msg::NamedValue> metrics = {
        named("mean_r_imit", summary.mean_r_imit), named("mean_r_anti", summary.mean_r_anti),
        named("objective", step.objective), named("grad_norm", step.grad_norm),
        named("lr", o.learning_rate), named("wait_s", wait_s), named("gradient_s", gradient_s),
        named("publish_s", publish_s), named("max_log_prob_diff", step.max_log_prob_diff),
        named("fallback_imit", fallback_imit), named("fallback_anti", fallback_anti)};
    for (const ExtraTerm& e : extra)
      if (e.weight != 0) metrics.push_back(named(e.fallback, e.fallbacks));
    std::map<std::string, std::pair<double, int>> metric_sums;
    for (const NamedValues& values : sample_metrics)
      for (const auto& [name, value] : values) {
        metric_sums[name].first += value;
        ++metric_sums[name].second;
      }
    for (const auto& [name, sum] : metric_sums) metrics.push_back(named("mean_" + name, sum.first / sum.second));
    it.metrics(std::move(metrics));
    std::vector<msg::Count> counts;
    for (const auto& [kind, n] : dropped) {
      msg::Count c;
      c.name(kind);
      c.value(static_cast<uint64_t>(n));
      counts.push_back(c);
    }
    it.dropped(std::move(counts));
    std::vector<msg::NamedValue> settings;
    for (const auto& [name, value] : params) settings.push_back(named(name, value));
    it.params(std::move(settings));
    it.time_unix_s(wire::unix_now());
    it.learner_id(rl.learner_id);
    it.accepted(std::move(accepted_samples));
    (void)(*iteration_writer)->write(it);
    save_last_iteration(state_path, it);
    // The record reaches the evaluator before the next version's weights reach the actors
    // (up to 1 s): a learner killed while the actors sample that version would otherwise
    // take an unacknowledged record with it (ClusterFaults.LearnerKilledThenResumed, under
    // load). No matched evaluator: returns at once.
    (void)(*iteration_writer)->dds()->wait_for_acknowledgments({1, 0});
    if (on_iteration) on_iteration(summary);
    if (iterations == 0 && o.wait_for_evaluator_s > 0)
      hold_for_evaluator(*participant, o.run, o.wait_for_evaluator_s, rl.version, stop);

    ++rl.version;
    ++iterations;
    report.iterations = iterations;
    if (iterations % o.checkpoint_every == 0)
      if (auto saved = save(); !saved) return std::unexpected(saved.error());
  }
  if (auto saved = save(); !saved) return std::unexpected(saved.error());
  // Let late readers take the last weights, and the evaluator the last iteration record,
  // before the participant goes (a reliable sample not yet acknowledged dies with it). A
  // learner resumed for a short run can end before the evaluator has even matched its
  // record writer (acknowledgments are then "complete" at once): give it up to 3 s to match.
  // The weights get 2 s (an actor killed earlier stays matched until its lease ends and never
  // acknowledges); the record up to 10 s, as it is the evaluator's only copy (one sent before
  // the reader had matched arrives with a later heartbeat: ClusterFaults.LearnerKilledThenResumed
  // under CI load). Each returns as soon as every matched reader has acknowledged.
  for (int i = 0; i < 30 && (*iteration_writer)->matched() == 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  (void)(*weights_writer)->dds()->wait_for_acknowledgments({2, 0});
  (void)(*iteration_writer)->dds()->wait_for_acknowledgments({10, 0});
  return report;
}

}  // namespace dancerl::learner
