#pragma once
// One body pose as local joint rotations (quaternions), its forward kinematics, mirroring
// and blending, and the anatomical helpers the moves are written with.
//
// Axes (the skeleton's rest frame, also the dancer's own frame before its heading):
// x = the body's left, y = backwards (the body faces -y), z = up. Signs, checked against
// forward_kinematics (tests/storage/pose_test.cpp):
//   +x at a hip      swings the leg backwards (extension); -x flexes it forwards
//   +x at a knee     flexes it (the shank goes back); +x at an ankle points the toes
//   +x at the spine  bends the trunk forwards;  +y bends it to the left; +z turns it left
//   left elbow -z / right elbow +z flex the elbow (forearm forwards from the rest T-pose)

#include <array>
#include <span>

#include "core/motion/motion.hpp"
#include "core/motion/rotation.hpp"
#include "core/motion/skeleton.hpp"

namespace dancerl::corpus {

using motion::Mat3;
using motion::Quat;
using motion::Vec3;
using Vec2 = Eigen::Vector2d;

enum Side : int { kLeft = 0, kRight = 1 };
inline double side_sign(Side side) {
  return side == kLeft ? 1.0 : -1.0;
}

struct Pose {
  std::array<Quat, motion::kNumJoints> local;  // joint 0: the pelvis's orientation
  Pose() { local.fill(Quat::Identity()); }
};

struct PoseFk {
  std::array<Quat, motion::kNumJoints> global;
  std::array<Vec3, motion::kNumJoints> position;  // world, m
};

PoseFk pose_fk(const Pose& pose, const Vec3& root, const motion::Skeleton& skeleton);

inline Quat rot_x(double a) {
  return Quat(Eigen::AngleAxisd(a, Vec3::UnitX()));
}
inline Quat rot_y(double a) {
  return Quat(Eigen::AngleAxisd(a, Vec3::UnitY()));
}
inline Quat rot_z(double a) {
  return Quat(Eigen::AngleAxisd(a, Vec3::UnitZ()));
}

// The pose of the other side: joints swap with their mirror, rotations reflect in the
// sagittal plane (axis-angle (x, y, z) -> (x, -y, -z)).
Pose mirror(const Pose& pose);
// Per-joint slerp, t in [0, 1].
Pose blend(const Pose& a, const Pose& b, double t);

// Sets a leg's hip, knee and ankle. Angles in rad: flex > 0 moves the thigh forwards,
// abduct > 0 outwards, toe_out > 0 turns the whole leg outwards (at the hip), knee > 0
// flexes, ankle > 0 points the toes, foot_out > 0 turns the foot outwards about the shank.
struct LegAngles {
  double flex = 0, abduct = 0, toe_out = 0, knee = 0, ankle = 0, foot_out = 0;
};
void set_leg(Pose& pose, Side side, const LegAngles& leg);

// Arm by direction: `direction` of the upper arm in side coordinates (lateral = away from
// the midline, forward, up), the elbow's flexion (>= 0, rad), and a hint for where the
// flexed forearm should point (side coordinates; the upper arm twists about itself to get
// closest to it). The elbow bends only its anatomical way.
void set_arm(Pose& pose, Side side, const Vec3& direction, double elbow, const Vec3& hint,
             double wrist_flex = 0);
// Side coordinates (lateral, forward, up) to the body frame.
inline Vec3 from_side(Side side, const Vec3& v) {
  return Vec3(side_sign(side) * v.x(), -v.y(), v.z());
}

// Trunk: forward bend, bend to the left and turn to the left (rad), spread over Spine1..3.
void set_trunk(Pose& pose, double forward, double left_bend, double left_turn);
// Head: nod forwards, tilt and turn to the left, over Neck and Head.
void set_head(Pose& pose, double nod, double left_tilt, double left_turn);

// Poses and roots (one per frame) to the project's Motion (axis-angle).
motion::Motion to_motion(std::span<const Pose> poses, std::span<const Vec3> roots, double fps);

// Smooth ramps and beat accents used by the moves.
double smoothstep(double x);                               // 0 below 0, 1 above 1, C1 in between
double ramp(double x, double from, double to);             // smoothstep over [from, to]
double window(double x, double a, double b, double fade);  // 1 inside [a, b], fading out
double accent(double beat_phase, double sharpness = 2.0);  // 1 on the beat, 0 half-way

}  // namespace dancerl::corpus
