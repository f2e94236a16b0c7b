#include "actor/policy_actor.hpp"

#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <thread>

#include "core/physics/tracking_env.hpp"
#include "core/policy/rollout.hpp"
#include "idl/bus/bus.hpp"
#include "idl/policyPubSubTypes.h"
#include "idl/rlPubSubTypes.h"
#include "idl/statusPubSubTypes.h"
#include "idl/wire/policy_wire.hpp"

namespace dancerl::actor {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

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

// The first task not done, starting from this actor's own offset.
std::optional<uint32_t> pick_task(const wire::PolicyWork& work, const std::set<uint32_t>& done,
                                  const std::set<uint32_t>& mine, size_t offset) {
  const size_t n = work.tasks.size();
  for (size_t i = 0; i < n; ++i) {
    const uint32_t k = static_cast<uint32_t>((offset + i) % n);
    if (!done.count(k) && !mine.count(k)) return k;
  }
  return std::nullopt;
}

}  // namespace

Result<ActorReport> run_policy_actor(const ActorOptions& o, const std::atomic<bool>& stop) {
  auto participant = bus::Participant::create({.domain = o.domain, .name = "dancerl actor", .security = o.security});
  if (!participant) return std::unexpected(participant.error());
  auto motions_reader = bus::Reader<msg::MotionCatalogPubSubType>::create(*participant, wire::kMotionsTopic, "catalog_reader");
  if (!motions_reader) return std::unexpected(motions_reader.error());
  auto weights_reader = bus::Reader<msg::PolicyWeightsPubSubType>::create(*participant, wire::kPolicyWeightsTopic, "weights_reader");
  if (!weights_reader) return std::unexpected(weights_reader.error());
  auto progress_reader = bus::Reader<msg::ProgressPubSubType>::create(*participant, wire::kPolicyProgressTopic, "progress_reader");
  if (!progress_reader) return std::unexpected(progress_reader.error());
  auto rollout_writer = bus::Writer<msg::RolloutPubSubType>::create(*participant, wire::kRolloutsTopic, "trajectory_writer");
  if (!rollout_writer) return std::unexpected(rollout_writer.error());
  auto status_writer = bus::Writer<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_writer");
  if (!status_writer) return std::unexpected(status_writer.error());

  const std::string actor_id = wire::process_id();
  const size_t offset = std::hash<std::string>{}(actor_id);
  std::string run;  // the run worked for (o.run, or the first seen)
  std::optional<policy::ReferenceSet> references;
  bool catalog_changed = false;
  std::optional<wire::PolicyWork> work;
  std::optional<policy::ActingPolicy> policy;
  std::set<uint32_t> done, mine;
  Workbench bench;
  ActorReport report;
  uint64_t seq = 0;
  auto last_weights = Clock::now(), last_beat = Clock::now() - std::chrono::seconds(10);
  std::set<std::string> logged;
  auto log_once = [&](const std::string& kind, const std::string& what) {
    if (logged.insert(kind).second) std::fprintf(stderr, "dancerl actor: %s (logged once)\n", what.c_str());
  };
  auto beat = [&](const char* state) {
    if (seconds_since(last_beat) < 1.0) return;
    last_beat = Clock::now();
    (void)(*status_writer)->write(wire::make_status(run, "actor", seq++, work ? work->version : -1, state,
                                                    {{"published", static_cast<double>(report.published)},
                                                     {"stale", static_cast<double>(report.stale)},
                                                     {"refused_weights", static_cast<double>(report.refused_weights)}}));
  };
  // Takes what the topics hold; true when newer weights replaced the current ones.
  auto poll = [&]() -> bool {
    std::vector<msg::MotionCatalog> catalogs;
    (*motions_reader)->take(catalogs);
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
    (*weights_reader)->take(weights);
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
      replaced = true;
      last_weights = Clock::now();
    }
    std::vector<msg::Progress> progress;
    (*progress_reader)->take(progress);
    for (const msg::Progress& p : progress)
      if (work && p.run_id() == run && p.version() == work->version) done.insert(p.done().begin(), p.done().end());
    return replaced;
  };

  while (!stop.load()) {
    poll();
    if (o.exit_idle_s > 0 && seconds_since(last_weights) > o.exit_idle_s) break;
    if (o.max_samples > 0 && report.published >= o.max_samples) break;
    const std::optional<uint32_t> task =
        (work && references) ? pick_task(*work, done, mine, offset) : std::nullopt;
    if (!task) {
      beat("idle");
      const auto t = Clock::now();
      (*weights_reader)->wait(std::chrono::milliseconds(200));
      report.idle_s += seconds_since(t);
      continue;
    }
    if (auto s = prepare(bench, *references, work->model.observation_layout, catalog_changed); !s) {
      ++report.refused_weights;
      log_once("prepare", "cannot act with policy v" + std::to_string(work->version) + ": " + s.error().message);
      work.reset();
      continue;
    }
    catalog_changed = false;
    beat("collecting");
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
    if (auto w = (*rollout_writer)->write(wire::make_rollout(run, work->learner_id, actor_id, *rollout)); !w) {
      ++report.failed_writes;
      log_once("write", w.error().message);
    } else {
      ++report.published;
      if (o.verbose)
        std::printf("v%u task %u: %lld steps, %d episodes, %d falls, %.2f s\n", version, *task,
                    static_cast<long long>(rollout->steps()), rollout->episodes, rollout->falls, rollout->seconds);
    }
    report.publish_s += seconds_since(p);
  }
  return report;
}

}  // namespace dancerl::actor
