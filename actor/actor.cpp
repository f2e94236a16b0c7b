#include "actor/actor.hpp"

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <thread>

#include "actor/intake.hpp"
#include "actor/sample_task.hpp"
#include "actor/task_choice.hpp"
#include "core/diffusion/foot_guidance.hpp"
#include "core/diffusion/sampler.hpp"
#include "core/motion/edge_frame.hpp"
#include "core/motion/skeleton.hpp"
#include "core/nn/random.hpp"
#include "core/physics/score.hpp"
#include "core/policy/policy_imitator.hpp"
#include "idl/bus/bus.hpp"
#include "idl/rlPubSubTypes.h"
#include "idl/statusPubSubTypes.h"
#include "idl/wire/wire.hpp"

namespace dancerl::actor {

namespace {

// Seconds after its last publication before an idle actor redoes its tasks the learner has
// not accepted (the learner accepts within a second when it hears them).
constexpr double kRedoAfterS = 10.0;
using nn::Matrix;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The actor's readers and writers; no status reader when the permissions lack it.
struct Topics {
  std::unique_ptr<bus::Reader<msg::CatalogPubSubType>> catalog;
  std::unique_ptr<bus::Reader<msg::WeightsPubSubType>> weights;
  std::unique_ptr<bus::Reader<msg::ProgressPubSubType>> progress;
  std::unique_ptr<bus::Writer<msg::TrajectoryPubSubType>> trajectories;
  std::unique_ptr<bus::Writer<msg::StatusPubSubType>> status;
  std::unique_ptr<bus::Reader<msg::StatusPubSubType>> peers;
};

Result<Topics> open_topics(const std::shared_ptr<bus::Participant>& participant) {
  Topics t;
  auto catalog_reader = bus::Reader<msg::CatalogPubSubType>::create(
      participant, wire::kCatalogTopic, "catalog_reader");
  if (!catalog_reader) return std::unexpected(catalog_reader.error());
  t.catalog = std::move(*catalog_reader);
  auto weights_reader = bus::Reader<msg::WeightsPubSubType>::create(
      participant, wire::kWeightsTopic, "weights_reader");
  if (!weights_reader) return std::unexpected(weights_reader.error());
  t.weights = std::move(*weights_reader);
  auto progress_reader = bus::Reader<msg::ProgressPubSubType>::create(
      participant, wire::kProgressTopic, "progress_reader");
  if (!progress_reader) return std::unexpected(progress_reader.error());
  t.progress = std::move(*progress_reader);
  auto trajectory_writer = bus::Writer<msg::TrajectoryPubSubType>::create(
      participant, wire::kTrajectoriesTopic, "trajectory_writer");
  if (!trajectory_writer) return std::unexpected(trajectory_writer.error());
  t.trajectories = std::move(*trajectory_writer);
  auto status_writer =
      bus::Writer<msg::StatusPubSubType>::create(participant, wire::kStatusTopic, "status_writer");
  if (!status_writer) return std::unexpected(status_writer.error());
  t.status = std::move(*status_writer);
  // The other actors' heartbeats: which task each works on (peers.hpp).
  t.peers = open_peer_reader(participant);
  return t;
}

// The open tasks of the weights held: nobody finished them and this actor has not done them.
std::vector<const msg::Task*> open_tasks(const Current& current) {
  std::vector<const msg::Task*> open;
  for (const msg::Task& t : current.tasks)
    if (!current.done.count(t.id()) && !current.mine.count(t.id())) open.push_back(&t);
  return open;
}

// Which of the open tasks to take (task_choice.hpp), given the tasks the peers announced.
std::optional<size_t> pick_task(const std::vector<const msg::Task*>& open, const Current& current,
                                const Peers& peers, const ActorReport& report, uint64_t random) {
  std::vector<uint32_t> ids;
  for (const msg::Task* t : open) ids.push_back(t->id());
  return choose_task(
      ids, peers.claims(current.run_id, current.version),
      mean_task_s(report.sample_s, report.score_s, static_cast<double>(report.published)), random,
      peers.stripe(current.run_id));
}

}  // namespace

Result<wire::TrajectoryData> sample_and_score(Current& current, const msg::Track& track,
                                              const msg::Task& task, nn::ThreadPool& pool,
                                              physics::Scorer& scorer, const ActorOptions& o) {
  const diffusion::DenoiserConfig& config = current.model.config;
  const auto t_sample = Clock::now();
  const Matrix<float> features =
      wire::track_features(track).middleRows(task.start_frame(), config.frames);
  const Matrix<float> music = wire::music_input(current.model, features);
  diffusion::Sampler<float> sampler(*current.denoiser, pool, current.model.sampler);
  diffusion::SampleOptions<float> sample_options;
  std::optional<diffusion::FootGuidance> guidance;
  if (o.foot_guidance.weight > 0) {
    guidance.emplace(motion::make_skeleton(scorer.config().height_m),
                     current.model.motion_normalizer, o.foot_guidance);
    sample_options.guide = [&guidance](int, const Matrix<float>& x0, Matrix<float>& dx0) {
      guidance->prediction_step(x0, dx0);
    };
  }
  // The weights' score_steps: the chain's score gradient, back-propagated as it is sampled,
  // goes with the trajectory, so the learner need not replay the chain.
  std::vector<float> score_gradient;
  if (current.model.score_steps > 0) {
    score_gradient.assign(static_cast<size_t>(current.denoiser->parameter_count()), 0.0F);
    sample_options.score_gradient = score_gradient;
    sample_options.score_steps = current.model.score_steps;
  }
  diffusion::Chain<float> chain =
      sampler.sample(current.model.params, music, task.seed(), sample_options);
  const double sample_s = seconds_since(t_sample);

  const auto t_score = Clock::now();
  // The dance this chain stands for is its last step's clamped prediction (EDGE returns
  // it at the last step); x_0 itself carries sigma_K z more, ~0.006 per normalized value,
  // which is ~2 cm of per-frame jitter of the root and would be scored as foot sliding.
  const motion::RowMatrixXd frames =
      current.model.motion_normalizer.denormalize(chain.x0_hat.cast<double>().eval());
  motion::DecodedFrames decoded = motion::decode(frames, 30.0);
  if (o.hold_contacts)  // part of the reward's function of the sample, not of its chain
    diffusion::hold_contacts(decoded.motion, decoded.contacts,
                             motion::make_skeleton(scorer.config().height_m),
                             o.foot_guidance.contact_threshold);
  const auto score =
      scorer.score(decoded.motion, wire::window_beats(track, task.start_frame(), config.frames));
  const double score_s = seconds_since(t_score);
  if (!score) return fail("scoring failed: " + score.error().message);
  wire::TrajectoryData d;
  d.run_id = current.run_id;
  d.version = current.version;
  d.task_id = task.id();
  d.track_id = task.track_id();
  d.start_frame = task.start_frame();
  d.seed = task.seed();
  d.latents = std::move(chain.latents);
  d.log_probs = std::move(chain.log_probs);
  d.mean_shifts = std::move(chain.mean_shifts);
  d.motion = wire::motion_rows(decoded.motion);  // what the learner's dance prior sees
  if (!score_gradient.empty()) d.score_steps = current.model.score_steps;
  d.score_gradient = std::move(score_gradient);
  d.r_imit = score->r_imit;
  d.r_anti = score->r_anti;
  d.r_policy = score->r_policy;
  d.failed = score->failed;
  d.metrics = score->metrics;
  d.sample_seconds = sample_s;
  d.score_seconds = score_s;
  return d;
}

namespace {

// The guidance's check and the policy file of --imitator in `scorer`, before the actor joins
// the domain.
Status set_up_scoring(const ActorOptions& o, physics::Scorer& scorer) {
  if (auto ok = diffusion::check_foot_guidance(o.foot_guidance); !ok)
    return fail("actor: " + ok.error().message);
  if (!o.imitator.empty()) {
    auto imitator =
        policy::PolicyImitator::load(o.imitator, motion::make_skeleton(scorer.config().height_m));
    if (!imitator) return std::unexpected(imitator.error());
    scorer.set_imitator(std::move(*imitator));
  }
  return {};
}

}  // namespace

Result<ActorReport> run_actor(const ActorOptions& o, const std::atomic<bool>& stop) {
  if (o.threads < 1) return fail("actor: --threads must be at least 1");
  physics::Scorer scorer;
  if (auto ok = set_up_scoring(o, scorer); !ok) return std::unexpected(ok.error());
  auto participant = bus::Participant::create(
      {.domain = o.domain, .name = "dancerl actor", .security = o.security});
  if (!participant) return std::unexpected(participant.error());
  auto topics = open_topics(*participant);
  if (!topics) return std::unexpected(topics.error());
  Topics& bus = *topics;

  const std::string actor_id = wire::process_id();
  const auto started = Clock::now();
  nn::ThreadPool pool(o.threads);
  ActorReport report;
  Intake in(o, actor_id, report);
  uint64_t heartbeat = 0;
  int64_t working_on = -1;  // the task being sampled and scored, -1 when none
  int64_t sent = -1;        // the task published last, of the weights held (peers.hpp)
  auto last_heartbeat = Clock::now() - std::chrono::seconds(10);
  auto last_published = Clock::now();  // or the last redo of unaccepted tasks
  std::string state = "waiting for the catalog and weights";

  auto send_heartbeat = [&] {
    const msg::Status s =
        wire::make_status(in.current ? in.current->run_id : "", "actor", heartbeat++,
                          in.current ? static_cast<int64_t>(in.current->version) : -1, state,
                          actor_counters(report, seconds_since(started), working_on, sent));
    (void)bus.status->write(s);
    last_heartbeat = Clock::now();
  };

  // Takes whatever arrived on the input topics; true when the weights changed.
  auto poll = [&]() -> bool {
    bool changed = false;
    std::vector<msg::Catalog> catalogs;
    bus.catalog->take(catalogs);
    for (msg::Catalog& c : catalogs) in.on_catalog(c);
    std::vector<msg::Weights> weights;
    bus.weights->take(weights);
    for (const msg::Weights& w : weights) changed |= in.on_weights(w);
    if (changed) sent = -1;
    std::vector<msg::Progress> progress;
    bus.progress->take(progress);
    for (const msg::Progress& p : progress) in.on_progress(p);
    std::vector<msg::Status> statuses;
    if (bus.peers) bus.peers->take(statuses);
    for (const msg::Status& st : statuses) in.on_status(st);
    return changed;
  };

  uint64_t pick_counter = 0;
  while (!stop.load()) {
    working_on = -1;
    poll();
    if (seconds_since(last_heartbeat) >= 1.0) send_heartbeat();
    if (o.max_samples > 0 && report.published >= o.max_samples) break;
    if (o.exit_idle_s > 0 && seconds_since(in.last_weights) > o.exit_idle_s) break;
    const bool ready = in.current && in.catalog && in.catalog->run_id() == in.current->run_id;
    Current* current = ready ? &*in.current : nullptr;
    // Tasks nobody finished and this actor has not done; among them one no other actor is
    // working on, at random (task_choice.hpp; when two take the same, the learner keeps the
    // first).
    const std::vector<const msg::Task*> open =
        ready ? open_tasks(*current) : std::vector<const msg::Task*>{};
    const std::optional<size_t> chosen =
        open.empty()
            ? std::nullopt
            : pick_task(open, *current, in.peers, report,
                        nn::random_bits(std::hash<std::string>{}(actor_id), 7, pick_counter++));
    if (!chosen) {  // nothing to take now
      // Tasks this actor published that the learner has not accepted after kRedoAfterS
      // were lost: a network cut longer than the participant lease unmatches the writer,
      // and what it wrote meanwhile is never resent. Once a reader is matched again they
      // are redone (a copy the learner already has is dropped as a duplicate).
      if (ready && open.empty() && seconds_since(last_published) > kRedoAfterS &&
          bus.trajectories->matched() > 0) {
        const size_t redo =
            std::erase_if(current->mine, [&](uint32_t id) { return current->done.count(id) == 0; });
        last_published = Clock::now();
        if (redo > 0) {
          std::fprintf(
              stderr,
              "dancerl actor %s: %zu tasks of v%u not accepted after %.0f s: redoing them\n",
              actor_id.c_str(), redo, current->version, kRedoAfterS);
          continue;
        }
      }
      // Open tasks left means every one is in other hands (task_choice.hpp).
      state = !open.empty() ? "waiting for the last tasks"
              : ready       ? "waiting for new weights"
                            : "waiting for the catalog and weights";
      const auto idle = Clock::now();
      bus.weights->wait(std::chrono::milliseconds(100));
      report.idle_s += seconds_since(idle);
      continue;
    }
    const msg::Task task = *open[*chosen];
    const msg::Track* track = wire::find_track(*in.catalog, task.track_id());
    if (track == nullptr || task.start_frame() < 0 ||
        task.start_frame() + current->model.config.frames > track->frames()) {
      in.log_once("task", "task " + std::to_string(task.id()) + " names music '" + task.track_id() +
                              "' or a window the catalog does not have; skipped");
      current->mine.insert(task.id());
      continue;
    }
    state = "sampling v" + std::to_string(current->version);
    working_on = task.id();
    send_heartbeat();  // tells the other actors at once (task_choice.hpp)
    auto made = sample_and_score(*current, *track, task, pool, scorer, o);
    if (!made) {
      in.log_once("score", made.error().message);
      current->mine.insert(task.id());
      continue;
    }
    if (poll()) {  // the weights moved on while this sample was made: it is of no use
      ++report.stale;
      continue;
    }
    made->learner_id = in.learners[current->run_id];
    made->actor_id = actor_id;
    made->publish_seconds =
        report.published > 0 ? report.publish_s / static_cast<double>(report.published) : 0.0;
    const msg::Trajectory t = wire::make_trajectory(*made);
    const auto t_publish = Clock::now();
    if (auto written = bus.trajectories->write(t); !written) {
      ++report.failed_writes;
      in.log_once("write", written.error().message);
      continue;
    }
    report.publish_s += seconds_since(t_publish);
    last_published = Clock::now();
    sent = task.id();
    report.sample_s += made->sample_seconds;
    report.score_s += made->score_seconds;
    ++report.published;
    current->mine.insert(task.id());
    if (o.verbose)
      std::fprintf(stderr,
                   "dancerl actor %s: v%u task %u (%s) r_imit %.3f r_anti %.3f, %.2f s + %.2f s\n",
                   actor_id.c_str(), current->version, task.id(), task.track_id().c_str(),
                   made->r_imit, made->r_anti, made->sample_seconds, made->score_seconds);
  }
  state = "stopped";
  send_heartbeat();
  return report;
}

}  // namespace dancerl::actor
