#pragma once
// `dancerl actor --job policy`: a stateless worker of the imitation policy's training. It
// learns the reference clips (dancerl/motions) and the newest policy with its tasks
// (dancerl/policy_weights) from the topics, takes a task nobody has finished
// (dancerl/policy_progress) and no other actor holds (their heartbeats, peers.hpp; the choice
// is task_choice.hpp's, as for the fine-tuning actors), collects the rollout in MuJoCo
// (core/policy/rollout.hpp: the task's seed makes it the same rollout on any machine) and publishes
// it (dancerl/rollouts). A rollout of weights that were replaced while it was collected is not
// published. Heartbeats on dancerl/status announce the task in hand and the one published last.

#include <atomic>

#include "actor/actor.hpp"
#include "core/common/error.hpp"

namespace dancerl::actor {

// ActorOptions' max_samples counts rollouts here; threads is unused (one environment).
Result<ActorReport> run_policy_actor(const ActorOptions& options, const std::atomic<bool>& stop);

}  // namespace dancerl::actor
