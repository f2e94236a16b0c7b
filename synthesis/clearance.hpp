#pragma once
// Clearance between body parts. A clean corpus clip should not put a forearm or a hand
// inside the trunk, the head, a thigh or the other arm: blended moves sometimes would, so
// every grounded pose goes through separate_arms(), which pushes an intruding hand out
// (arm IK) until the parts clear. The volumes are capsules (and a sphere for the head)
// with the radii of the physics humanoid (core/physics/humanoid_spec.cpp: fractions of
// height from adult girths), so that what is clean here is clean there.

#include <string>
#include <vector>

#include "core/motion/skeleton.hpp"
#include "synthesis/pose.hpp"

namespace dancerl::corpus {

struct Capsule {
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();  // segment ends (equal for a sphere)
  double radius = 0;
};

// The volumes of one pose, in the world.
struct BodyVolumes {
  std::vector<Capsule> trunk;  // pelvis, spine1, spine2, spine3 (lying along their x)
  Capsule head;
  std::array<Capsule, 2> thigh, shank;  // left, right
  std::array<Capsule, 2> upper_arm, forearm, hand;
};
BodyVolumes body_volumes(const PoseFk& fk, const motion::Skeleton& skeleton);

// How deep two capsules overlap (m; <= 0: apart by -depth), and the closest points.
double overlap(const Capsule& p, const Capsule& q, Vec3* on_p = nullptr, Vec3* on_q = nullptr);

// The deepest overlap of a forearm or hand with the trunk, head, thighs or the other arm,
// and of the two legs with each other (m; <= 0 when clear), with what it was.
struct Intrusion {
  double depth = 0;
  std::string what;  // "left hand / spine3", "legs"
};
Intrusion deepest_intrusion(const PoseFk& fk, const motion::Skeleton& skeleton);

// Pushes forearms and hands out of the other parts by `margin` (m), moving each hand with
// arm IK (the wrist keeps its rotation). A few iterations; returns the depth left.
double separate_arms(Pose& pose, const Vec3& root, const motion::Skeleton& skeleton,
                     double margin = 0.01);

}  // namespace dancerl::corpus
