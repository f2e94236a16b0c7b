#pragma once
// The policy learner's pure step: one PPO iteration with AMP's adversarial motion prior on
// the rollouts of one version (rollout.hpp), and the state it starts from. No DDS, no files:
// the learner role and the serial trainer both call it.
//
// For the T steps of every rollout of version N (observations normalized by version N's
// normalizer, the one the actors acted with):
//   r_S = max(0, 1 - 0.25 (D(phi(s), phi(s')) - 1)^2)        AMP's style reward (eq. 7)
//   r   = w_G r_G + w_S r_S                                    AMP's 0.5 / 0.5 (eq. 4)
// with r_G the per-step imitation reward (eq. 5 of the paper plus eq. 1's residual term, the
// environment's); values V(s) and the bootstrap values of truncated episodes from the
// value function of version N; GAE per rollout (gamma 0.99, lambda 0.95); then PPO's
// minibatch epochs (control/ppo.hpp), `disc_steps` Adam steps of the discriminator on
// minibatches of the reference clips' transitions (real) against the rollouts' (fake), and
// finally both normalizers take the iteration's data. The result is version N + 1.

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "core/common/error.hpp"
#include "core/control/discriminator.hpp"
#include "core/control/gae.hpp"
#include "core/control/ppo.hpp"
#include "core/control/training_state.hpp"
#include "core/policy/rollout.hpp"

namespace dancerl::policy {

struct TrainerConfig {
  control::PpoConfig ppo{.epochs = 4,
                         .minibatch_size = 2048,
                         .policy_adam = {.learning_rate = 5e-5},
                         .value_adam = {.learning_rate = 3e-4}};
  control::GaeConfig gae;
  control::DiscriminatorConfig discriminator;  // AMP's: w_gp 10, Adam 1e-5
  double goal_weight = 0.5;                    // w_G
  double style_weight = 0.5;  // w_S; 0, or a state without a discriminator: r = r_G
  Index disc_minibatch = 512;
  int disc_steps = 8;  // discriminator Adam steps per iteration
  // OpenBLAS threads of the iteration's products (nn::ScopedBlasThreads): the actors wait
  // while it runs. A fixed count, so that the same rollouts give the same version on any
  // machine with the same OpenBLAS kernel (another kernel changes the last digits anyway).
  int update_threads = 2;
};

// The networks of a new training run.
struct NetworkConfig {
  std::vector<Index> policy_hidden = {512, 256};
  std::vector<Index> value_hidden = {256, 128};
  std::vector<Index> disc_hidden = {256, 128};  // empty: no discriminator (PPO on r_G alone)
  // PHC's fixed exploration: log sigma = -2.9 on every action, not learned.
  double log_std = -2.9;
  bool learn_log_std = false;
  // The policy's mean starts at exactly 0: with the environment's root PD that is the PD
  // tracker itself (same rewards to the digit), which PPO then improves; a small random
  // output layer (0.01) started 0.10 lower in held-out r_imit (0.616 against 0.717).
  double output_init_scale = 0.0;
};

// Networks and minibatches small enough for tests of the whole job (hidden layers of 32, the
// discriminator's of 16; minibatches of 256 and 64).
NetworkConfig tiny_networks();
void use_tiny_batches(TrainerConfig& config);

// A fresh state for an environment of these sizes: networks initialized from `seed`, Adam
// at zero, the observation normalizer empty, the discriminator's feature normalizer fitted
// to `real` (rows [phi(s), phi(s')] of the reference clips), iteration 0.
Result<control::TrainingState> initial_state(const NetworkConfig& networks, Index observation_size,
                                             Index action_size, Index feature_size,
                                             const std::string& observation_layout,
                                             const Matrix<float>& real, uint64_t seed);

struct IterationStats {
  int64_t iteration = 0;  // the version whose rollouts were used
  int rollouts = 0;
  int64_t steps = 0;
  int episodes = 0;
  int falls = 0;
  double mean_episode_length = 0;  // steps
  double mean_goal_return = 0;     // sum of r_G per episode
  double mean_goal_reward = 0;     // r_G per step
  double mean_style_reward = 0;    // r_S per step
  double mean_reward = 0;          // r per step
  // Per rollout, in the order given: r_S and r per step (r_S 0 without a discriminator), for
  // the archive's rows of the rollouts an iteration used.
  std::vector<double> rollout_style_reward, rollout_reward;
  control::PpoStats ppo;
  std::optional<control::DiscStats> disc;
  double collect_seconds = 0;  // summed over the rollouts
  double train_seconds = 0;
  double wall_seconds = 0;  // the whole iteration, collection included (the runner's)
};

// A new run's state that starts from a trained policy (its weights-only file): the policy's
// parameters and observation normalizer replace the fresh ones; the value function, the
// discriminator and the optimizers stay fresh. The model must be of the state's config and
// observation layout, or of a layout that differs in its dynamics alone (the physics rate, the
// residual bounds: physics::layouts_differ_in_dynamics_only); `source` names
// it in errors.
Status start_from_model(control::TrainingState& state, const control::PolicyModel& model,
                        const std::string& source);

// What a training state's opaque bytes (TrainingState::extra) carry across resumes: whose
// run it is and its totals for the curves. Written by both runners, so either continues it.
struct RunInfo {
  std::string run_id;
  std::string learner_id;  // the learner that made the run's weights, kept by --resume
  int64_t steps = 0;       // environment steps trained on
  double wall_s = 0;       // wall time of the iterations
};
std::vector<std::byte> run_info_to_bytes(const RunInfo& info);
RunInfo run_info_from_bytes(std::span<const std::byte> bytes);  // empty bytes: a new RunInfo

// The AMP transitions of every reference clip: rows [phi(frame t), phi(frame t + 1)],
// (sum over clips of (frames - 1)) x 2F.
Result<Matrix<float>> reference_transitions(const ReferenceSet& references);

// One iteration; `state` becomes version iteration + 1. Every rollout must be valid for the
// state's sizes (Rollout::validate).
Result<IterationStats> train_iteration(const TrainerConfig& config, control::TrainingState& state,
                                       std::span<const Rollout> rollouts,
                                       const Matrix<float>& real);

}  // namespace dancerl::policy
