#pragma once
// The SMPL-24 skeleton (docs/method.md) with bone lengths from an anthropometric table.
//
// Frame: z up, metres. In the rest pose (every local rotation the identity) the body
// stands in a T-pose facing -y, with its left side towards +x: this is SMPL's own rest
// pose (y up, facing +z, left +x) turned +90 degrees about x, which is also how AMASS
// stores its z-up data.

#include <array>
#include <string_view>

#include <Eigen/Core>

namespace dancerl::motion {

inline constexpr int kNumJoints = 24;

enum Joint : int {
  kPelvis = 0, kLeftHip, kRightHip, kSpine1, kLeftKnee, kRightKnee, kSpine2, kLeftAnkle,
  kRightAnkle, kSpine3, kLeftFoot, kRightFoot, kNeck, kLeftCollar, kRightCollar, kHead,
  kLeftShoulder, kRightShoulder, kLeftElbow, kRightElbow, kLeftWrist, kRightWrist,
  kLeftHand, kRightHand
};

// parent[j] < j for every joint but the root (-1).
inline constexpr std::array<int, kNumJoints> kParents = {
    -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};

inline constexpr std::array<std::string_view, kNumJoints> kJointNames = {
    "Pelvis",     "L_Hip",      "R_Hip",      "Spine1",     "L_Knee",     "R_Knee",
    "Spine2",     "L_Ankle",    "R_Ankle",    "Spine3",     "L_Foot",     "R_Foot",
    "Neck",       "L_Collar",   "R_Collar",   "Head",       "L_Shoulder", "R_Shoulder",
    "L_Elbow",    "R_Elbow",    "L_Wrist",    "R_Wrist",    "L_Hand",     "R_Hand"};

// The joint on the other side of the body (itself for the midline joints), for mirroring.
inline constexpr std::array<int, kNumJoints> kMirror = {
    0, 2, 1, 3, 5, 4, 6, 8, 7, 9, 11, 10, 12, 14, 13, 15, 17, 16, 19, 18, 21, 20, 23, 22};

// The four contact joints of the EDGE frame, in its order.
inline constexpr std::array<int, 4> kContactJoints = {kLeftAnkle, kRightAnkle, kLeftFoot,
                                                      kRightFoot};

// Body proportions as fractions of standing height H, and the rest-pose offsets they give.
// Rest-pose (T-pose) joint positions, as fractions of H and in metres for H = 1.70 m
// (tests/motion/skeleton_test.cpp checks them; derivation in skeleton.cpp). Right-side
// joints mirror the left ones (x -> -x). The soles are at z = 0, the vertex at z = H.
//   joint        x/H      y/H      z/H      x (m)     y (m)     z (m)
//   Pelvis       0        0        0.530    0         0         0.901
//   L_Hip        0.04775  0        0.530    0.081175  0         0.901
//   L_Knee       0.04775  0        0.285    0.081175  0         0.4845
//   L_Ankle      0.04775  0        0.039    0.081175  0         0.0663
//   L_Foot       0.04775 -0.07752  0.013    0.081175 -0.131784  0.0221
//   Spine1       0        0        0.590    0         0         1.003
//   Spine2       0        0        0.655    0         0         1.1135
//   Spine3       0        0        0.720    0         0         1.224
//   Neck         0        0        0.818    0         0         1.3906
//   Head         0        0        0.870    0         0         1.479
//   L_Collar     0.035    0        0.798    0.0595    0         1.3566
//   L_Shoulder   0.0995   0        0.818    0.16915   0         1.3906
//   L_Elbow      0.2855   0        0.818    0.48535   0         1.3906
//   L_Wrist      0.4315   0        0.818    0.73355   0         1.3906
//   L_Hand       0.4855   0        0.818    0.82535   0         1.3906
// Fingertips reach x = +-0.5395H (the hand segment is 0.108H from the wrist).
struct Skeleton {
  double height_m = 1.70;
  // offsets.row(j): position of joint j relative to its parent in the rest pose (24 x 3), m.
  // Row 0 is the pelvis's position above the floor origin in the rest pose.
  Eigen::Matrix<double, kNumJoints, 3, Eigen::RowMajor> offsets;
  // Half-widths of the body used by the physics and rendering (m), also from the table.
  double hip_half_width_m = 0;
  double shoulder_half_width_m = 0;
  // Height of the ankle joint above the sole, so that feet rest on z = 0.
  double ankle_height_m = 0;
  double foot_length_m = 0;
};

// Builds the skeleton of a body of the given height from the anthropometric table
// (segment-length fractions of height; source cited in skeleton.cpp). Default body 1.70 m.
Skeleton make_skeleton(double height_m = 1.70);

// World positions of the joints in the rest pose with the pelvis at offsets.row(0) (24 x 3).
Eigen::Matrix<double, kNumJoints, 3, Eigen::RowMajor> rest_positions(const Skeleton& skeleton);

}  // namespace dancerl::motion
