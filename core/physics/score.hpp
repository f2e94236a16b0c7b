#pragma once
// Scoring one motion: imitation in MuJoCo, the rewards of eq. 5, 6 and 1, and the per-motion
// metrics of the paper, in one call. This is what an actor runs on every sampled dance and
// what `dancerl score` prints.
//
// Scorer: one per thread. It owns its mjData (an opaque ImitationWorkspace) and the prepared body
// model of the penetration metric; the Humanoid (mjModel) is const and may be shared by
// every Scorer of a process (pass it to the second constructor).
//
// Metrics (Score::metrics, names stable; the learner, the evaluator and the CLI read them):
//   penetration_rate        faces inside a non-adjacent part per frame, of the reference
//                           (core/metrics/penetration.hpp)
//   pfc                     EDGE's physical foot contact of the reference (foot_contact.hpp)
//   fgd                     foot-ground deviation of the reference, cm: mean over frames of
//                           |lowest joint's height - the floor's| (foot_ground.hpp)
//   bas                     Bailando's beat alignment, only when beats were given and one
//                           falls inside the clip (beat_alignment.hpp)
//   magnitude               magnitude of motion of the reference (magnitude.hpp)
//   mean_residual_force     mean |F_residual| over frames, x body weight
//   max_residual_force      its maximum
//   self_contact_force      mean over frames of the summed normal force between two body
//                           parts in the simulation (not the floor), x body weight: how hard
//                           the humanoid's own body pushes back where the reference's parts
//                           would pass through each other
//   mean_body_distance      mean over frames of the mean joint distance sim-reference (m)
//   max_body_distance       its maximum (m)
//   r_imit_local_rotation, r_imit_joint_velocity, r_imit_world_position,
//   r_imit_global_rotation  the four weighted terms of eq. 5 (they sum to r_imit)
//   r_policy_residual       the residual-force part of eq. 1
//   r_anti_velocity, r_anti_acceleration   the two halves of eq. 6
//   imitated_penetration_rate, imitated_pfc   the same metrics of the imitated motion (the
//                           projection baseline of the paper), when ScoreConfig asks
// Every value is finite. Div_k/Div_g and FID_k/FID_g are metrics of sets, not of one motion:
// Score carries the 72 kinetic and 32 geometric features of the reference for them
// (core/metrics/distribution.hpp).

#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/common/error.hpp"
#include "core/metrics/beat_alignment.hpp"
#include "core/metrics/body_model.hpp"
#include "core/metrics/magnitude.hpp"
#include "core/metrics/penetration.hpp"
#include "core/motion/motion.hpp"
#include "core/physics/humanoid_spec.hpp"
#include "core/physics/rewards.hpp"
#include "core/physics/tracking_imitator.hpp"

namespace dancerl::physics {

class Humanoid;  // humanoid.hpp (MuJoCo's model): score.hpp names no MuJoCo type

// Which volumes the penetration metric counts faces of.
enum class PenetrationVolumes {
  kMetrics,  // metrics::default_body_model: thinner, tuned to give 0 in a T-pose and A-pose
  kPhysics,  // the humanoid's collision geoms (part_geoms): what MuJoCo would collide
};

struct ScoreConfig {
  double height_m = 1.70;   // the skeleton the motions are played on
  HumanoidConfig humanoid;  // used when the Scorer builds its own Humanoid
  ImitatorConfig imitator;  // residual bounds, fall distance, ...
  RewardConfig rewards;     // eq. 5 / 1 / 6 weights and scales
  // Metric options.
  PenetrationVolumes penetration_volumes = PenetrationVolumes::kMetrics;
  metrics::MeshResolution penetration_mesh;
  metrics::BeatAlignmentOptions beat_alignment;
  metrics::MagnitudeOptions magnitude;
  bool features = true;           // kinetic and geometric features (for Div / FID)
  bool imitated_metrics = false;  // penetration and PFC of the imitated motion too
};

struct Score {
  double r_imit = 0, r_anti = 0, r_policy = 0;  // eq. 5, eq. 6, eq. 1
  // Imitation fall flag: failed from first_failed_frame on; failure is failure_name()
  // ("none", "fell", "left_behind", "unstable").
  bool failed = false;
  int first_failed_frame = -1;
  std::string failure = "none";
  std::vector<std::pair<std::string, double>> metrics;  // stable names, see the header
  motion::Motion imitated;                              // what the humanoid did
  std::vector<double> kinetic_features;                 // (72) or empty
  std::vector<double> geometric_features;               // (32) or empty
  std::vector<std::uint32_t> penetrating_parts;  // (frames) bit j: part j penetrates (reference)
  long physics_steps = 0;
  double imitate_seconds = 0, metrics_seconds = 0;  // wall time of each half

  // The metric of that name, or nullptr.
  const double* metric(std::string_view name) const;
};

class Scorer {
 public:
  // Builds its own Humanoid from config.height_m and config.humanoid (~70 ms).
  explicit Scorer(const ScoreConfig& config = {});
  // Shares `humanoid` (its skeleton replaces config.height_m).
  Scorer(std::shared_ptr<const Humanoid> humanoid, const ScoreConfig& config);

  // A motion of at least 3 frames on the SMPL-24 skeleton; beat times in seconds (optional).
  // Bad input is an error naming the problem; a simulation that goes unstable is a failed
  // imitation with finite rewards.
  Result<Score> score(const motion::Motion& reference, std::span<const double> beat_times_s = {});

  // Imitates with `imitator` from now on (a learned policy, core/policy) instead of the
  // tracking controller; the humanoid still gives the body for the metrics. Null restores
  // the tracker.
  void set_imitator(std::shared_ptr<const Imitator> imitator) { external_ = std::move(imitator); }
  bool external_imitator() const { return external_ != nullptr; }

  // False when the Humanoid could not be built (score() then returns that error).
  bool ok() const { return humanoid_ != nullptr; }
  const Humanoid& humanoid() const { return *humanoid_; }
  std::shared_ptr<const Humanoid> shared_humanoid() const { return humanoid_; }
  const ScoreConfig& config() const { return config_; }

 private:
  void prepare();

  ScoreConfig config_;
  std::shared_ptr<const Humanoid> humanoid_;
  Error build_error_;
  std::unique_ptr<TrackingImitator> imitator_;
  std::shared_ptr<const Imitator> external_;
  ImitationWorkspace workspace_;
  metrics::BodyModel body_;
};

// The humanoid's collision geoms as a penetration body model (same joints, same volumes,
// the humanoid's exclusions).
metrics::BodyModel body_model_from_geoms(const std::vector<PartGeom>& geoms);

}  // namespace dancerl::physics
