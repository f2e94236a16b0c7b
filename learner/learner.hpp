#pragma once
// `dancerl learner`: owns the run. Publishes the catalog (every corpus track) and weights
// v0 with the tasks of iteration 0; collects one trajectory per task of the current version
// (drops every other, counting why); normalizes rewards per track and term; takes the
// policy-gradient step (rl_update.hpp); publishes v+1 with new tasks and an iteration
// message; checkpoints its state every `checkpoint_every` iterations and when stopped.
//
// Work: the tasks of version v are `tracks_per_iter` training tracks (a seeded shuffle,
// round-robin over the whole split) x `samples_per_track` windows and seeds. Actors take
// tasks nobody finished (dancerl/progress lists the accepted ones); the first valid
// trajectory of a task counts, later ones are "duplicate". An actor that dies mid-task
// leaves it open for the others, and a new actor simply starts taking tasks.

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/common/error.hpp"
#include "idl/bus/security.hpp"

namespace dancerl::learner {

// The largest model whose actors send score gradients (8 Mi floats, 32 MiB a trajectory more;
// `small` has 1.8 M parameters, `edge` 47 M).
inline constexpr int64_t kMaxScoreGradientParameters = int64_t{8} << 20;

struct LearnerOptions {
  std::string base;        // base model checkpoint (dancerl pretrain)
  std::string run;         // run id
  std::string corpus_dir = "corpus";
  std::string state;       // learner state file (default runs/<run>/learner.state)
  bool resume = false;
  int samples_per_iter = 16;
  int samples_per_track = 4;
  double learning_rate = 1e-5;
  double alpha = 1.0;      // weight of A_imit
  double beta = 1.0;       // weight of A_anti
  // Weight of a third advantage beyond the paper's eq. 4: A_contact, normalized per track
  // like the other two from minus the sample's self_contact_force metric (the force with
  // which the simulated body kept its own parts apart: eq. 5 does not see a limb pushed
  // through the body, this does). 0, the default, is the paper's method.
  double contact_weight = 0.0;
  // Weight of a further advantage beyond the paper: A_magnitude, normalized per track like the
  // others from the sample's magnitude metric (the mean absolute change of the motion). It
  // adds a second anti-freezing term beside A_anti (which --anti-freezing makes of eq. 6 by
  // default), for experiments that mix the two. 0, the default, is the paper's method.
  double magnitude_weight = 0.0;
  // Weight of the FGD advantage of the method's published version (gamma of its eq. 4:
  // alpha A_imit + beta A_anti + gamma A_FGD): A_FGD normalized per track like the other two
  // from minus the sample's fgd metric (the lowest joint's mean distance to the floor, cm).
  // 0, the default, leaves the paper's eq. 4 as it is.
  double fgd_weight = 0.0;
  // Weight of the dance prior's advantage (beyond the paper): A_style normalized per track
  // like the others from the sample's AMP style reward r_S (core/control/dance_prior.hpp),
  // the mean over its transitions of max(0, 1 - 0.25 (D - 1)^2) with D a discriminator of
  // the corpus's clean clips against the model's samples that the learner trains as the
  // samples arrive. 0, the default, has no prior; within [0, kMaxStyleWeight].
  double style_weight = 0.0;
  // A dance prior file (runs/RUN/style.prior of an earlier run) the discriminator of a new
  // run starts from instead of a fresh one ("": fresh; a resumed run keeps its own).
  std::string style_prior;
  // What A_anti is normalized from: "r_anti", the actor's eq. 6 (the paper's, the default),
  // or, for experiments, a per-sample metric every trajectory carries: "r_anti_velocity"
  // (eq. 6 without its acceleration part) or "magnitude" (the magnitude-of-motion metric,
  // a mean absolute change instead of a mean square).
  std::string anti_freezing = "r_anti";
  // What A_imit is normalized from: "r_imit", the actor's eq. 5 (the paper's, the default),
  // or, for a control experiment, "penetration": minus the penetration_rate metric, a reward
  // that sees the penetration directly (can the loop lower it when the reward carries it?),
  // or "self_contact": minus the self_contact_force metric, the force with which the
  // simulated body kept its own parts apart (a physics signal, not the evaluation metric).
  std::string imitation = "r_imit";
  // Diagnostic null run: permute the advantages among the samples of each track before the
  // step (seeded by the learner's seed and the version), so the update keeps its size and
  // statistics but no longer depends on what the samples scored: the drift it causes is what
  // noise alone does.
  bool shuffle_advantages = false;
  // Beyond the paper: normalize the ranks of the rewards within each track's buffer instead of
  // the rewards (AdvantageConfig::ranks), so each advantage depends only on the order of the
  // track's rewards and no single outlier carries the step.
  bool rank_advantages = false;
  // Beyond the paper: the gradient sums d log p over a chain's denoising steps but the last
  // `skip_final_steps` (DDPO's implementations subsample timesteps the same way). Step k's
  // term is A c_x0 z / sigma_k through the denoiser: what a step carries about the reward
  // does not grow as sigma shrinks, its noise does, and with the cosine schedule's 50 DDIM
  // steps c_x0 / sigma is 154 at the last step, 19 at the one before and below 1 for the
  // first 37, so the last step alone holds ~97 % of the noise variance of the sum.
  // 0, the default, is the paper's method (every step).
  int skip_final_steps = 0;
  // The actors back-propagate each chain's score gradient while they sample it (the forward
  // passes are theirs already) and the learner weights it by the advantage (Weights::
  // score_steps); true: the learner replays every chain instead, recomputing its forward
  // passes, and checks each step's log-probability against the actor's. The same gradient
  // but for the order of its float sums.
  bool replay_gradients = false;  // (models above kMaxScoreGradientParameters are always replayed)
  // Every this many versions (0: never) the learner replays one sample that carries a score
  // gradient as well and compares the two (GradientChecks, rl_update.hpp); on a mismatch it
  // replays that iteration's every chain and says so.
  int verify_gradients_every = 5;
  double max_grad_norm = 1.0;
  int ddim_steps = 50;
  double eta = 1.0;
  double guidance = 2.0;
  int iterations = 0;      // stop after publishing this many new versions (0: until stopped)
  // Instead of `iterations`: stop once this version is published, counting the versions a
  // resumed state holds already (0: `iterations` decides). A job that is restarted (a Slurm
  // requeue) passes the same figure every time.
  int until_version = 0;
  int checkpoint_every = 5;
  // Hold the first version this process publishes (version 0, or the saved one on --resume)
  // after its update, before the next version's weights replace it on the keep-last-1 weights
  // topic, until an evaluator of the run reports on the status topic that it has taken it;
  // at most this many seconds (0: do not wait). `launch local` sets it, so its evaluator
  // evaluates version 0 even when its start-up outlasts an iteration.
  double wait_for_evaluator_s = 0;
  int threads = 2;
  int domain = 0;
  uint64_t seed = 1;
  std::string preset;      // optional: the base must be this preset
  bus::SecurityOptions security;  // --secure DIR: DDS-Security (identity "learner")
  bool operator==(const LearnerOptions&) const = default;  // a flag round trip (cli/) compares
};

inline constexpr double kMaxStyleWeight = 10.0;

struct IterationSummary {
  uint32_t version = 0;    // the version whose samples were used
  int samples = 0;
  double mean_r_imit = 0, mean_r_anti = 0;
  double objective = 0, grad_norm = 0;
  bool skipped = false;
  double wait_s = 0, gradient_s = 0, publish_s = 0;
  int64_t dropped = 0;
};

using IterationCallback = std::function<void(const IterationSummary&)>;

struct LearnerReport {
  uint32_t version = 0;  // last published
  int iterations = 0;
  bool interrupted = false;
};

// The anti-freezing reward of one trajectory under LearnerOptions::anti_freezing, from its
// eq. 6 value and its per-sample metrics; nullopt when the trajectory lacks that metric or
// `source` is none of the three.
std::optional<double> anti_freezing_reward(const std::string& source, double r_anti,
                                           const std::vector<std::pair<std::string, double>>& metrics);
inline const std::vector<std::string>& anti_freezing_sources() {
  static const std::vector<std::string> sources = {"r_anti", "r_anti_velocity", "magnitude"};
  return sources;
}

// The imitation reward of one trajectory under LearnerOptions::imitation, from its eq. 5
// value and its per-sample metrics; nullopt when the trajectory lacks the metric `source`
// needs (penetration_rate, self_contact_force) or `source` is none of imitation_sources().
std::optional<double> imitation_reward(const std::string& source, double r_imit,
                                       const std::vector<std::pair<std::string, double>>& metrics);
inline const std::vector<std::string>& imitation_sources() {
  static const std::vector<std::string> sources = {"r_imit", "penetration", "self_contact"};
  return sources;
}

// LearnerOptions::shuffle_advantages: `advantages` permuted among the samples of each track
// (same track_ids order), by a generator seeded with `seed`.
std::vector<double> shuffled_within_tracks(const std::vector<std::string>& track_ids,
                                           const std::vector<double>& advantages, uint64_t seed);

Result<LearnerReport> run_learner(const LearnerOptions& options, const std::atomic<bool>& stop,
                                  const IterationCallback& on_iteration = {});

}  // namespace dancerl::learner
