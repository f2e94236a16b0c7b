#pragma once
// Between the policy job's messages (idl/policy.idl) and core/policy's types: conversions,
// checksums and the checks every receiver runs before trusting a message. A refusal names
// its kind (a short stable word, for counters) as wire.hpp's do.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/control/policy_file.hpp"
#include "core/policy/rollout.hpp"
#include "idl/policy.h"
#include "idl/wire/wire.hpp"

namespace dancerl::wire {

// The policy job's topics; QoS profiles as the fine-tuning topics they mirror: motions as
// the catalog, policy weights as weights, rollouts as trajectories, policy progress as
// progress. Iterations and status are shared with fine-tuning.
inline constexpr const char* kMotionsTopic = "dancerl/motions";
inline constexpr const char* kPolicyWeightsTopic = "dancerl/policy_weights";
inline constexpr const char* kPolicyProgressTopic = "dancerl/policy_progress";
inline constexpr const char* kRolloutsTopic = "dancerl/rollouts";

// Upper bound on a rollout's floats (checked before anything is read).
inline constexpr size_t kMaxRolloutFloats = size_t{256} << 20;

// --- the motion catalog -------------------------------------------------------------------
msg::MotionCatalog make_motion_catalog(const std::string& run_id, const policy::ReferenceSet& references);
// Checks the checksum, every clip's shape and values.
Result<policy::ReferenceSet> read_motion_catalog(const msg::MotionCatalog& catalog);

// The policy learner's id (a string, PolicyWeights::learner_id) as the 64-bit learner id the
// shared topics carry (Iteration::learner_id): FNV-1a of its bytes, never 0 (0 is "none").
uint64_t policy_learner_key(const std::string& learner_id);

// --- weights and work ---------------------------------------------------------------------
struct PolicyWork {
  uint32_t version = 0;
  std::string learner_id;
  control::PolicyModel model;
  policy::RolloutConfig rollout;
  std::vector<msg::RolloutTask> tasks;
};
msg::PolicyWeights make_policy_weights(const std::string& run_id, const PolicyWork& work);
// Checks the model's bytes (their own checksum and shapes), the step counts and the tasks.
Result<PolicyWork> read_policy_weights(const msg::PolicyWeights& weights);

// --- rollouts -----------------------------------------------------------------------------
uint32_t rollout_checksum(const msg::Rollout& rollout);
msg::Rollout make_rollout(const std::string& run_id, const std::string& learner_id,
                          const std::string& actor_id, const policy::Rollout& rollout);

// The rollout of a message, checked against what its version's weights say: run id, sizes
// (observation, action and feature widths, steps), every value finite, checksum.
struct RolloutShape {
  long observations = 0, actions = 0, features = 0;
  long steps = 0;
};
Result<policy::Rollout> read_rollout(const msg::Rollout& rollout, const std::string& run_id,
                                     const RolloutShape& shape, Refusal& refusal);

}  // namespace dancerl::wire
