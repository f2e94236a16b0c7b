#pragma once
// The policy learner's iteration record on dancerl/iterations (idl/rl.idl Iteration, shared
// with fine-tuning): PPO's and AMP's curves, the drop counts, the learner's settings, and the
// rollouts the update used, one AcceptedSample per task, so the evaluator archives exactly
// the learner's rollouts, once, whatever it saw of the rollouts topic.
//
// A rollout as an archived sample (storage/metrics_store samples table): task_id, actor_id, seed
// as they are; track_id "" and start_frame 0 (a rollout spans episodes of many clips);
// r_imit the mean r_G per step (eq. 5 per frame + eq. 1's residual term), r_anti the mean r_S
// (AMP's style reward; 0 without a discriminator), r_policy the mean r = w_G r_G + w_S r_S;
// failed when an episode fell; its metrics: steps, episodes, falls, mean_r_goal,
// mean_r_style, mean_reward, mean_episode_return (sum of r_G per episode);
// sample_seconds the actor's collection time.

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/policy/rollout.hpp"
#include "core/policy/trainer.hpp"
#include "idl/rl.h"

namespace dancerl::learner {

// Who sent an accepted rollout and when the learner took it.
struct RolloutOrigin {
  std::string actor_id;
  double received_unix_s = 0;
};

struct PolicyRecordInput {
  std::string run_id;
  uint64_t learner_key = 0;  // wire::policy_learner_key of the learner's id
  uint32_t version = 0;
  const policy::IterationStats* stats = nullptr;
  std::span<const policy::Rollout> rollouts;             // in task order, as trained on
  std::span<const RolloutOrigin> origins;                // one per rollout
  std::vector<std::pair<std::string, int64_t>> dropped;  // reason -> count
  std::vector<std::pair<std::string, double>> params;
};

// PPO's and AMP's curves of one iteration (metric names as `policy train`'s curve.csv).
std::vector<msg::NamedValue> policy_iteration_metrics(const policy::IterationStats& stats);
// The accepted sample of rollout `k` of an iteration.
msg::AcceptedSample accepted_rollout(const policy::Rollout& rollout, const RolloutOrigin& origin,
                                     const policy::IterationStats& stats, size_t k);
msg::Iteration policy_iteration_record(const PolicyRecordInput& in, double time_unix_s);

}  // namespace dancerl::learner
