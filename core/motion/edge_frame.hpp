#pragma once
// The 151-d EDGE frame (docs/method.md, "Motion representation"):
//   columns 0..3     foot contacts of joints 7, 8, 10, 11 (L_Ankle, R_Ankle, L_Foot, R_Foot)
//   columns 4..6     root (pelvis) position, m, z up
//   columns 7..150   24 local rotations as 6D, joint j at 7 + 6j .. 7 + 6j + 5,
//                    each [r00 r10 r20 r01 r11 r21] (the matrix's first two columns)
// A contact is 1 where that joint moves less than 0.01 m (3-D distance, in the world) to
// the next frame, else 0; the last frame copies the one before it (a one-frame clip: 0).

#include <Eigen/Core>

#include "core/motion/fk.hpp"
#include "core/motion/motion.hpp"

namespace dancerl::motion {

inline constexpr int kEdgeFrameSize = 151;
inline constexpr int kEdgeContactOffset = 0;
inline constexpr int kEdgeRootOffset = 4;
inline constexpr int kEdgeRotationOffset = 7;
inline constexpr double kContactThresholdM = 0.01;

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Contact labels from world joint positions (frames x 72, as joint_positions gives):
// (frames x 4), 0 or 1, in kContactJoints order.
RowMatrixXd foot_contacts(const RowMatrixXd& positions, double threshold_m = kContactThresholdM);
inline RowMatrixXd foot_contacts(const Kinematics& kinematics,
                                 double threshold_m = kContactThresholdM) {
  return foot_contacts(kinematics.positions, threshold_m);
}

// Motion → EDGE frames (frames x 151). The skeleton gives the joint positions for the
// contact labels. For the network's float side: encode(...).cast<float>().
RowMatrixXd encode(const Motion& motion, const Skeleton& skeleton);

struct DecodedFrames {
  Motion motion;         // rotations from the 6D channels (Gram-Schmidt), root position
  RowMatrixXd contacts;  // (frames x 4) as stored, not thresholded (a network's output)
};

// EDGE frames (frames x 151) → motion. Any 6D vector is accepted (sixd_to_matrix never
// fails), so a network's raw output decodes; columns other than 151 give an empty motion.
DecodedFrames decode(const RowMatrixXd& frames, double fps = 30.0);
inline DecodedFrames decode(const RowMatrixXf& frames, double fps = 30.0) {
  return decode(RowMatrixXd(frames.cast<double>()), fps);
}

}  // namespace dancerl::motion
