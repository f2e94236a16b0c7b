#pragma once
// The body's collision volumes as the penetration metric sees them: capsules, boxes and
// spheres, each attached to one SMPL joint's body part and given in that joint's frame.
//
// Body part j is what a physics humanoid hangs on body j (one body per SMPL joint): the
// segment from joint j towards its child, so kLeftHip is the thigh, kLeftKnee the shin,
// kLeftAnkle the foot, kLeftFoot the toes, kLeftShoulder the upper arm, kLeftWrist the palm,
// kLeftHand the fingers. The joint frame is the joint's global rotation and world position
// (motion::Kinematics); in the rest pose it is parallel to the world (x = the body's left,
// y = backwards, z = up), so every size below reads as a width (x), depth (y), height (z).
//
// The default sizes (default_body_model), as fractions of standing height H (m at 1.70 m).
// Lengths come from the skeleton's offsets (core/motion/skeleton.cpp, Drillis & Contini via
// Winter); thicknesses are our choices, made so that (a) the T-pose and an A-pose have no
// face of a part inside a non-adjacent part (tests/metrics/penetration_test.cpp) and (b)
// they stay near adult girths (radius ~ circumference / 2 pi, thinned where neighbours sit
// closer than real tissue would: the SMPL joint centres, not the skin, fix the spacing), and
// (c) every volume lies inside the physics humanoid's volume of the same part
// (core/physics/humanoid_spec.cpp part_geoms, 0.001-0.004 H inside), so parts the simulation
// holds in contact (feet side by side, forearms crossed, a hand on the chest) count 0: before
// (c) the feet were 0.003 H wider than the humanoid's, and the humanoid's imitation of a
// dance standing with its feet together counted 3.7 faces a frame of foot inside foot.
//   part (joint)        shape    placement in the joint frame               size (fraction of H)
//   Pelvis              sphere   centre at the joint                        r 0.053 (0.090 m)
//   L/R_Hip (thigh)     capsule  joint -> knee                              r 0.035 (0.060 m)
//   L/R_Knee (shin)     capsule  joint -> ankle                             r 0.026 (0.044 m)
//   L/R_Ankle (foot)    box      heel (0.22 foot lengths behind the ankle)  half width 0.023
//                                -> ball (Foot joint); sole -> ankle height
//   L/R_Foot (toes)     box      ball -> toe tip (0.27 foot lengths);       half width 0.023
//                                sole -> 0.020 above the sole
//   Spine1 (waist)      capsule  along x, half-way to Spine2       half length 0.025, r 0.045
//   Spine2 (belly)      capsule  along x, half-way to Spine3       half length 0.025, r 0.046
//   Spine3 (chest)      capsule  along x, half-way to the Neck     half length 0.045, r 0.058
//   Neck                capsule  joint -> Head joint                        r 0.026 (0.044 m)
//   L/R_Collar          capsule  40% of the way to the shoulder -> shoulder r 0.020
//   Head                sphere   centre 0.065 above the joint, 0.010 forward r 0.056 (0.095 m)
//   L/R_Shoulder        capsule  joint -> elbow (upper arm)                 r 0.026 (0.044 m)
//   L/R_Elbow           capsule  joint -> wrist (forearm)                   r 0.019 (0.032 m)
//   L/R_Wrist (palm)    box      joint -> Hand joint                        half width 0.022,
//                                                                           half thickness 0.0075
//   L/R_Hand (fingers)  box      joint -> fingertip (0.054)                 half width 0.020,
//                                                                           half thickness 0.006
// Known contact that counts: arms hanging straight down (shoulders turned 90 deg) put the
// forearms against the thighs (24 faces, as real arms touch the legs); 85 deg gives 0, and
// so do hips and knees flexed up to 115 deg.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/motion/skeleton.hpp"

namespace dancerl::metrics {

using Vec3 = Eigen::Vector3d;

struct BodyPart {
  enum class Shape : std::uint8_t { kCapsule, kBox, kSphere };
  int joint = 0;  // the body (SMPL joint) this volume moves with
  Shape shape = Shape::kSphere;
  // Capsule: the axis from `from` to `to` and the radius. Sphere: centre `from`, the radius.
  // Box: centre `from`, half sizes along the joint frame's axes. All in the joint frame, m.
  Vec3 from = Vec3::Zero();
  Vec3 to = Vec3::Zero();
  double radius_m = 0;
  Vec3 half_size_m = Vec3::Zero();
};

// Pairs of bodies whose volumes are not tested against each other, beyond parent-child:
// PHC's extra exclusions (docs/method.md, "The humanoid"): Spine1-Spine3 (chest),
// Head-chest, each knee with the other leg's ankle and foot, each knee with its own foot,
// each shoulder with the chest.
inline constexpr std::array<std::pair<int, int>, 10> kPhcExcludedPairs = {{
    {motion::kSpine1, motion::kSpine3},
    {motion::kHead, motion::kSpine3},
    {motion::kLeftKnee, motion::kRightAnkle},
    {motion::kLeftKnee, motion::kRightFoot},
    {motion::kRightKnee, motion::kLeftAnkle},
    {motion::kRightKnee, motion::kLeftFoot},
    {motion::kLeftKnee, motion::kLeftFoot},
    {motion::kRightKnee, motion::kRightFoot},
    {motion::kLeftShoulder, motion::kSpine3},
    {motion::kRightShoulder, motion::kSpine3},
}};

struct BodyModel {
  std::vector<BodyPart> parts;  // any number per joint
  // Extra excluded joint pairs (order does not matter); parent-child is always excluded.
  std::vector<std::pair<int, int>> excluded_pairs;
};

// The default part list for a skeleton: the table in this header's comment, scaled by the
// skeleton's height, with PHC's exclusions.
BodyModel default_body_model(const motion::Skeleton& skeleton);

// Whether volumes of bodies a and b are tested against each other: they are different
// joints, neither is the other's parent, and the pair is not in model.excluded_pairs.
bool collides(const BodyModel& model, int joint_a, int joint_b);

// Bit b of mask[a] set when collides(model, a, b): the 24 x 24 table, computed once.
std::array<std::uint32_t, motion::kNumJoints> collision_masks(const BodyModel& model);

// Whether point q (in the part's joint frame) is strictly inside the part's volume.
bool contains(const BodyPart& part, const Vec3& q);

// A capsule (axis end points in the joint frame, radius) that holds the whole volume: the
// part itself for capsules and spheres; for a box, its longest axis through the centre with
// the radius of the other two half sizes' diagonal.
struct BoundingCapsule {
  Vec3 from, to;
  double radius_m = 0;
};
BoundingCapsule bounding_capsule(const BodyPart& part);

// Shortest distance between segments p0-p1 and q0-q1 (Ericson, Real-Time Collision
// Detection, 5.1.9).
double segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1);

}  // namespace dancerl::metrics
