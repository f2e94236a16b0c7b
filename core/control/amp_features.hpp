#pragma once
// AMP's discriminator observation of one frame (Peng et al. 2021, §6 and its DeepMimic /
// IsaacGymEnvs code): everything in the root's heading frame (the world rotated by the
// root's yaw about the vertical z axis), so the features do not change when the whole body
// turns about z or moves horizontally:
//   root height                                                  1
//   root rotation, 6-d tangent-normal (R e_x, R e_z)             6
//   root linear and angular velocity                             3 + 3
//   each joint's local rotation, 6-d tangent-normal              6 per joint
//   joint velocities (local angular velocities or hinge rates)   as given
//   end-effector positions relative to the root (hands, feet)    3 per end effector
// A discriminator input is a transition: [phi(s), phi(s')] (transition_features).

#include <Eigen/Geometry>
#include <span>
#include <vector>

#include "core/nn/tensor.hpp"

namespace dancerl::control {

struct AmpFrame {
  Eigen::Vector3d root_position = Eigen::Vector3d::Zero();  // world, z up
  Eigen::Quaterniond root_rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d root_linear_velocity = Eigen::Vector3d::Zero();   // world
  Eigen::Vector3d root_angular_velocity = Eigen::Vector3d::Zero();  // world
  std::vector<Eigen::Quaterniond> joint_rotations;  // each relative to its parent body
  std::vector<double> joint_velocities;             // local: unchanged by the heading
  std::vector<Eigen::Vector3d> end_effectors;       // world positions
};

// 1 + 6 + 3 + 3 + 6 joints + velocities + 3 end effectors.
inline nn::Index amp_feature_count(nn::Index joints, nn::Index velocities,
                                   nn::Index end_effectors) {
  return 13 + 6 * joints + velocities + 3 * end_effectors;
}

// The rotation by -heading about z, heading = atan2 of the root's x axis in the xy plane.
Eigen::Quaterniond inverse_heading(const Eigen::Quaterniond& root_rotation);

// (R e_x, R e_z): the first and last columns of the rotation matrix.
void tangent_normal(const Eigen::Quaterniond& q, std::span<double, 6> out);

std::vector<double> amp_features(const AmpFrame& frame);

// [phi(s), phi(s')] of every consecutive pair of frames: (frames-1 x 2 F), in T.
template <class T>
nn::Matrix<T> transition_features(std::span<const AmpFrame> frames);

}  // namespace dancerl::control
