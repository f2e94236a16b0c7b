#pragma once
// A rollout: the experience of one task of an iteration, collected by an actor with one
// version of the imitation policy. Several episodes back to back: each starts at a random
// frame of a random reference clip (reference-state initialization) and ends at a fall
// (terminal), at the clip's end or after max_episode_steps (truncated), or where the
// rollout's step budget runs out (truncated too). The learner normalizes the observations
// with the version's normalizer, recomputes values, adds AMP's style reward and runs PPO.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/control/policy.hpp"
#include "core/control/policy_file.hpp"
#include "core/motion/motion.hpp"
#include "core/nn/tensor.hpp"
#include "core/physics/tracking_env.hpp"
#include "core/policy/acting_policy.hpp"
#include "core/policy/references.hpp"

namespace dancerl::policy {

using nn::Index;
using nn::Matrix;

// The reference clips prepared once for the environments of one humanoid (resetting onto a
// prepared clip costs 0.1 ms; preparing it, ~5 us a frame).
struct PreparedReferences {
  std::vector<std::string> ids;
  std::vector<std::shared_ptr<const physics::EnvReference>> clips;

  size_t size() const { return clips.size(); }
};

Result<PreparedReferences> prepare_references(const physics::Humanoid& humanoid,
                                              const ReferenceSet& references);

// Step flags (one byte per step).
inline constexpr uint8_t kTerminal = 1;   // the episode ended by a fall: no bootstrap
inline constexpr uint8_t kTruncated = 2;  // the episode was cut after this step: bootstrap

struct Rollout {
  uint32_t version = 0;  // the policy version it was collected with
  uint32_t task_id = 0;
  uint64_t seed = 0;
  Matrix<float> observations;        // (T x O) raw observation before each step
  Matrix<float> actions;             // (T x A) the sampled action
  std::vector<float> log_probs;      // (T) log pi(a | s) under the version's policy
  std::vector<float> rewards;        // (T) r_G of each step
  Matrix<float> features;            // (T x 2F) AMP features [phi(s), phi(s')] of each step
  std::vector<uint8_t> flags;        // (T) kTerminal / kTruncated
  Matrix<float> final_observations;  // (truncated steps x O) raw observation after each
                                     // truncated step, in step order
  // Summaries of the episodes that ended inside the rollout (the last one, cut by the step
  // budget, counts as well: every step belongs to exactly one episode).
  int episodes = 0;
  int falls = 0;
  double goal_return_sum = 0;  // sum over episodes of the sum of r_G
  double seconds = 0;          // to collect it

  Index steps() const { return observations.rows(); }
  // Shapes against each other and against (O, A, F), flags, every value finite, the last
  // step ends an episode, one final observation per truncated step; the message says what.
  Status validate(Index observation_size, Index action_size, Index feature_size) const;
};

struct RolloutConfig {
  int steps = 1024;             // environment steps per rollout (T)
  int max_episode_steps = 300;  // an episode is cut after this many (10 s at 30 fps)
  bool deterministic = false;   // the mean action instead of a sample (evaluation)
};

// Collects `config.steps` steps in `env` with `policy`: episodes start at a frame drawn
// uniformly over every frame of `references` that has a next one (longer clips are
// chosen more often), the action drawn from pi(. | normalized observation) with the
// rollout's own random stream `seed`. The same (policy, references, seed) gives the same
// rollout, bit for bit, on any thread.
Result<Rollout> collect_rollout(physics::TrackingEnv& env, const ActingPolicy& policy,
                                const PreparedReferences& references, const RolloutConfig& config,
                                uint64_t seed);

}  // namespace dancerl::policy
