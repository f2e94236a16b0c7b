#pragma once
// `dancerl policy-learner`: owns a run of the imitation policy's training (PPO with AMP's
// motion prior) over DDS, the second job of the actor-learner machinery. It publishes the
// reference clips (dancerl/motions: the corpus's clean training clips) and version N of the
// policy with the rollout tasks of iteration N (dancerl/policy_weights); collects one rollout
// per task of version N (every other is dropped and counted: another run, another learner,
// another version, a duplicate, a bad shape, NaN, a bad checksum); takes the PPO + AMP step
// (core/policy/trainer.hpp) strictly on-policy; publishes the iteration's curves on
// dancerl/iterations (the evaluator archives them) and version N + 1; checkpoints its whole
// training state every `checkpoint_every` iterations and when stopped, so `--resume`
// continues bit for bit.
//
// Work: task k of version N has the seed rollout_seed(state seed, N, k) (serial_trainer.hpp),
// so an actor's rollout is the one the serial trainer would collect, and the two runners
// produce the same run.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>

#include "core/common/error.hpp"
#include "core/policy/trainer.hpp"
#include "idl/bus/security.hpp"

namespace dancerl::learner {

struct PolicyLearnerOptions {
  std::string run;  // run id
  std::string corpus_dir = "corpus";
  std::string state;  // default runs/<run>/policy.state (and policy.model beside it)
  bool resume = false;
  int iterations = 0;  // stop when the state's iteration reaches this (0: until stopped)
  int rollouts_per_iteration = 8;
  int steps = 1024;         // environment steps per rollout
  int episode_steps = 300;  // an episode is cut after this many
  int checkpoint_every = 5;
  double style_weight = 0.5;  // AMP's w_S (w_G = 1 - w_S)
  double learning_rate = 5e-5;
  bool amp = true;      // false: no discriminator, r = r_G
  bool root_pd = true;  // the environment's root PD prior (TrackingEnvConfig::root_pd)
  // Physics rate of a new run (0: the environment's 120 Hz); --resume keeps the state's.
  double physics_hz = 0;
  // Residual force bound of a new run, F_max / body weight (0: the environment's 0.2); --resume
  // keeps the state's.
  double residual_force_max_bw = 0;
  bool tiny = false;  // tiny networks (tests): hidden layers of 32, 16 for the discriminator
  int domain = 0;
  uint64_t seed = 1;
  // Hold the first version this process publishes, and the last, until an evaluator of the
  // run says (status topic) it has taken them, at most this long (0: never wait). Version 0
  // is on the weights topic only while it is collected, and the last only while the learner
  // lives: an evaluator still matching (DDS-Security's handshakes, a loaded machine) would
  // miss their held-out evaluations.
  double wait_for_evaluator_s = 0;
  bus::SecurityOptions security;  // --secure DIR: DDS-Security (identity "learner")
};

struct PolicyIterationSummary {
  policy::IterationStats stats;
  int64_t dropped = 0;  // rollouts dropped while collecting this version
};

struct PolicyLearnerReport {
  int64_t iteration = 0;  // the state's at exit
  int iterations = 0;     // made by this process
  int64_t accepted = 0;
  int64_t dropped = 0;
  bool interrupted = false;
};

using PolicyIterationCallback = std::function<void(const PolicyIterationSummary&)>;

Result<PolicyLearnerReport> run_policy_learner(const PolicyLearnerOptions& options,
                                               const std::atomic<bool>& stop,
                                               const PolicyIterationCallback& on_iteration = {});

}  // namespace dancerl::learner
