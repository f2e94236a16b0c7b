#pragma once
// A reinforcement-learning environment in which a learned policy tracks a reference motion on
// the simulated humanoid (the paper's imitation policy, PHC-style): one control step per
// reference frame (30 Hz for the corpus's 30 fps), physics at TrackingEnvConfig::physics_hz
// with substeps, reference-state initialization at any frame, early termination at PHC's
// fall test, self-collision as in scoring.
//
// Observation (observation_size() = 499 + 429 x future_frames doubles; 1357 for the default
// 2), in the pelvis's heading frame H (the world turned about z by the pelvis's yaw,
// heading_quat in amp_features.hpp), positions relative to the pelvis:
//   self, 499:
//     [0]          pelvis height above the floor, m
//     [1, 70)      hinge angles, joints 1..23 x 3 hinges (qpos), rad
//     [70, 139)    hinge velocities (qvel), rad/s
//     [139, 211)   24 body origins (= joints) relative to the pelvis, H^T (p_b - p_pelvis), m
//     [211, 355)   24 body rotations H^T R_b, 6-d (rotation.hpp)
//     [355, 427)   24 body origins' linear velocities H^T v_b, m/s
//     [427, 499)   24 bodies' angular velocities H^T w_b, rad/s
//   then per future frame i = 1..future_frames (reference frame min(k + i, last)), 429:
//     [0, 72)      body position differences H^T (p_ref - p_sim), m
//     [72, 216)    body rotation differences H^T (R_ref R_sim^T) H, 6-d
//     [216, 288)   linear velocity differences H^T (v_ref - v_sim), m/s
//     [288, 360)   angular velocity differences H^T (w_ref - w_sim), rad/s
//     [360, 429)   hinge differences: the reference's hinge angles (fitted to the limits, as
//                  the PD's targets) minus the body's, wrapped to (-pi, pi], rad
//   The reference's velocities are central differences at its frame rate.
//
// Action (action_size() = 75):
//   [0, 69)   per hinge, an offset from the reference's hinge angle (PHC): the PD target is
//             clamp(goal_ref(t) + hinge_action_scale_rad x a) to the hinge's limits, with
//             goal_ref(t) the reference's rotation interpolated within the frame (slerp) and
//             fitted to the limits, the same per-hinge PD as TrackingImitator (kp, kd as
//             MuJoCo's implicit joint damping plus kd x the reference's rate, gravity
//             compensation of subtrees off the floor, net torque clipped to the motor limit).
//   [69, 72)  residual force on the pelvis, heading frame: F = F_max tanh(|a|) a / |a|
//   [72, 75)  residual torque on the pelvis, heading frame: T = T_max tanh(|a|) a / |a|
//             (radial tanh: the norm is bounded by F_max / T_max, smoothly; F_max = 0.2 x
//             body weight and T_max = 0.2 x weight x height, ImitatorConfig's bounds, which
//             leave flight untrackable). Held over the control step.
//   With action 0 the env is the tracker's hinge-space PD without its residual support.
//   Non-finite or wrongly sized actions are errors.
//
// Reward r_G of a step to frame k + 1: eq. 5 for frame k + 1 (rewards.hpp, the paper's w and
// alpha, joint velocities over the interval [k, k + 1] of both motions) plus eq. 1's residual
// term w_r exp(-alpha_r (|F| / weight)^2).
//
// Thread safety: one TrackingEnv per thread; the Humanoid is shared and const, each env owns
// its mjData.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "core/physics/amp_features.hpp"
#include "core/physics/humanoid.hpp"
#include "core/physics/imitator.hpp"
#include "core/physics/rewards.hpp"
#include "core/physics/tracking_control.hpp"
#include "core/physics/tracking_env_config.hpp"

namespace dancerl::physics {

// The humanoid for the environment: config.humanoid with timestep 1 / physics_hz.
Result<std::shared_ptr<const Humanoid>> make_env_humanoid(const motion::Skeleton& skeleton,
                                                          const TrackingEnvConfig& config);

// A reference clip prepared for the environment (FK, rotations, interval velocities): immutable,
// so one per clip can serve every thread's env. ~2.7 KB and ~5 us per frame (130 MB for the
// default corpus's ~48,000 clean frames); a reset from it ~0.1 ms. Prepare the training clips
// once, then reset cheaply.
struct EnvReference {
  tracking::Reference clip;                    // rotations, interval velocities, root, FK positions
  std::vector<Quat> global;                    // (frames * 24) global rotations
  const motion::Skeleton* skeleton = nullptr;  // the humanoid's it was prepared for
  int frames() const { return clip.frames; }
  // Body j's velocities at frame f, world frame: central differences (forward / backward at
  // the first / last frame) of the FK position (m/s) and of the global rotation (rad/s).
  Vec3 linear_velocity(int f, int j) const;
  Vec3 angular_velocity(int f, int j) const;
};

// Checks the motion (check_motion, >= 2 frames) and prepares it for `humanoid`'s envs.
Result<std::shared_ptr<const EnvReference>> prepare_env_reference(const Humanoid& humanoid,
                                                                  const motion::Motion& motion);

struct StepResult {
  double reward = 0;                                // r_G = imitation + residual
  double imitation = 0;                             // eq. 5, frame k + 1
  double residual = 0;                              // eq. 1's residual-force term
  std::array<double, kNumImitationTerms> terms{};   // eq. 5's w_s exp(-alpha_s e_s)
  std::array<double, kNumImitationTerms> errors{};  // eq. 5's e_s
  double body_distance_m = 0;        // mean over the 24 bodies of |p_sim - p_ref| at frame k + 1
  double residual_force_bw = 0;      // |F| / body weight
  bool terminal = false;             // the fall test (or an unstable simulation)
  bool truncated = false;            // frame k + 1 is the reference's last
  Failure failure = Failure::kNone;  // why terminal: kFell, kLeftBehind, kUnstable
  int frame = 0;                     // k + 1, the reference frame of the new state
  std::vector<double> amp;           // AMP features of the new state (kAmpFeatureSize)
};

class TrackingEnv {
 public:
  // Fails if the humanoid's timestep is not 1 / config.physics_hz or the config is invalid.
  static Result<TrackingEnv> create(std::shared_ptr<const Humanoid> humanoid,
                                    const TrackingEnvConfig& config = {});

  int observation_size() const { return observation_size_of(config_); }
  static constexpr int action_size() { return kEnvActionSize; }
  static constexpr int amp_feature_size() { return kAmpFeatureSize; }
  // "tracking-v1 bodies=24 hinges=69 future=2 obs=1357 action=75 amp=232 physics_hz=120
  // hinge_scale=1 force_bw=0.2 torque_bwh=0.2": what a policy file saves and checks.
  std::string observation_layout() const;

  // Reference-state initialization: the body in the reference's pose at start_frame with the
  // velocity of the interval [start_frame, start_frame + 1]. Needs start_frame + 1 < frames.
  Status reset(const motion::Motion& reference, int start_frame);  // prepares it first
  Status reset(std::shared_ptr<const EnvReference> reference, int start_frame);
  // One control step (one reference frame). Errors: no reset, the clip already ended, an
  // action of the wrong size or with NaN / inf. After `terminal` stepping may go on (the
  // simulation runs, as the tracker's does); after `truncated` it is an error.
  Result<StepResult> step(std::span<const double> action);

  const std::vector<double>& observation() const { return observation_; }
  const std::vector<double>& amp_features() const { return amp_; }  // of the current state
  int frame() const { return frame_; }  // reference frame of the current state
  int start_frame() const { return start_; }
  bool failed() const { return imitation_.failed; }

  // What the body did so far: frames [start_frame, frame] of the reference (a whole clip when
  // reset at 0 and stepped to truncation), the residual wrench per frame (world frame; the
  // last row repeats the one before), body distance, self-contact force, failure (frames
  // counted from start_frame).
  Imitation imitation() const;

  const Humanoid& humanoid() const { return *humanoid_; }
  const TrackingEnvConfig& config() const { return config_; }
  const mjData* data() const { return data_.get(); }

 private:
  TrackingEnv(std::shared_ptr<const Humanoid> humanoid, const TrackingEnvConfig& config);
  void compute_observation();
  // TrackingEnvConfig::root_pd: the root PD towards `target` plus the policy's (force,
  // torque), each clipped to its bound.
  std::pair<Vec3, Vec3> root_pd_wrench(const tracking::Target& target, const Vec3& force,
                                       const Vec3& torque) const;
  double record(int k);  // writes frame k of the imitation, returns the body distance
  RewardFrame sim_frame() const;

  std::shared_ptr<const Humanoid> humanoid_;
  TrackingEnvConfig config_;
  DataPtr data_;
  std::shared_ptr<const EnvReference> reference_;
  std::array<Quat, motion::kNumJoints> previous_local_{};  // the body's, at the previous frame
  int start_ = 0, frame_ = -1;
  Imitation imitation_;  // rows for every frame from start_ on, filled to frame_
  std::vector<double> observation_, amp_;
  std::vector<double> saved_qpos_, saved_qvel_;  // the state before a step, for instability
};

}  // namespace dancerl::physics
