#pragma once
// Analytic two-bone inverse kinematics for the legs (hip + knee) and arms (shoulder +
// elbow), and the foot helpers the grounding uses. Every function edits a Pose in place;
// `root` is the pelvis position the pose is placed at.

#include "core/motion/skeleton.hpp"
#include "synthesis/pose.hpp"

namespace dancerl::corpus {

struct LegJoints {
  int hip, knee, ankle, foot;
};
LegJoints leg_joints(Side side);

// Sets hip and knee so the ankle reaches `target` (world). The knee stays a hinge about its
// x axis, flexed in [0, pi]; the hip turns by the smallest rotation that aims the leg, so
// the knee keeps pointing where the pose had it. Returns the distance left to the target
// (> 0 only when it is out of reach).
double solve_leg(Pose& pose, Side side, const Vec3& root, const motion::Skeleton& skeleton,
                 const Vec3& target);

// Turns the hip about the ankle-to-hip line by `angle` (rad; > 0 turns a standing leg to
// the left, as a yaw would): the ankle stays put.
void twist_leg(Pose& pose, Side side, const Vec3& root, const motion::Skeleton& skeleton,
               double angle);

// Sets the ankle's local rotation so the foot's global rotation is `foot_global`, toes flat.
void set_foot_global(Pose& pose, Side side, const Vec3& root, const motion::Skeleton& skeleton,
                     const Quat& foot_global);

// Sets shoulder and elbow so the hand joint reaches `target` (world); the wrist is
// straightened unless `keep_wrist`.
double solve_arm(Pose& pose, Side side, const Vec3& root, const motion::Skeleton& skeleton,
                 const Vec3& target, bool keep_wrist = false);

// Yaw (rad, about +z) of the horizontal direction a rotation gives the body's forward
// axis (-y); 0 faces -y.
double forward_yaw(const Quat& rotation);

// The sole: three points on the floor in the rest pose (heel, ball, toe tip), in the
// ankle's and foot joint's frames.
struct SoleGeometry {
  Vec3 heel_in_ankle;  // below and behind the ankle
  Vec3 ball_in_foot;   // below the foot joint (ball of the foot)
  Vec3 toe_in_foot;    // below the toe tip
};
SoleGeometry sole_geometry(const motion::Skeleton& skeleton);

// Lowest z of the sole points (m) for an ankle and foot joint at these positions and
// global rotations.
double lowest_sole_z(const SoleGeometry& sole, const Vec3& ankle, const Mat3& ankle_rotation,
                     const Vec3& foot, const Mat3& foot_rotation);
double lowest_sole_z(const SoleGeometry& sole, const PoseFk& fk, Side side);

double wrap_angle(double a);  // to (-pi, pi]

}  // namespace dancerl::corpus
