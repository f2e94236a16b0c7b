#pragma once
// BVH import onto the SMPL-24 skeleton (README.md beside this file):
//   - joints are found by name: our own SMPL names (L_Hip, ...; what bvh_export writes),
//     SMPL's lower-case names (left_hip, ...), or the common mocap names of CMU's and
//     Mixamo's skeletons (Hips, LeftUpLeg, LeftLeg, LeftFoot, LeftToeBase, LeftShoulder,
//     LeftArm, LeftForeArm, LeftHand, Neck, Head, ...; a "namespace:" prefix such as
//     "mixamorig:" is dropped). Spine1..3 are taken from the source's chain of joints
//     between the hips and the neck, whatever their names (CMU: LowerBack, Spine, Spine1;
//     Mixamo: Spine, Spine1, Spine2);
//   - retargeting is by global rotation relative to each skeleton's rest orientation of the
//     bone: A_j aligns our rest bone (joint j to its child) with the source's rest bone, so
//     an A-pose or differently-facing source is reproduced as it is shown; SMPL joints the
//     source lacks keep the identity local rotation; source joints we lack (CMU's
//     LHipJoint, Neck1, fingers) are composed into the mapped joints below them through the
//     global rotations, or dropped when nothing mapped is below them (a warning lists them);
//   - the root position is the pelvis-mapped joint's world position in metres: the unit is
//     detected from the rest-pose hip height (m, cm, mm, inches or CMU's 1/0.45 inch) or
//     given as --scale (metres per file unit);
//   - the file's world is taken as y up (the BVH convention) and converted to ours (z up);
//   - resampled to 30 fps (root linearly, rotations by slerp) when the file's rate differs.
// Errors are one line naming the file and the line.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "storage/interchange/bvh_parse.hpp"

namespace dancerl::interchange {

struct BvhImportOptions {
  std::optional<double> scale_m_per_unit;  // default: detected from the hip height
  double fps = 30.0;                       // the motion's rate
};

struct BvhImport {
  motion::Motion motion;  // at options.fps, z up, m
  double source_fps = 0;  // 1 / Frame Time, snapped to an integer when within 1e-4
  int source_frames = 0;
  int source_joints = 0;
  double scale_m_per_unit = 1;
  std::string unit;              // "m", "cm", "mm", "inch", "CMU unit (1/0.45 inch)", "--scale"
  double source_hip_height = 0;  // rest pose, file units
  std::string naming;            // "SMPL" or "mocap"
  // For each SMPL joint, the source joint its global rotation comes from; empty: none
  // (identity local rotation).
  std::array<std::string, motion::kNumJoints> source_joint;
  std::vector<std::string> warnings;
};

Result<BvhImport> import_bvh(const std::string& path, const BvhImportOptions& options = {});
// `path` only names the file in errors.
Result<BvhImport> import_bvh_clip(const BvhClip& clip, const std::string& path,
                                  const BvhImportOptions& options = {});

// The names looked for, per SMPL joint, in lower case, in order of preference (Spine1..3
// have none: they come from the chain, see above).
const std::vector<std::string>& joint_aliases(int smpl_joint);

}  // namespace dancerl::interchange
