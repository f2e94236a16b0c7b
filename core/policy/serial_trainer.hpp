#pragma once
// The policy's training in one process: the actors' step (collect_rollout) and the learner's
// (train_iteration) run by turns on a pool of threads, one TrackingEnv each, exactly as the
// actor-learner job does them over DDS: the same rollout seeds, the same state, the same
// state file, so a run can be continued by either. Used by `dancerl policy train` and by
// tests of the whole loop.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "core/common/error.hpp"
#include "core/control/training_state.hpp"
#include "core/physics/tracking_env.hpp"
#include "core/policy/rollout.hpp"
#include "core/policy/trainer.hpp"

namespace dancerl::policy {

struct SerialTrainerOptions {
  int iterations = 0;  // train until the state's iteration reaches this
  int rollouts_per_iteration = 8;
  RolloutConfig rollout;
  TrainerConfig trainer;
  int threads = 2;
};

// A new run's state for the environment of `env_config` on the references' skeleton
// (initial_state with the environment's sizes and observation layout).
Result<control::TrainingState> new_training_state(const NetworkConfig& networks,
                                                  const physics::TrackingEnvConfig& env_config,
                                                  const ReferenceSet& references,
                                                  const Matrix<float>& real, uint64_t seed);

// A saved state against the environment of `env_config`: an error naming `source` when its
// observation layout is another.
Status check_state_environment(const control::TrainingState& state,
                               const physics::TrackingEnvConfig& env_config, double height_m,
                               const std::string& source);

// `base` with the dynamics a command asked for (`requested_hz`, `requested_force_bw`; 0: not
// asked), as a new run's layout records them (physics::as_recorded).
physics::TrackingEnvConfig with_requested_dynamics(physics::TrackingEnvConfig base,
                                                   double requested_hz, double requested_force_bw);

// The dynamics of a resumed run: the state's physics rate and residual bounds (a run keeps its
// dynamics), set in `env_config`. `requested_hz` > 0 (a --physics-hz given) must be the same
// rate and `requested_force_bw` > 0 (a --residual-force-max given) the same force bound:
// other dynamics are a new run that starts from the run's policy file (--init).
Status take_state_dynamics(const control::TrainingState& state, double requested_hz,
                           double requested_force_bw, physics::TrackingEnvConfig& env_config,
                           const std::string& source);

// The seed of task `task` of iteration `iteration` of a run whose training stream starts at
// `run_seed` (the state's rng.seed): a pure function, so the learner can publish it and any
// actor reproduce the rollout.
uint64_t rollout_seed(uint64_t run_seed, int64_t iteration, uint32_t task);

// Collects the rollouts of the state's current version on `threads` threads.
// `references` prepared for `humanoid` (prepare_references).
Result<std::vector<Rollout>> collect_rollouts(
    const control::TrainingState& state, const std::shared_ptr<const physics::Humanoid>& humanoid,
    const physics::TrackingEnvConfig& env_config, const PreparedReferences& references,
    const RolloutConfig& config, int rollouts, int threads);

using IterationObserver = std::function<Status(const IterationStats&, control::TrainingState&)>;

// Iterates until options.iterations or `stop`; after every iteration `observe` (logging,
// checkpoints; it may set the state's `extra` bytes; an error from it ends the training).
Status train_serial(const SerialTrainerOptions& options, control::TrainingState& state,
                    const physics::TrackingEnvConfig& env_config, const ReferenceSet& references,
                    const Matrix<float>& real, const std::atomic<bool>& stop,
                    const IterationObserver& observe);

}  // namespace dancerl::policy
