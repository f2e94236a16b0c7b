#include "actor/actor.hpp"

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <thread>

#include "actor/task_choice.hpp"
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

using Clock = std::chrono::steady_clock;
// Seconds after its last publication before an idle actor redoes its tasks the learner has
// not accepted (the learner accepts within a second when it hears them).
constexpr double kRedoAfterS = 10.0;
using nn::Matrix;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The task another actor of the same version announced (dancerl/status, counter "task").
struct PeerTask {
  uint32_t task = 0;
  Clock::time_point since;  // when this actor first heard it
  double task_s = 0;        // the peer's mean seconds per task, 0 before its first
};

// The model of the weights the actor holds, with its sampler.
struct Current {
  std::string run_id;
  uint32_t version = 0;
  wire::WireModel model;
  std::vector<msg::Task> tasks;
  std::unique_ptr<diffusion::Denoiser<float>> denoiser;
  std::set<uint32_t> done;     // accepted by the learner (dancerl/progress)
  std::set<uint32_t> mine;     // published by this actor for this version
  std::map<std::string, PeerTask> peers;  // what the other actors work on, by "host:pid"
};

// Mean seconds per task of an actor from its counters (0 before its first).
double mean_task_s(double sample_s, double score_s, double published) {
  return published > 0 ? (sample_s + score_s) / published : 0.0;
}

}  // namespace

Result<ActorReport> run_actor(const ActorOptions& o, const std::atomic<bool>& stop) {
  if (o.threads < 1) return fail("actor: --threads must be at least 1");
  if (auto ok = diffusion::check_foot_guidance(o.foot_guidance); !ok)
    return fail("actor: " + ok.error().message);
  physics::Scorer scorer;
  if (!o.imitator.empty()) {  // refused before the actor joins the domain
    auto imitator =
        policy::PolicyImitator::load(o.imitator, motion::make_skeleton(scorer.config().height_m));
    if (!imitator) return std::unexpected(imitator.error());
    scorer.set_imitator(std::move(*imitator));
  }
  auto participant = bus::Participant::create({.domain = o.domain, .name = "dancerl actor", .security = o.security});
  if (!participant) return std::unexpected(participant.error());
  auto catalog_reader = bus::Reader<msg::CatalogPubSubType>::create(*participant, wire::kCatalogTopic, "catalog_reader");
  if (!catalog_reader) return std::unexpected(catalog_reader.error());
  auto weights_reader = bus::Reader<msg::WeightsPubSubType>::create(*participant, wire::kWeightsTopic, "weights_reader");
  if (!weights_reader) return std::unexpected(weights_reader.error());
  auto progress_reader = bus::Reader<msg::ProgressPubSubType>::create(*participant, wire::kProgressTopic, "progress_reader");
  if (!progress_reader) return std::unexpected(progress_reader.error());
  auto trajectory_writer = bus::Writer<msg::TrajectoryPubSubType>::create(*participant, wire::kTrajectoriesTopic, "trajectory_writer");
  if (!trajectory_writer) return std::unexpected(trajectory_writer.error());
  auto status_writer = bus::Writer<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_writer");
  if (!status_writer) return std::unexpected(status_writer.error());
  // The other actors' heartbeats: which task each works on (task_choice.hpp). Without them
  // (DDS-Security permissions made before actors read dancerl/status) the actor still works,
  // only blind to the others' tasks.
  auto status_reader = bus::Reader<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_reader");
  if (!status_reader)
    std::fprintf(stderr,
                 "dancerl actor: cannot read dancerl/status (%s): going on without knowing which tasks the other "
                 "actors work on (with --secure: make the certificates again with deploy/security/make-certs.sh)\n",
                 status_reader.error().message.c_str());

  const std::string actor_id = wire::process_id();
  const auto started = Clock::now();
  nn::ThreadPool pool(o.threads);
  ActorReport report;
  std::optional<msg::Catalog> catalog;
  std::optional<Current> current;
  std::map<std::string, uint64_t> learners;  // run id -> the learner whose weights are taken
  uint64_t heartbeat = 0;
  int64_t working_on = -1;  // the task being sampled and scored, -1 when none
  auto last_heartbeat = Clock::now() - std::chrono::seconds(10);
  auto last_weights = Clock::now();
  auto last_published = Clock::now();  // or the last redo of unaccepted tasks
  std::string state = "waiting for the catalog and weights";
  std::set<std::string> logged;  // refusal kinds logged once
  auto log_once = [&](const std::string& kind, const std::string& message) {
    if (logged.insert(kind).second) std::fprintf(stderr, "dancerl actor: %s\n", message.c_str());
  };

  auto send_heartbeat = [&] {
    const msg::Status s =
        wire::make_status(current ? current->run_id : "", "actor", heartbeat++,
                          current ? static_cast<int64_t>(current->version) : -1, state,
                          {{"published", static_cast<double>(report.published)},
                           {"stale", static_cast<double>(report.stale)},
                           {"failed_writes", static_cast<double>(report.failed_writes)},
                           {"refused_weights", static_cast<double>(report.refused_weights)},
                           {"conflicts", static_cast<double>(report.conflicts)},
                           {"sample_s", report.sample_s},
                           {"score_s", report.score_s},
                           {"idle_s", report.idle_s},
                           {"uptime_s", seconds_since(started)},
                           {"task", static_cast<double>(working_on)}});
    (void)(*status_writer)->write(s);
    last_heartbeat = Clock::now();
  };

  // Takes whatever arrived on the three input topics; true when the weights changed.
  auto poll = [&]() -> bool {
    bool changed = false;
    std::vector<msg::Catalog> catalogs;
    (*catalog_reader)->take(catalogs);
    for (msg::Catalog& c : catalogs) {
      if (!o.run.empty() && c.run_id() != o.run) continue;
      if (auto ok = wire::check_catalog(c); !ok) {
        log_once("catalog", ok.error().message);
        continue;
      }
      catalog = std::move(c);
    }
    std::vector<msg::Weights> weights;
    (*weights_reader)->take(weights);
    for (const msg::Weights& w : weights) {
      if (!o.run.empty() && w.run_id() != o.run) continue;
      // One learner per run: the first whose weights arrive. Another publishing under the
      // same run id (a second learner started by mistake) is refused, never mixed in.
      const uint64_t learner = learners.try_emplace(w.run_id(), w.learner_id()).first->second;
      if (w.learner_id() != learner) {
        ++report.conflicts;
        if (logged.insert("conflict " + std::to_string(w.learner_id())).second)
          std::fprintf(stderr,
                       "dancerl actor: CONFLICT: weights of a second learner (id %016llx) under "
                       "run '%s', whose "
                       "learner is %016llx: refused\n",
                       static_cast<unsigned long long>(w.learner_id()), w.run_id().c_str(),
                       static_cast<unsigned long long>(learner));
        continue;
      }
      if (current && current->run_id == w.run_id() && w.version() == current->version) {
        // The same version again: a learner restarted with --resume (a new writer; the
        // same writer rediscovered after a network cut does not resend what this reader
        // already had). What this actor sent the dead learner is lost, so its tasks are
        // open again (the new learner drops what it already has as duplicates).
        current->mine.clear();
        current->done.clear();
        log_once("again", "weights v" + std::to_string(w.version()) +
                              " again (the learner restarted): its open tasks are redone");
        continue;
      }
      // An older version means the learner resumed from an older checkpoint: it is the
      // version the learner collects now, so it is taken like a new one.
      if (current && current->run_id == w.run_id() && w.version() < current->version)
        log_once("back", "weights v" + std::to_string(w.version()) + " after v" + std::to_string(current->version) +
                             ": the learner resumed from an older checkpoint");
      auto model = wire::read_weights(w);
      if (!model) {
        ++report.refused_weights;
        log_once("weights", model.error().message);
        continue;
      }
      const bool same_config = current && current->model.config == model->config;
      Current next;
      next.run_id = w.run_id();
      next.version = w.version();
      next.tasks = w.tasks();
      if (same_config) next.denoiser = std::move(current->denoiser);
      else next.denoiser = std::make_unique<diffusion::Denoiser<float>>(model->config);
      next.model = std::move(*model);
      current = std::move(next);
      last_weights = Clock::now();
      changed = true;
      if (o.verbose)
        std::fprintf(stderr, "dancerl actor %s: weights v%u of run %s (%zu tasks)\n",
                     actor_id.c_str(), current->version, current->run_id.c_str(), current->tasks.size());
    }
    std::vector<msg::Progress> progress;
    (*progress_reader)->take(progress);
    for (const msg::Progress& p : progress)
      if (current && p.run_id() == current->run_id && p.version() == current->version)
        current->done.insert(p.done().begin(), p.done().end());
    std::vector<msg::Status> statuses;
    if (status_reader) (*status_reader)->take(statuses);
    for (const msg::Status& st : statuses) {
      if (!current || st.role() != "actor" || st.run_id() != current->run_id) continue;
      const std::string peer = wire::status_sender(st);
      if (peer == actor_id) continue;
      const std::optional<double> task = wire::status_counter(st, "task");
      if (st.weights_version() != static_cast<int64_t>(current->version) || !task || *task < 0) {
        current->peers.erase(peer);  // idle, on another version, or an actor without the counter
        continue;
      }
      auto [it, fresh] = current->peers.try_emplace(peer);
      if (fresh || it->second.task != static_cast<uint32_t>(*task))
        it->second = {static_cast<uint32_t>(*task), Clock::now(), 0.0};
      it->second.task_s = mean_task_s(wire::status_counter(st, "sample_s").value_or(0),
                                      wire::status_counter(st, "score_s").value_or(0),
                                      wire::status_counter(st, "published").value_or(0));
    }
    return changed;
  };

  uint64_t pick_counter = 0;
  while (!stop.load()) {
    working_on = -1;
    poll();
    if (seconds_since(last_heartbeat) >= 1.0) send_heartbeat();
    if (o.max_samples > 0 && report.published >= o.max_samples) break;
    if (o.exit_idle_s > 0 && seconds_since(last_weights) > o.exit_idle_s) break;
    const bool ready = current && catalog && catalog->run_id() == current->run_id;
    // Tasks nobody finished and this actor has not done; among them one no other actor is
    // working on, at random (task_choice.hpp; when two take the same, the learner keeps the
    // first).
    std::vector<const msg::Task*> open;
    if (ready)
      for (const msg::Task& t : current->tasks)
        if (!current->done.count(t.id()) && !current->mine.count(t.id())) open.push_back(&t);
    std::optional<size_t> chosen;
    if (!open.empty()) {
      std::vector<uint32_t> ids;
      for (const msg::Task* t : open) ids.push_back(t->id());
      std::vector<Claim> claims;
      for (const auto& [peer, p] : current->peers) claims.push_back({p.task, seconds_since(p.since), p.task_s});
      chosen = choose_task(ids, claims, mean_task_s(report.sample_s, report.score_s, static_cast<double>(report.published)),
                           nn::random_bits(std::hash<std::string>{}(actor_id), 7, pick_counter++));
    }
    if (!chosen) {  // nothing to take now
      // Tasks this actor published that the learner has not accepted after kRedoAfterS
      // were lost: a network cut longer than the participant lease unmatches the writer,
      // and what it wrote meanwhile is never resent. Once a reader is matched again they
      // are redone (a copy the learner already has is dropped as a duplicate).
      if (ready && open.empty() && seconds_since(last_published) > kRedoAfterS &&
          (*trajectory_writer)->matched() > 0) {
        const size_t redo =
            std::erase_if(current->mine, [&](uint32_t id) { return current->done.count(id) == 0; });
        last_published = Clock::now();
        if (redo > 0) {
          std::fprintf(stderr, "dancerl actor %s: %zu tasks of v%u not accepted after %.0f s: redoing them\n",
                       actor_id.c_str(), redo, current->version, kRedoAfterS);
          continue;
        }
      }
      // Open tasks left means every one is in other hands (task_choice.hpp).
      state = !open.empty() ? "waiting for the last tasks"
              : ready      ? "waiting for new weights"
                           : "waiting for the catalog and weights";
      const auto idle = Clock::now();
      (*weights_reader)->wait(std::chrono::milliseconds(100));
      report.idle_s += seconds_since(idle);
      continue;
    }
    const msg::Task task = *open[*chosen];
    const msg::Track* track = wire::find_track(*catalog, task.track_id());
    const diffusion::DenoiserConfig& config = current->model.config;
    if (track == nullptr || task.start_frame() < 0 || task.start_frame() + config.frames > track->frames()) {
      log_once("task", "task " + std::to_string(task.id()) + " names music '" + task.track_id() +
                           "' or a window the catalog does not have; skipped");
      current->mine.insert(task.id());
      continue;
    }
    state = "sampling v" + std::to_string(current->version);
    working_on = task.id();
    send_heartbeat();  // tells the other actors at once (task_choice.hpp)
    const auto t_sample = Clock::now();
    const Matrix<float> features =
        wire::track_features(*track).middleRows(task.start_frame(), config.frames);
    const Matrix<float> music = wire::music_input(current->model, features);
    diffusion::Sampler<float> sampler(*current->denoiser, pool, current->model.sampler);
    diffusion::SampleOptions<float> sample_options;
    std::optional<diffusion::FootGuidance> guidance;
    if (o.foot_guidance.weight > 0) {
      guidance.emplace(motion::make_skeleton(scorer.config().height_m),
                       current->model.motion_normalizer, o.foot_guidance);
      sample_options.guide = [&guidance](int, const Matrix<float>& x0, Matrix<float>& dx0) {
        guidance->prediction_step(x0, dx0);
      };
    }
    const diffusion::Chain<float> chain =
        sampler.sample(current->model.params, music, task.seed(), sample_options);
    const double sample_s = seconds_since(t_sample);

    const auto t_score = Clock::now();
    // The dance this chain stands for is its last step's clamped prediction (EDGE returns
    // it at the last step); x_0 itself carries sigma_K z more, ~0.006 per normalized value,
    // which is ~2 cm of per-frame jitter of the root and would be scored as foot sliding.
    const motion::RowMatrixXd frames =
        current->model.motion_normalizer.denormalize(chain.x0_hat.cast<double>().eval());
    motion::DecodedFrames decoded = motion::decode(frames, 30.0);
    if (o.hold_contacts)  // part of the reward's function of the sample, not of its chain
      diffusion::hold_contacts(decoded.motion, decoded.contacts,
                               motion::make_skeleton(scorer.config().height_m),
                               o.foot_guidance.contact_threshold);
    const auto score = scorer.score(decoded.motion, wire::window_beats(*track, task.start_frame(), config.frames));
    const double score_s = seconds_since(t_score);
    if (!score) {
      log_once("score", "scoring failed: " + score.error().message);
      current->mine.insert(task.id());
      continue;
    }
    if (poll()) {  // the weights moved on while this sample was made: it is of no use
      ++report.stale;
      continue;
    }
    msg::Trajectory t;
    t.run_id(current->run_id);
    t.version(current->version);
    t.actor_id(actor_id);
    t.task_id(task.id());
    t.track_id(task.track_id());
    t.start_frame(task.start_frame());
    t.seed(task.seed());
    t.steps(chain.steps());
    t.frames(config.frames);
    t.channels(config.motion_channels);
    std::vector<float> latents;
    latents.reserve(static_cast<size_t>(chain.steps() + 1) * static_cast<size_t>(chain.latents[0].size()));
    for (const Matrix<float>& x : chain.latents) latents.insert(latents.end(), x.data(), x.data() + x.size());
    t.latents(std::move(latents));
    t.log_probs(chain.log_probs);
    std::vector<float> shifts;  // empty without guidance
    for (const Matrix<float>& s : chain.mean_shifts)
      shifts.insert(shifts.end(), s.data(), s.data() + s.size());
    t.mean_shifts(std::move(shifts));
    t.r_imit(score->r_imit);
    t.r_anti(score->r_anti);
    t.r_policy(score->r_policy);
    t.failed(score->failed);
    std::vector<msg::NamedValue> metrics;
    for (const auto& [name, value] : score->metrics) {
      msg::NamedValue v;
      v.name(name);
      v.value(value);
      metrics.push_back(v);
    }
    t.metrics(std::move(metrics));
    t.sample_seconds(sample_s);
    t.score_seconds(score_s);
    t.publish_seconds(report.published > 0 ? report.publish_s / static_cast<double>(report.published) : 0.0);
    t.checksum(wire::trajectory_checksum(t));
    t.learner_id(learners[current->run_id]);
    const auto t_publish = Clock::now();
    if (auto written = (*trajectory_writer)->write(t); !written) {
      ++report.failed_writes;
      log_once("write", written.error().message);
      continue;
    }
    report.publish_s += seconds_since(t_publish);
    last_published = Clock::now();
    report.sample_s += sample_s;
    report.score_s += score_s;
    ++report.published;
    current->mine.insert(task.id());
    if (o.verbose)
      std::fprintf(stderr, "dancerl actor %s: v%u task %u (%s) r_imit %.3f r_anti %.3f, %.2f s + %.2f s\n",
                   actor_id.c_str(), current->version, task.id(), task.track_id().c_str(),
                   score->r_imit, score->r_anti, sample_s, score_s);
  }
  state = "stopped";
  send_heartbeat();
  return report;
}

}  // namespace dancerl::actor
