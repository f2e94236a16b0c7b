#pragma once
// The tracking controller (TrackingImitator) behind the Imitator interface (imitator.hpp),
// every physics step:
// - joints: a PD towards the reference's local rotation, interpolated between frames (slerp).
//   The error is the rotation vector e of R_sim^-1 R_ref in the body frame, mapped onto the
//   three hinges by the hinge Jacobian J (hinges.hpp): tau = kp J^T e + kd qdot_ref, where
//   qdot_ref solves J qdot = omega_ref (damped least squares) and the -kd qdot half of the
//   PD is the joint's damping, integrated implicitly by MuJoCo (docs/physics.md; with
//   HumanoidConfig::damping_as_armature the controller applies it and the hinge's armature
//   carries h kd, experiments/imitation-physics/); clipped to the
//   motor's torque limit (the net torque, damping included: limit_net_torque). Working on
//   rotations rather than on three target Euler angles
//   avoids jumps of the targets near gimbal lock and at +-pi.
// - pelvis: a residual wrench (PD on the root: 5000 N/m, 500 N s/m; 1000 N m/rad,
//   100 N m s/rad), the force clipped at F_max and the torque at T_max. The bound
//   is what makes imitation a plausibility test: at 2 x body weight a body hovers along any
//   floating reference. Default F_max = 0.2 x body weight: docs/physics.md gives
//   plausible dances needing 0.03-0.06 x weight and floating or skating ones 0.2-0.3 x, and
//   tracking fine with bounds 0.1-0.3 x that were never reached.
// The simulation starts in the reference's first pose with its velocity. A frame fails when
// the mean distance of the 24 body origins (the joints) to the reference's exceeds 0.25 m
// (PHC's fall test), and the imitation counts as failed from the first such frame on.
//
// Thread safety: the Humanoid (mjModel) is const and shared; every call works in its own
// simulation state, either one from the imitator's pool or the caller's ImitationWorkspace
// (one per thread). The workspace is opaque: this header names no MuJoCo type.

#include <memory>
#include <mutex>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "core/physics/imitator.hpp"

namespace dancerl::physics {

class Humanoid;  // humanoid.hpp (MuJoCo's model)

// The defaults are the scoring configuration. Every switch that scoring never changes
// (inverse_dynamics on; limit_net_torque or hinge_space_pd off; stop_at_failure,
// reset_on_failure and the support_* constants of the inverse dynamics) is experiment-only:
// set by bench/physics_bench's DANCERL_* knobs for experiments/imitation-physics/ and by tests.
struct ImitatorConfig {
  double fall_distance_m = 0.25;  // PHC: mean body distance to the reference > 0.25 m
  // Residual wrench bounds: F_max = residual_force_max_bw x body weight (N); T_max =
  // residual_torque_max_bw_h x body weight x height (N m; 0.2 x 637 N x 1.70 m = 217 N m,
  // what holding a body (centre of mass 0.9 m up) leaning 22 degrees on nothing takes: a
  // stumble is caught, falling over is not, and the force bound leaves flight untrackable).
  // 0.1 (a 10 degree lean) made 111 of 333 clean corpus windows fall or fall behind, 0.2
  // 63, 0.3 44, with the same AUC of r_imit (experiments/imitation-physics/).
  double residual_force_max_bw = 0.2;
  double residual_torque_max_bw_h = 0.2;
  double root_kp_n_per_m = 5000;
  double root_kd_ns_per_m = 500;
  double root_kp_nm_per_rad = 1000;
  double root_kd_nms_per_rad = 100;
  // Add MuJoCo's bias force (gravity, Coriolis) to the joint torques of every joint whose
  // subtree does not touch the floor: removes the PD's steady sag (3 cm at the wrists in a
  // T-pose without it) so errors measure the reference, not the controller.
  // (Only without inverse_dynamics: the feed-forward below contains gravity.)
  bool gravity_compensation = true;
  // Feed-forward torques from inverse dynamics of the reference (mj_rne on its qpos, qvel and
  // qacc by finite differences, per frame, interpolated in time), with the contact forces the
  // reference implies: every corner of a foot, toe, palm, finger box and the bottom of every
  // other volume within support_height_m of the floor is a support point; the pelvis wrench
  // of the inverse dynamics is distributed over them (least squares, vertical forces >= 0,
  // horizontal ones clipped to support_friction x vertical), the joints get the torques that
  // carry those forces, and what the supports cannot carry (all of it for a floating body)
  // is added to the residual wrench *before* it is clipped to F_max / T_max. The PD then
  // only corrects (docs/physics.md: PD alone saturates and falls on the corpus's dances).
  bool inverse_dynamics = false;
  // Clip the net joint torque (PD including its damping half, plus feed-forward) to the
  // motor limit rather than the part without the damping (see control() in tracking_imitator.cpp).
  bool limit_net_torque = true;
  // The PD acts per hinge, towards the reference's hinge angles (fitted to the limits, see
  // fitting_angles in tracking_control.hpp, and clamped to them), as PHC's per-DoF PD targets do.
  // Off: along the rotation vector from the current to the reference orientation, which
  // pushes into a limit wherever the shortest rotation leaves the joint's box (on the
  // corpus, `physics_bench corpus --stride 150`: clean r_imit 0.730 against 0.759 per hinge).
  bool hinge_space_pd = true;
  double support_height_m = 0.03;
  double support_friction = 0.8;
  // Stop simulating at the first failed frame and hold that pose (faster for training);
  // by default the simulation runs to the end, so the imitated motion is all physics did.
  bool stop_at_failure = false;
  // At every failed frame (mean distance > fall_distance_m) put the body back onto the
  // reference and continue (PHC's reset on a fall, for scoring): a clip with one brief
  // impossible moment (the corpus has joints jumping 0.5-1 m in a frame) loses the frames
  // the body lagged, not the rest of the clip; a floating or skating stretch keeps failing
  // and resetting for as long as it lasts. The first failure still sets failed,
  // first_failed_frame and failure; Imitation::resets counts them.
  bool reset_on_failure = false;
};

// A thread's reusable simulation state: mj_makeData (6 MB, ~25 ms with its page faults) is
// too slow to pay per call. Opaque (its mjData are defined in tracking_imitator.cpp).
class ImitationWorkspace {
 public:
  ImitationWorkspace();
  ~ImitationWorkspace();
  ImitationWorkspace(ImitationWorkspace&&) noexcept;
  ImitationWorkspace& operator=(ImitationWorkspace&&) noexcept;

 private:
  friend class TrackingImitator;
  struct State;
  std::unique_ptr<State> state_;
};

class TrackingImitator final : public Imitator {
 public:
  explicit TrackingImitator(std::shared_ptr<const Humanoid> humanoid, ImitatorConfig config = {});

  // Takes a workspace from an internal pool (one is made per concurrent caller, then reused).
  Result<Imitation> imitate(const motion::Motion& reference) const override;
  // The same in the caller's workspace (created on first use for this humanoid).
  Result<Imitation> imitate(const motion::Motion& reference, ImitationWorkspace& workspace) const;

  const Humanoid& humanoid() const { return *humanoid_; }
  const ImitatorConfig& config() const { return config_; }

 private:
  std::shared_ptr<const Humanoid> humanoid_;
  ImitatorConfig config_;
  mutable std::mutex pool_mutex_;
  mutable std::vector<std::unique_ptr<ImitationWorkspace>> pool_;
};

}  // namespace dancerl::physics
