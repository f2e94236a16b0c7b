#include "actor/policy_actor.hpp"

#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <thread>

#include "actor/peers.hpp"
#include "actor/task_choice.hpp"
#include "core/nn/random.hpp"
#include "core/physics/tracking_env.hpp"
#include "core/policy/rollout.hpp"
#include "idl/bus/bus.hpp"
#include "idl/policyPubSubTypes.h"
#include "idl/rlPubSubTypes.h"
#include "idl/statusPubSubTypes.h"
#include "idl/wire/policy_wire.hpp"

namespace dancerl::actor {

namespace {

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// What the actor works with: the references and the environment of the current policy's
// layout, rebuilt only when the catalog or the layout changes.
struct Workbench {
  std::string layout;
  std::shared_ptr<const physics::Humanoid> humanoid;
  std::optional<physics::TrackingEnv> env;
  std::optional<policy::PreparedReferences> references;
};

Status prepare(Workbench& bench, const policy::ReferenceSet& references, const std::string& layout,
               bool catalog_changed) {
  if (bench.env && bench.layout == layout && !catalog_changed) return {};
  auto config = physics::env_config_from_layout(layout);
  if (!config) return std::unexpected(config.error());
  auto humanoid = physics::make_env_humanoid(motion::make_skeleton(references.height_m), *config);
  if (!humanoid) return std::unexpected(humanoid.error());
  auto env = physics::TrackingEnv::create(*humanoid, *config);
  if (!env) return std::unexpected(env.error());
  if (env->observation_layout() != layout)
    return fail("the policy's observation layout '" + layout + "' is not this build's '" +
                env->observation_layout() + "'");
  auto prepared = policy::prepare_references(**humanoid, references);
  if (!prepared) return std::unexpected(prepared.error());
  bench.layout = layout;
  bench.humanoid = *humanoid;
  bench.env.emplace(std::move(*env));
  bench.references = std::move(*prepared);
  return {};
}

// The task to take (task_choice.hpp): one of `work` nobody has finished and this actor has
// not done, that no other actor holds, those of this actor's stripe first.
std::optional<uint32_t> pick_task(const wire::PolicyWork& work, const std::set<uint32_t>& done,
                                  const std::set<uint32_t>& mine, const Peers& peers,
                                  const std::string& run, const ActorReport& report,
                                  uint64_t random) {
  std::vector<uint32_t> open;
  for (uint32_t k = 0; k < work.tasks.size(); ++k)
    if (!done.count(k) && !mine.count(k)) open.push_back(k);
  if (open.empty()) return std::nullopt;
  const auto i = choose_task(open, peers.claims(run, work.version),
                             mean_task_s(report.sample_s, 0, static_cast<double>(report.published)),
                             random, peers.stripe(run));
  if (!i) return std::nullopt;
  return open[*i];
}

// The policy actor's readers and writers; no peer reader when the permissions lack it.
struct Topics {
  std::unique_ptr<bus::Reader<msg::MotionCatalogPubSubType>> motions;
  std::unique_ptr<bus::Reader<msg::PolicyWeightsPubSubType>> weights;
  std::unique_ptr<bus::Reader<msg::ProgressPubSubType>> progress;
  std::unique_ptr<bus::Writer<msg::RolloutPubSubType>> rollouts;
  std::unique_ptr<bus::Writer<msg::StatusPubSubType>> status;
  std::unique_ptr<bus::Reader<msg::StatusPubSubType>> peers;
};

Result<Topics> open_topics(const std::shared_ptr<bus::Participant>& participant) {
  Topics t;
  auto motions = bus::Reader<msg::MotionCatalogPubSubType>::create(participant, wire::kMotionsTopic,
                                                                   "catalog_reader");
  if (!motions) return std::unexpected(motions.error());
  t.motions = std::move(*motions);
  auto weights = bus::Reader<msg::PolicyWeightsPubSubType>::create(
      participant, wire::kPolicyWeightsTopic, "weights_reader");
  if (!weights) return std::unexpected(weights.error());
  t.weights = std::move(*weights);
  auto progress = bus::Reader<msg::ProgressPubSubType>::create(
      participant, wire::kPolicyProgressTopic, "progress_reader");
  if (!progress) return std::unexpected(progress.error());
  t.progress = std::move(*progress);
  auto rollouts = bus::Writer<msg::RolloutPubSubType>::create(participant, wire::kRolloutsTopic,
                                                              "trajectory_writer");
  if (!rollouts) return std::unexpected(rollouts.error());
  t.rollouts = std::move(*rollouts);
  auto status =
      bus::Writer<msg::StatusPubSubType>::create(participant, wire::kStatusTopic, "status_writer");
  if (!status) return std::unexpected(status.error());
  t.status = std::move(*status);
  t.peers = open_peer_reader(participant);  // which tasks the other actors hold (peers.hpp)
  return t;
}

}  // namespace

Result<ActorReport> run_policy_actor(const ActorOptions& o, const std::atomic<bool>& stop) {
  auto participant = bus::Participant::create(
      {.domain = o.domain, .name = "dancerl actor", .security = o.security});
  if (!participant) return std::unexpected(participant.error());
  auto topics = open_topics(*participant);
  if (!topics) return std::unexpected(topics.error());
  Topics& bus = *topics;

  const std::string actor_id = wire::process_id();
  const auto started = Clock::now();
  std::string run;  // the run worked for (o.run, or the first seen)
  std::optional<policy::ReferenceSet> references;
  bool catalog_changed = false;
  std::optional<wire::PolicyWork> work;
  std::optional<policy::ActingPolicy> policy;
  std::set<uint32_t> done, mine;
  Peers peers(actor_id);
  int64_t working_on = -1, sent = -1;  // announced in the heartbeats (peers.hpp)
  Workbench bench;
  ActorReport report;
  uint64_t seq = 0, picks = 0;
  auto last_weights = Clock::now(), last_beat = Clock::now() - std::chrono::seconds(10);
  std::set<std::string> logged;
  auto log_once = [&](const std::string& kind, const std::string& what) {
    if (logged.insert(kind).second)
      std::fprintf(stderr, "dancerl actor: %s (logged once)\n", what.c_str());
  };
  // A heartbeat at most every second, or at once (`now`: a task was just taken, which the
  // other actors must hear before they choose theirs).
  auto beat = [&](const char* state, bool now) {
    if (!now && seconds_since(last_beat) < 1.0) return;
    last_beat = Clock::now();
    (void)bus.status->write(
        wire::make_status(run, "actor", seq++, work ? work->version : -1, state,
                          actor_counters(report, seconds_since(started), working_on, sent)));
  };
  // Takes what the topics hold; true when newer weights replaced the current ones.
  auto poll = [&]() -> bool {
    std::vector<msg::MotionCatalog> catalogs;
    bus.motions->take(catalogs);
    for (const msg::MotionCatalog& c : catalogs) {
      if ((!o.run.empty() && c.run_id() != o.run) || (!run.empty() && c.run_id() != run)) continue;
      auto set = wire::read_motion_catalog(c);
      if (!set) {
        log_once("catalog", "refused a motion catalog: " + set.error().message);
        continue;
      }
      run = c.run_id();
      references = std::move(*set);
      catalog_changed = true;
    }
    bool replaced = false;
    std::vector<msg::PolicyWeights> weights;
    bus.weights->take(weights);
    for (const msg::PolicyWeights& w : weights) {
      if ((!o.run.empty() && w.run_id() != o.run) || (!run.empty() && w.run_id() != run)) continue;
      auto parsed = wire::read_policy_weights(w);
      if (!parsed) {
        ++report.refused_weights;
        log_once("weights", "refused policy weights: " + parsed.error().message);
        continue;
      }
      run = w.run_id();
      policy.emplace(parsed->model);
      work = std::move(*parsed);
      done.clear();
      mine.clear();
      sent = -1;
      replaced = true;
      last_weights = Clock::now();
    }
    std::vector<msg::Progress> progress;
    bus.progress->take(progress);
    for (const msg::Progress& p : progress)
      if (work && p.run_id() == run && p.version() == work->version)
        done.insert(p.done().begin(), p.done().end());
    std::vector<msg::Status> statuses;
    if (bus.peers) bus.peers->take(statuses);
    for (const msg::Status& st : statuses) peers.on_status(st);
    return replaced;
  };

  while (!stop.load()) {
    working_on = -1;
    poll();
    if (o.exit_idle_s > 0 && seconds_since(last_weights) > o.exit_idle_s) break;
    if (o.max_samples > 0 && report.published >= o.max_samples) break;
    const uint64_t random = nn::random_bits(std::hash<std::string>{}(actor_id), 7, picks++);
    const bool listened = !bus.peers || seconds_since(started) >= kHearPeersS;
    const std::optional<uint32_t> task =
        (work && references && listened) ? pick_task(*work, done, mine, peers, run, report, random)
                                         : std::nullopt;
    if (!task) {  // nothing open, or every open task in other hands (task_choice.hpp)
      beat(work ? "waiting for the last tasks or new weights" : "idle", false);
      const auto t = Clock::now();
      bus.weights->wait(std::chrono::milliseconds(100));
      report.idle_s += seconds_since(t);
      continue;
    }
    if (auto s = prepare(bench, *references, work->model.observation_layout, catalog_changed); !s) {
      ++report.refused_weights;
      log_once("prepare", "cannot act with policy v" + std::to_string(work->version) + ": " +
                              s.error().message);
      work.reset();
      continue;
    }
    catalog_changed = false;
    working_on = *task;
    beat("collecting", true);
    const uint32_t version = work->version;
    const auto t = Clock::now();
    auto rollout = policy::collect_rollout(*bench.env, *policy, *bench.references, work->rollout,
                                           work->tasks[*task].seed());
    report.sample_s += seconds_since(t);
    if (!rollout) return std::unexpected(rollout.error());
    rollout->version = version;
    rollout->task_id = *task;
    mine.insert(*task);
    if (poll() || !work || work->version != version) {  // replaced while collecting
      ++report.stale;
      continue;
    }
    const auto p = Clock::now();
    if (auto w = bus.rollouts->write(wire::make_rollout(run, work->learner_id, actor_id, *rollout));
        !w) {
      ++report.failed_writes;
      log_once("write", w.error().message);
    } else {
      ++report.published;
      sent = *task;
      if (o.verbose)
        std::printf("v%u task %u: %lld steps, %d episodes, %d falls, %.2f s\n", version, *task,
                    static_cast<long long>(rollout->steps()), rollout->episodes, rollout->falls,
                    rollout->seconds);
    }
    report.publish_s += seconds_since(p);
  }
  return report;
}

}  // namespace dancerl::actor
