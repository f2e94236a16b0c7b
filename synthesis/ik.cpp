#include "synthesis/ik.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace dancerl::corpus {
namespace {

Vec3 offset(const motion::Skeleton& skeleton, int joint) {
  return skeleton.offsets.row(joint).transpose();
}

// Hinge angle in [0, max_angle] about unit `axis` that puts the end of o_near + R(angle)
// o_far at distance d from the chain's base, closest to `current`. With
// R v = v cos a + (axis x v) sin a + axis (axis . v)(1 - cos a):
//   |o_near + R o_far|^2 = C + A cos a + B sin a, solved as C + hypot(A, B) cos(a - phi).
double hinge_angle(const Vec3& o_near, const Vec3& o_far, const Vec3& axis, double d,
                   double current, double max_angle) {
  const double ka = o_near.dot(axis), va = o_far.dot(axis);
  const double c = o_near.squaredNorm() + o_far.squaredNorm() + 2.0 * ka * va;
  const double a = 2.0 * (o_near.dot(o_far) - ka * va);
  const double b = 2.0 * o_near.dot(axis.cross(o_far));
  const double r = std::hypot(a, b);
  if (r < 1e-12) return current;
  const double phi = std::atan2(b, a);
  const double delta = std::acos(std::clamp((d * d - c) / r, -1.0, 1.0));
  double best = current, best_cost = 1e300;
  for (const double candidate : {phi + delta, phi - delta}) {
    double x = std::remainder(candidate, 2.0 * std::numbers::pi);
    if (x < 0 && x > -1e-9) x = 0;
    const double clamped = std::clamp(x, 0.0, max_angle);
    const double cost = std::abs(clamped - x) * 10.0 + std::abs(clamped - current);
    if (cost < best_cost) {
      best_cost = cost;
      best = clamped;
    }
  }
  return best;
}

// Reach range of a two-bone chain.
double max_reach(const Vec3& o_near, const Vec3& o_far) {
  return o_near.norm() + o_far.norm();
}
double min_reach(const Vec3& o_near, const Vec3& o_far) {
  return std::abs(o_near.norm() - o_far.norm());
}

// Aims the base joint (local rotation `base_local` under parent global `parent`) so that
// its chain vector `chain_local` points from `base` to `target`.
void aim(Quat& base_local, const Quat& parent, const Vec3& chain_local, const Vec3& base,
         const Vec3& target) {
  const Quat base_global = parent * base_local;
  const Vec3 u = base_global * chain_local;
  const Vec3 t = target - base;
  if (u.norm() < 1e-9 || t.norm() < 1e-9) return;
  const Quat delta = Quat::FromTwoVectors(u, t);
  base_local = (parent.conjugate() * delta * base_global).normalized();
}

}  // namespace

LegJoints leg_joints(Side side) {
  if (side == kLeft)
    return {motion::kLeftHip, motion::kLeftKnee, motion::kLeftAnkle, motion::kLeftFoot};
  return {motion::kRightHip, motion::kRightKnee, motion::kRightAnkle, motion::kRightFoot};
}

double solve_leg(Pose& pose, Side side, const Vec3& root, const motion::Skeleton& skeleton,
                 const Vec3& target) {
  const LegJoints j = leg_joints(side);
  const PoseFk fk = pose_fk(pose, root, skeleton);
  const Vec3 hip = fk.position[static_cast<size_t>(j.hip)];
  const Vec3 o_knee = offset(skeleton, j.knee), o_ankle = offset(skeleton, j.ankle);
  const double d_wanted = (target - hip).norm();
  const double d =
      std::clamp(d_wanted, min_reach(o_knee, o_ankle) + 1e-3, max_reach(o_knee, o_ankle) - 1e-4);
  Quat& knee = pose.local[static_cast<size_t>(j.knee)];
  const double current = 2.0 * std::atan2(knee.x(), knee.w());
  const double angle = hinge_angle(o_knee, o_ankle, Vec3::UnitX(), d, current, 2.6);
  knee = rot_x(angle);
  const Vec3 chain = o_knee + knee * o_ankle;
  Quat& hip_local = pose.local[static_cast<size_t>(j.hip)];
  // The way the knee points (the thigh's forward axis, -y) before the change.
  const Vec3 knee_forward = fk.global[0] * hip_local * Vec3(0, -1, 0);
  aim(hip_local, fk.global[0], chain, hip, target);
  // The smallest rotation that aims the leg can swing the knee sideways; turn the leg about
  // the hip-to-ankle line so the knee points where it did.
  const Vec3 axis = (target - hip).normalized();
  const Vec3 now = fk.global[0] * hip_local * Vec3(0, -1, 0);
  const Vec3 want_p = knee_forward - knee_forward.dot(axis) * axis;
  const Vec3 now_p = now - now.dot(axis) * axis;
  if (want_p.norm() > 1e-6 && now_p.norm() > 1e-6) {
    const double turn = std::atan2(axis.dot(now_p.cross(want_p)), now_p.dot(want_p));
    hip_local =
        (fk.global[0].conjugate() * Quat(Eigen::AngleAxisd(turn, axis)) * fk.global[0] * hip_local)
            .normalized();
  }
  return std::max(0.0, d_wanted - d);
}

void twist_leg(Pose& pose, Side side, const Vec3& root, const motion::Skeleton& skeleton,
               double angle) {
  if (std::abs(angle) < 1e-12) return;
  const LegJoints j = leg_joints(side);
  const PoseFk fk = pose_fk(pose, root, skeleton);
  // About the ankle-to-hip line (pointing up for a standing leg): a positive angle turns the
  // leg to the left, like a positive yaw.
  const Vec3 axis =
      (fk.position[static_cast<size_t>(j.hip)] - fk.position[static_cast<size_t>(j.ankle)])
          .normalized();
  const Quat& parent = fk.global[0];
  Quat& hip = pose.local[static_cast<size_t>(j.hip)];
  hip = (parent.conjugate() * Quat(Eigen::AngleAxisd(angle, axis)) * parent * hip).normalized();
}

void set_foot_global(Pose& pose, Side side, const Vec3& root, const motion::Skeleton& skeleton,
                     const Quat& foot_global) {
  const LegJoints j = leg_joints(side);
  const PoseFk fk = pose_fk(pose, root, skeleton);
  pose.local[static_cast<size_t>(j.ankle)] =
      (fk.global[static_cast<size_t>(j.knee)].conjugate() * foot_global).normalized();
  pose.local[static_cast<size_t>(j.foot)] = Quat::Identity();
}

double solve_arm(Pose& pose, Side side, const Vec3& root, const motion::Skeleton& skeleton,
                 const Vec3& target, bool keep_wrist) {
  const int shoulder = side == kLeft ? motion::kLeftShoulder : motion::kRightShoulder;
  const int collar = side == kLeft ? motion::kLeftCollar : motion::kRightCollar;
  const int elbow = side == kLeft ? motion::kLeftElbow : motion::kRightElbow;
  const int wrist = side == kLeft ? motion::kLeftWrist : motion::kRightWrist;
  const int hand = side == kLeft ? motion::kLeftHand : motion::kRightHand;
  if (!keep_wrist) pose.local[static_cast<size_t>(wrist)] = Quat::Identity();
  const PoseFk fk = pose_fk(pose, root, skeleton);
  const Vec3 base = fk.position[static_cast<size_t>(shoulder)];
  const Vec3 o_upper = offset(skeleton, elbow);
  const Vec3 o_fore =
      offset(skeleton, wrist) + pose.local[static_cast<size_t>(wrist)] * offset(skeleton, hand);
  const Vec3 axis(0, 0, -side_sign(side));  // the elbow flexes about -z (left) / +z (right)
  const double d_wanted = (target - base).norm();
  const double d =
      std::clamp(d_wanted, min_reach(o_upper, o_fore) + 1e-3, max_reach(o_upper, o_fore) - 1e-4);
  Quat& elbow_q = pose.local[static_cast<size_t>(elbow)];
  const double current = 2.0 * std::atan2(elbow_q.vec().dot(axis), elbow_q.w());
  const double angle = hinge_angle(o_upper, o_fore, axis, d, current, 2.7);
  elbow_q = Quat(Eigen::AngleAxisd(angle, axis));
  const Vec3 chain = o_upper + elbow_q * o_fore;
  aim(pose.local[static_cast<size_t>(shoulder)], fk.global[static_cast<size_t>(collar)], chain,
      base, target);
  return std::max(0.0, d_wanted - d);
}

double forward_yaw(const Quat& rotation) {
  const Vec3 f = rotation * Vec3(0, -1, 0);
  return std::atan2(f.x(), -f.y());
}

SoleGeometry sole_geometry(const motion::Skeleton& skeleton) {
  // The rest pose has its soles at z = 0; the heel lies 22% of the foot length behind the
  // ankle and the ball (foot joint) 51% in front (skeleton.cpp), so the toe tip is the
  // remaining 27% in front of the ball.
  const double ankle_z = skeleton.ankle_height_m;
  const Vec3 foot_offset = offset(skeleton, motion::kLeftFoot);  // from the ankle
  const double foot_joint_z = ankle_z + foot_offset.z();
  const double length = skeleton.foot_length_m;
  SoleGeometry s;
  s.heel_in_ankle = Vec3(0, 0.22 * length, -ankle_z);
  s.ball_in_foot = Vec3(0, 0, -foot_joint_z);
  s.toe_in_foot = Vec3(0, -std::max(0.0, 0.78 * length + foot_offset.y()), -foot_joint_z);
  return s;
}

double lowest_sole_z(const SoleGeometry& sole, const Vec3& ankle, const Mat3& ankle_rotation,
                     const Vec3& foot, const Mat3& foot_rotation) {
  const double heel = (ankle + ankle_rotation * sole.heel_in_ankle).z();
  const double ball = (foot + foot_rotation * sole.ball_in_foot).z();
  const double toe = (foot + foot_rotation * sole.toe_in_foot).z();
  return std::min({heel, ball, toe});
}

double lowest_sole_z(const SoleGeometry& sole, const PoseFk& fk, Side side) {
  const LegJoints j = leg_joints(side);
  return lowest_sole_z(sole, fk.position[static_cast<size_t>(j.ankle)],
                       fk.global[static_cast<size_t>(j.ankle)].toRotationMatrix(),
                       fk.position[static_cast<size_t>(j.foot)],
                       fk.global[static_cast<size_t>(j.foot)].toRotationMatrix());
}

double wrap_angle(double a) {
  return std::remainder(a, 2.0 * std::numbers::pi);
}

}  // namespace dancerl::corpus
