#pragma once
// The tracker's feed-forward (ImitatorConfig::inverse_dynamics): inverse dynamics of the
// reference, per frame, with the contact forces the reference implies. Internal to the
// tracking controller (tracking_imitator.cpp); names MuJoCo's types.

#include <mujoco/mujoco.h>

#include "core/physics/humanoid.hpp"
#include "core/physics/tracking_control.hpp"
#include "core/physics/tracking_imitator.hpp"

namespace dancerl::physics {

// Inverse dynamics of the reference, per frame (ImitatorConfig::inverse_dynamics).
struct FeedForward {
  motion::RowMatrixXd joint;  // (frames x nv) generalized forces for the hinge dofs (root dofs 0)
  motion::RowMatrixXd root;   // (frames x 6) what the supports cannot carry: world force (N), world
                              // torque about the pelvis origin (N m)
};

// The feed-forward of every frame of `r` (ImitatorConfig::inverse_dynamics describes it),
// computed in `d` (a scratch mjData of the humanoid's model).
FeedForward inverse_dynamics(const Humanoid& h, const tracking::Reference& r,
                             const ImitatorConfig& config, mjData* d);

}  // namespace dancerl::physics
