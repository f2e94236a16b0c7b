#include "synthesis/pose.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dancerl::corpus {

using motion::kNumJoints;
using motion::kParents;

PoseFk pose_fk(const Pose& pose, const Vec3& root, const motion::Skeleton& skeleton) {
  PoseFk fk;
  fk.global[0] = pose.local[0];
  fk.position[0] = root;
  for (int j = 1; j < kNumJoints; ++j) {
    const int p = kParents[static_cast<size_t>(j)];
    const Vec3 offset = skeleton.offsets.row(j).transpose();
    fk.position[static_cast<size_t>(j)] =
        fk.position[static_cast<size_t>(p)] + fk.global[static_cast<size_t>(p)] * offset;
    fk.global[static_cast<size_t>(j)] =
        (fk.global[static_cast<size_t>(p)] * pose.local[static_cast<size_t>(j)]).normalized();
  }
  return fk;
}

Pose mirror(const Pose& pose) {
  Pose m;
  for (int j = 0; j < kNumJoints; ++j) {
    const Quat& q = pose.local[static_cast<size_t>(motion::kMirror[static_cast<size_t>(j)])];
    m.local[static_cast<size_t>(j)] = Quat(q.w(), q.x(), -q.y(), -q.z());
  }
  return m;
}

Pose blend(const Pose& a, const Pose& b, double t) {
  if (t <= 0) return a;
  if (t >= 1) return b;
  Pose out;
  for (size_t j = 0; j < out.local.size(); ++j)
    out.local[j] = motion::slerp(a.local[j], b.local[j], t);
  return out;
}

void set_leg(Pose& pose, Side side, const LegAngles& leg) {
  const double s = side_sign(side);
  const int hip = side == kLeft ? motion::kLeftHip : motion::kRightHip;
  const int knee = side == kLeft ? motion::kLeftKnee : motion::kRightKnee;
  const int ankle = side == kLeft ? motion::kLeftAnkle : motion::kRightAnkle;
  pose.local[static_cast<size_t>(hip)] =
      rot_x(-leg.flex) * rot_y(-s * leg.abduct) * rot_z(s * leg.toe_out);
  pose.local[static_cast<size_t>(knee)] = rot_x(leg.knee);
  pose.local[static_cast<size_t>(ankle)] = rot_z(s * leg.foot_out) * rot_x(leg.ankle);
}

void set_arm(Pose& pose, Side side, const Vec3& direction, double elbow, const Vec3& hint,
             double wrist_flex) {
  const double s = side_sign(side);
  const Vec3 rest = Vec3(s, 0, 0);
  const Vec3 d = from_side(side, direction).normalized();
  const Quat swing = Quat::FromTwoVectors(rest, d);
  // With no twist, the flexed forearm of either arm points forwards in the rest pose (-y);
  // twist about the upper arm so that it points as close to the hint as it can.
  const Vec3 flex_dir = swing * Vec3(0, -1, 0);
  Vec3 h = from_side(side, hint);
  h -= h.dot(d) * d;
  double twist = 0;
  if (h.norm() > 1e-6) {
    h.normalize();
    twist = std::atan2(d.dot(flex_dir.cross(h)), flex_dir.dot(h));
  }
  const int shoulder = side == kLeft ? motion::kLeftShoulder : motion::kRightShoulder;
  const int elbow_j = side == kLeft ? motion::kLeftElbow : motion::kRightElbow;
  const int wrist = side == kLeft ? motion::kLeftWrist : motion::kRightWrist;
  pose.local[static_cast<size_t>(shoulder)] = Quat(Eigen::AngleAxisd(twist, d)) * swing;
  pose.local[static_cast<size_t>(elbow_j)] = rot_z(-s * std::max(0.0, elbow));
  pose.local[static_cast<size_t>(wrist)] = rot_z(-s * wrist_flex);
}

void set_trunk(Pose& pose, double forward, double left_bend, double left_turn) {
  constexpr std::array<double, 3> share = {0.4, 0.3, 0.3};
  constexpr std::array<int, 3> joints = {motion::kSpine1, motion::kSpine2, motion::kSpine3};
  for (size_t i = 0; i < 3; ++i) {
    pose.local[static_cast<size_t>(joints[i])] =
        rot_z(share[i] * left_turn) * rot_y(share[i] * left_bend) * rot_x(share[i] * forward);
  }
}

void set_head(Pose& pose, double nod, double left_tilt, double left_turn) {
  pose.local[motion::kNeck] = rot_z(0.4 * left_turn) * rot_y(0.5 * left_tilt) * rot_x(0.5 * nod);
  pose.local[motion::kHead] = rot_z(0.6 * left_turn) * rot_y(0.5 * left_tilt) * rot_x(0.5 * nod);
}

motion::Motion to_motion(std::span<const Pose> poses, std::span<const Vec3> roots, double fps) {
  motion::Motion m;
  m.fps = fps;
  const int n = static_cast<int>(poses.size());
  m.root_position.resize(n, 3);
  m.local_rotation.resize(n, 3 * kNumJoints);
  for (int f = 0; f < n; ++f) {
    const auto i = static_cast<size_t>(f);
    m.root_position.row(f) = roots[i].transpose();
    for (int j = 0; j < kNumJoints; ++j)
      m.set_rotation(f, j, motion::quat_to_axis_angle(poses[i].local[static_cast<size_t>(j)]));
  }
  return m;
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

double ramp(double x, double from, double to) {
  return smoothstep((x - from) / (to - from));
}

double window(double x, double a, double b, double fade) {
  return ramp(x, a - fade, a) * (1.0 - ramp(x, b, b + fade));
}

double accent(double beat_phase, double sharpness) {
  const double c = 0.5 * (1.0 + std::cos(2.0 * std::numbers::pi * beat_phase));
  return std::pow(c, sharpness);
}

}  // namespace dancerl::corpus
