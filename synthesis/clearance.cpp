#include "synthesis/clearance.hpp"

#include <algorithm>
#include <array>

#include "synthesis/ik.hpp"

namespace dancerl::corpus {
namespace {

Vec3 offset(const motion::Skeleton& s, int joint) {
  return s.offsets.row(joint).transpose();
}

// Closest points of segments [p1, q1] and [p2, q2] (Ericson, "Real-Time Collision
// Detection", 2005, sec. 5.1.9).
void closest_points(const Vec3& p1, const Vec3& q1, const Vec3& p2, const Vec3& q2, Vec3* c1,
                    Vec3* c2) {
  const Vec3 d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0, t = 0;
  if (a <= 1e-12 && e <= 1e-12) {
  } else if (a <= 1e-12) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-12) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-12 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  *c1 = p1 + s * d1;
  *c2 = p2 + t * d2;
}

int arm_joint(Side side, int left) {
  return side == kLeft ? left : motion::kMirror[static_cast<size_t>(left)];
}

}  // namespace

BodyVolumes body_volumes(const PoseFk& fk, const motion::Skeleton& skeleton) {
  const double h = skeleton.height_m;
  const auto at = [&](int j) { return fk.position[static_cast<size_t>(j)]; };
  const auto rot = [&](int j) { return fk.global[static_cast<size_t>(j)]; };
  // Trunk capsules along each joint's x: centre (joint frame), half width, radius (/ H).
  const auto trunk = [&](int j, const Vec3& centre, double half_width, double radius) {
    const Vec3 c = at(j) + rot(j) * centre;
    const Vec3 axis = rot(j) * Vec3(half_width * h, 0, 0);
    return Capsule{c - axis, c + axis, radius * h};
  };
  BodyVolumes v;
  v.trunk = {trunk(motion::kPelvis, Vec3(0, 0, 0.010 * h), 0.030, 0.055),
             trunk(motion::kSpine1, 0.5 * offset(skeleton, motion::kSpine2), 0.020, 0.050),
             trunk(motion::kSpine2, 0.5 * offset(skeleton, motion::kSpine3), 0.022, 0.050),
             trunk(motion::kSpine3, Vec3(0, 0, 0.045 * h), 0.030, 0.060)};
  const Vec3 head = at(motion::kHead) + rot(motion::kHead) * Vec3(0, -0.010 * h, 0.065 * h);
  v.head = {head, head, 0.060 * h};
  for (const Side s : {kLeft, kRight}) {
    const size_t i = static_cast<size_t>(s);
    const LegJoints leg = leg_joints(s);
    v.thigh[i] = {at(leg.hip), at(leg.knee), 0.040 * h};
    v.shank[i] = {at(leg.knee), at(leg.ankle), 0.030 * h};
    const int shoulder = arm_joint(s, motion::kLeftShoulder),
              elbow = arm_joint(s, motion::kLeftElbow);
    const int wrist = arm_joint(s, motion::kLeftWrist), hand = arm_joint(s, motion::kLeftHand);
    v.upper_arm[i] = {at(shoulder), at(elbow), 0.028 * h};
    v.forearm[i] = {at(elbow), at(wrist), 0.021 * h};
    // The hand to the fingertips (0.108 H from the wrist), as a slim capsule.
    const Vec3 tip = at(wrist) + (at(hand) - at(wrist)).normalized() * 0.108 * h;
    v.hand[i] = {at(wrist), tip, 0.016 * h};
  }
  return v;
}

double overlap(const Capsule& p, const Capsule& q, Vec3* on_p, Vec3* on_q) {
  Vec3 cp, cq;
  closest_points(p.a, p.b, q.a, q.b, &cp, &cq);
  if (on_p) *on_p = cp;
  if (on_q) *on_q = cq;
  return p.radius + q.radius - (cp - cq).norm();
}

Intrusion deepest_intrusion(const PoseFk& fk, const motion::Skeleton& skeleton) {
  const BodyVolumes v = body_volumes(fk, skeleton);
  Intrusion worst{-1e9, ""};
  const auto check = [&](const Capsule& p, const Capsule& q, const std::string& what) {
    const double d = overlap(p, q);
    if (d > worst.depth) worst = {d, what};
  };
  static const char* kSide[2] = {"left", "right"};
  static const char* kTrunk[4] = {"pelvis", "spine1", "spine2", "spine3"};
  for (size_t s = 0; s < 2; ++s) {
    for (const auto& [part, name] :
         {std::pair{&v.forearm[s], "forearm"}, std::pair{&v.hand[s], "hand"}}) {
      const std::string who = std::string(kSide[s]) + " " + name + " / ";
      for (size_t t = 0; t < 4; ++t) check(*part, v.trunk[t], who + kTrunk[t]);
      check(*part, v.head, who + "head");
      for (size_t l = 0; l < 2; ++l) check(*part, v.thigh[l], who + kSide[l] + " thigh");
      check(*part, v.forearm[1 - s], who + "other forearm");
      check(*part, v.hand[1 - s], who + "other hand");
    }
  }
  for (const Capsule* l : {&v.thigh[0], &v.shank[0]})
    for (const Capsule* r : {&v.thigh[1], &v.shank[1]}) check(*l, *r, "legs");
  return worst;
}

double separate_arms(Pose& pose, const Vec3& root, const motion::Skeleton& skeleton,
                     double margin) {
  double left = 0;
  for (int iteration = 0; iteration < 4; ++iteration) {
    left = 0;
    bool moved = false;
    for (const Side side : {kLeft, kRight}) {
      const size_t s = static_cast<size_t>(side);
      const PoseFk fk = pose_fk(pose, root, skeleton);
      const BodyVolumes v = body_volumes(fk, skeleton);
      std::vector<const Capsule*> obstacles = {&v.trunk[0], &v.trunk[1],       &v.trunk[2],
                                               &v.trunk[3], &v.head,           &v.thigh[0],
                                               &v.thigh[1], &v.forearm[1 - s], &v.hand[1 - s]};
      double depth = 0;
      Vec3 push = Vec3::Zero();
      double along = 1.0;  // where on the forearm-and-hand chain the contact is (0 elbow, 1 tip)
      const double fore_len = (v.forearm[s].b - v.forearm[s].a).norm();
      const double hand_len = (v.hand[s].b - v.hand[s].a).norm();
      for (const Capsule* part : {&v.forearm[s], &v.hand[s]}) {
        for (const Capsule* o : obstacles) {
          Vec3 cp, co;
          const double d = overlap(*part, *o, &cp, &co) + margin;
          if (d <= depth) continue;
          depth = d;
          Vec3 dir = cp - co;
          if (dir.norm() < 1e-9)
            dir = fk.global[0] * Vec3(side_sign(side), -0.5, 0);  // out and forwards
          push = dir.normalized() * d;
          const double from_elbow = part == &v.forearm[s] ? (cp - v.forearm[s].a).norm()
                                                          : fore_len + (cp - v.hand[s].a).norm();
          along = std::max(0.3, from_elbow / (fore_len + hand_len));
        }
      }
      left = std::max(left, depth - margin);
      if (depth <= 1e-4) continue;
      // Moving the hand by push / along moves the contact point by about push.
      const int hand = side == kLeft ? motion::kLeftHand : motion::kRightHand;
      solve_arm(pose, side, root, skeleton, fk.position[static_cast<size_t>(hand)] + push / along,
                /*keep_wrist=*/true);
      moved = true;
    }
    if (!moved) break;
  }
  return left;
}

}  // namespace dancerl::corpus
