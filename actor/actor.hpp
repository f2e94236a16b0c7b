#pragma once
// `dancerl actor`: a stateless worker. It learns the catalog and the newest weights from the
// topics, picks a task of the current version that nobody has finished (dancerl/progress) and
// no other actor is working on (their heartbeats; task_choice.hpp),
// samples the dance (DDIM with eta > 0, guidance), scores it in MuJoCo, and publishes the
// trajectory. New weights are taken as soon as they arrive; a sample of weights that were
// replaced while it was being made is not published. Heartbeats on dancerl/status.

#include <atomic>
#include <cstdint>
#include <string>

#include "core/common/error.hpp"
#include "core/diffusion/foot_guidance.hpp"
#include "idl/bus/security.hpp"

namespace dancerl::actor {

struct ActorOptions {
  int domain = 0;
  int threads = 1;            // sampler threads (a guided dance keeps 2 busy)
  std::string run;            // only work for this run id (empty: any)
  int64_t max_samples = 0;    // stop after publishing this many (0: run until stopped)
  double exit_idle_s = 0;     // stop after this long without weights (0: never)
  bool verbose = false;
  // "finetune": the dance model's fine-tuning (run_actor); "policy": the imitation policy's
  // training (policy_actor.hpp, run_policy_actor).
  std::string job = "finetune";
  // --imitator FILE: a policy file (dancerl policy train) imitates every sample instead of
  // the PD tracker (core/policy/policy_imitator.hpp); empty: the PD tracker.
  std::string imitator;
  // The foot-ground guidance of every sample's chain and the contact hold of its dance
  // (core/diffusion/foot_guidance.hpp); weight 0 and false, the defaults: neither. A guided
  // chain's trajectory carries its mean shifts, with which the learner can replay it exactly
  // (and its score gradient is that of the shifted Gaussians).
  diffusion::FootGuidanceConfig foot_guidance;
  bool hold_contacts = false;
  bus::SecurityOptions security;  // --secure DIR: DDS-Security (identity "actor")
  bool operator==(const ActorOptions&) const = default;  // a flag round trip (cli/) compares
};

struct ActorReport {
  int64_t published = 0;
  int64_t stale = 0;          // samples of replaced weights, not published
  int64_t failed_writes = 0;
  int64_t refused_weights = 0;
  int64_t conflicts = 0;  // weights of a second learner under the run's id, refused
  double sample_s = 0, score_s = 0, publish_s = 0, idle_s = 0;
};

Result<ActorReport> run_actor(const ActorOptions& options, const std::atomic<bool>& stop);

}  // namespace dancerl::actor
