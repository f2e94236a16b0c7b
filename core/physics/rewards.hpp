#pragma once
// The rewards of the paper, pure functions of motions (docs/method.md: the learner, the evaluator
// and the tests compute the same thing).
//
// Imitation reward (eq. 5): r_imit = mean over frames t of r(t),
//   r(t) = sum_s w_s exp(-alpha_s e_s(t)),  w = (0.6, 0.1, 0.2, 0.1), alpha = (60, 0.2, 100, 40)
// for s = (local joint rotations, joint velocities, world joint positions, global joint
// rotations) of the generated motion x against the imitated one x^ (the paper's eq. 5), with the
// per-frame errors, each a mean over the 24 joints j of a squared norm:
//   e_rot(t)  = mean_j angle(R_j(t)^T R^_j(t))^2          local rotations (rad^2); joint 0 is
//                                                          the pelvis's global orientation
//   e_vel(t)  = mean_j |omega_j(t) - omega^_j(t)|^2        omega_j(t) = log(R_j(t)^T R_j(t+1))
//                                                          x fps: the local rotation's angular
//                                                          velocity, body frame (rad/s)^2; the
//                                                          last frame reuses the one before
//   e_pos(t)  = mean_j |p_j(t) - p^_j(t)|^2                FK joint positions, world (m^2)
//   e_glob(t) = mean_j angle(G_j(t)^T G^_j(t))^2           global rotations (rad^2)
// Squared norms, as in the trackers whose constants the paper's are (DeepMimic, PHC: e.g.
// exp(-100 mean |dp|^2)): with plain norms alpha = 60 would zero the rotation term at 3
// degrees of error. RewardConfig::squared_errors = false uses plain norms instead.
// The maximum is sum w = 1 (a perfect imitation).
//
// Policy reward (eq. 1): per frame r(t) + w_r exp(-alpha_r f(t)^2), w_r = 0.1, alpha_r = 30,
// f(t) = |F_r(t)| / body weight, the residual force on the pelvis in body weights (so the
// term means the same for any body: f = 0.05 gives 0.93, f = 0.2 gives 0.30); frames from
// the imitation's first failed frame on score 0. The result is the mean over frames.
//
// Anti-freezing reward (eq. 6): mean of squared velocity plus mean of squared acceleration
// of the pose and translation parameters: per frame 75 channels, the 24 rotations as the
// rotation vector of R_j(t)^T R_j(t+1) (the change of the axis-angle parameters, free of
// their 2 pi wrap) and the root's translation; velocity = the per-frame change, acceleration
// = the change of that, means over frames and channels. Units per frame by default (as the
// paper's parameters are differenced frame to frame), or per second.

#include <array>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "core/motion/rotation.hpp"
#include "core/physics/imitator.hpp"

namespace dancerl::physics {

enum ImitationTerm : int { kLocalRotation = 0, kJointVelocity, kWorldPosition, kGlobalRotation };
inline constexpr int kNumImitationTerms = 4;

struct RewardConfig {
  std::array<double, kNumImitationTerms> weights = {0.6, 0.1, 0.2, 0.1};  // eq. 5, w
  std::array<double, kNumImitationTerms> scales = {60, 0.2, 100, 40};     // eq. 5, alpha
  bool squared_errors = true;             // e_s as means of squared norms (see above)
  double residual_weight = 0.1;           // eq. 1, w_r
  double residual_scale = 30;             // eq. 1, alpha_r, on the force in body weights
  bool anti_freezing_per_second = false;  // velocities in /s and accelerations in /s^2
};

struct ImitationReward {
  double total = 0;                                 // mean_t r(t), in [0, sum w]
  std::array<double, kNumImitationTerms> terms{};   // mean_t w_s exp(-alpha_s e_s(t)); sum = total
  std::array<double, kNumImitationTerms> errors{};  // mean_t e_s(t)
  std::vector<double> per_frame;                    // (frames) r(t)
  std::vector<std::array<double, kNumImitationTerms>>
      per_frame_terms;  // (frames) w_s exp(-alpha_s e_s(t))
};

struct PolicyReward {
  double total = 0;      // mean_t of the per-frame policy reward
  double imitation = 0;  // its eq. 5 part, failed frames at 0
  double residual = 0;   // its residual-force part, failed frames at 0
  std::vector<double> per_frame;
};

struct AntiFreezingReward {
  double total = 0;  // velocity + acceleration
  double velocity = 0;
  double acceleration = 0;
};

// One frame of a motion as eq. 5 sees it (joint j at index j).
struct RewardFrame {
  std::array<motion::Quat, motion::kNumJoints> local;     // local rotations; 0: the pelvis's global
  std::array<motion::Quat, motion::kNumJoints> global;    // global rotations
  std::array<motion::Vec3, motion::kNumJoints> position;  // world joint positions, m
  // The rotation vector of local(t)^T local(t + 1), body frame, rad per frame: the local
  // rotation's change over the frame's interval (eq. 5's omega_j(t) / fps).
  std::array<motion::Vec3, motion::kNumJoints> velocity;
};

struct FrameImitationReward {
  double total = 0;                                 // r(t) = sum of the terms
  std::array<double, kNumImitationTerms> terms{};   // w_s exp(-alpha_s e_s(t))
  std::array<double, kNumImitationTerms> errors{};  // e_s(t)
};

// Eq. 5 for one frame, r(t) of x (the reference) against y (the imitation), at `fps`.
FrameImitationReward imitation_frame_reward(const RewardFrame& x, const RewardFrame& y, double fps,
                                            const RewardConfig& config = {});

// Eq. 1's residual-force term w_r exp(-alpha_r f^2) for a force of `force_bw` body weights.
double residual_force_reward(double force_bw, const RewardConfig& config = {});

// Eq. 5. `reference` is the generated motion x, `imitated` what the humanoid did (same frame
// count and rate); both on `skeleton`.
Result<ImitationReward> imitation_reward(const motion::Motion& reference,
                                         const motion::Motion& imitated,
                                         const motion::Skeleton& skeleton,
                                         const RewardConfig& config = {});

// Eq. 1 for a whole imitation.
Result<PolicyReward> policy_reward(const motion::Motion& reference, const Imitation& imitation,
                                   const motion::Skeleton& skeleton,
                                   const RewardConfig& config = {});

// Eq. 6.
Result<AntiFreezingReward> anti_freezing_reward(const motion::Motion& motion,
                                                const RewardConfig& config = {});

}  // namespace dancerl::physics
