#pragma once
// BVH export of a motion on the SMPL-24 skeleton (README.md beside this file):
//   - joints named as core/motion/skeleton.hpp's kJointNames, SMPL's parents; End Sites
//     at the toes (L_Foot / R_Foot), the top of the head (Head) and the fingertips
//     (L_Hand / R_Hand);
//   - y up (v_bvh = C v_ours, R_bvh = C R C^T, C = Rx(-90 deg)), metres by default
//     (Blender's importer takes one BVH unit as one metre at its default scale 1.0) or
//     centimetres;
//   - the root: OFFSET 0 0 0 and 6 channels "Xposition Yposition Zposition Zrotation
//     Xrotation Yrotation", so its position channels are the pelvis position whichever way
//     a reader combines them with the offset; every other joint "Zrotation Xrotation
//     Yrotation" (R = Rz Rx Ry), in degrees, continuous over the clip (no 360 deg jumps);
//   - every frame, Frame Time 1/30 written as 0.0333333333.

#include <string>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "core/motion/skeleton.hpp"
#include "storage/interchange/axes.hpp"

namespace dancerl::interchange {

enum class BvhUnits { kMetres, kCentimetres };

struct BvhExportOptions {
  BvhUnits units = BvhUnits::kMetres;
};

// The rotation order of every joint's channels: Z, X, Y.
std::string bvh_text(const motion::Motion& motion, const motion::Skeleton& skeleton,
                     const BvhExportOptions& options = {});

// Writes bvh_text() to `path` (temporary file, then rename).
Status write_bvh(const std::string& path, const motion::Motion& motion,
                 const motion::Skeleton& skeleton, const BvhExportOptions& options = {});

// End-of-chain offsets (ours, z up, m) of the leaves, also used by the glTF mesh:
// toes, head top, fingertips. Zero for joints that have children.
Vec3 leaf_end_offset(const motion::Skeleton& skeleton, int joint);

}  // namespace dancerl::interchange
