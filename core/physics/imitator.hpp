#pragma once
// Imitation: replay a reference motion on the simulated humanoid and return what physics let
// the body do. Behind the Imitator interface (docs/architecture.md), so that the tracking
// controller (TrackingImitator, tracking_imitator.hpp) and a learned policy
// (policy::PolicyImitator) are interchangeable; the rewards only see the Imitation it returns.
// This header names no MuJoCo type: code that scores through an Imitator needs no MuJoCo
// header.

#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"

namespace dancerl::physics {

enum class Failure {
  kNone,
  // The body fell, toppled or collapsed: the height of its highest joint above its lowest
  // is more than 0.1 m below the reference's at the failed frame.
  kFell,
  // The body kept the reference's pose but not its place: the reference floats, flies or
  // slides away faster than contact forces can carry the body (docs/physics.md: the 0.25 m test
  // fires for these too, with the body upright).
  kLeftBehind,
  // The simulation went unstable (NaN or huge accelerations); the body holds its last pose.
  // Reported even when the body had failed otherwise before (first_failed_frame stays).
  kUnstable,
};

const char* failure_name(Failure failure);

struct Imitation {
  motion::Motion imitated;              // same fps and frame count as the reference
  motion::RowMatrixXd residual_wrench;  // (frames x 6) force (N), torque (N m), world frame,
                                        // on the pelvis: mean over the physics steps from
                                        // frame k to k + 1 (the last row: at the last frame)
  std::vector<double> body_distance_m;  // (frames) mean over joints of |p_sim - p_ref|
  // (frames) summed normal force of the contacts between two body parts (not the floor),
  // mean over the physics steps from frame k to k + 1, x body weight: what the simulation
  // does to keep a limb out of the body (0 where no parts touch).
  std::vector<double> self_contact_force_bw;
  bool failed = false;
  int first_failed_frame = -1;  // failed from this frame on (-1: never)
  Failure failure = Failure::kNone;
  double body_weight_n = 0;  // the humanoid's, to normalize the residual force
  double height_m = 0;
  long physics_steps = 0;
  int resets = 0;  // ImitatorConfig::reset_on_failure

  // Largest residual force over the clip as a fraction of body weight.
  double max_residual_force_bw() const;
  double mean_residual_force_bw() const;
  double mean_self_contact_force_bw() const;
};

// Checks that a motion can be imitated or scored: at least one frame, 3 and 72 columns, the
// same frame count in both, a frame rate in (0, 1000], every number finite.
Status check_motion(const motion::Motion& motion, const char* what = "motion");

class Imitator {
 public:
  virtual ~Imitator() = default;
  // Safe to call from several threads at once. Bad input is an error; a simulation that
  // goes unstable is a failed Imitation (Failure::kUnstable), never an error or a NaN.
  virtual Result<Imitation> imitate(const motion::Motion& reference) const = 0;
};

}  // namespace dancerl::physics
