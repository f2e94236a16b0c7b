#pragma once
// AMP's discriminator features of one state of the humanoid (Peng et al. 2021, AMP: "root
// height; root linear and angular velocity in the heading frame; each joint's local rotation
// and local angular velocity; the hands' and feet's positions in the root's heading frame"),
// from two sources that must agree: the simulation (mjData of a TrackingEnv rollout) and a
// kinematic motion (a corpus clip), so that the discriminator sees the same quantities for
// both. The heading frame is the world turned about z by the pelvis's yaw (heading_quat).
//
// Layout (kAmpFeatureSize = 232 doubles), all in the heading frame unless said otherwise:
//   [0]         root height (pelvis z above the floor), m
//   [1, 7)      the pelvis's rotation with the heading removed, 6-d (rotation.hpp)
//   [7, 10)     the pelvis's linear velocity, m/s
//   [10, 13)    the pelvis's angular velocity, rad/s
//   [13, 151)   joints 1..23: local rotation (relative to the parent), 6-d, 23 x 6
//   [151, 220)  joints 1..23: local angular velocity (relative to the parent, in the joint's
//               own frame), rad/s, 23 x 3
//   [220, 232)  key bodies (kAmpKeyBodies: wrists, ankles, the origins of AMP's hand and foot
//               bodies) relative to the pelvis, m, 4 x 3
// Velocities: the simulation's are instantaneous (qvel); a motion's are central differences
// at its frame rate (forward / backward at its first / last frame), so the two agree to the
// finite-difference error (tests/physics/amp_features_test.cpp).

#include <mujoco/mujoco.h>

#include <array>
#include <span>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "core/physics/humanoid.hpp"

namespace dancerl::physics {

inline constexpr int kAmpFeatureSize = 232;
inline constexpr std::array<int, 4> kAmpKeyBodies = {motion::kLeftWrist, motion::kRightWrist,
                                                     motion::kLeftAnkle, motion::kRightAnkle};

// The pelvis's heading: the rotation about z by the yaw of its x axis (the body's left in the
// rest pose) projected onto the floor; the identity in the rest pose.
Quat heading_quat(const Quat& pelvis);

// Features of the simulation's current state (kinematics and velocities current, i.e. after
// mj_step1 or mj_forward) into `out` (kAmpFeatureSize).
void amp_features(const Humanoid& humanoid, const mjData* d, std::span<double> out);

// Features of every frame of a motion: (frames x kAmpFeatureSize). Needs >= 2 frames.
Result<motion::RowMatrixXd> amp_features(const motion::Motion& motion,
                                         const motion::Skeleton& skeleton);

}  // namespace dancerl::physics
