#pragma once
// glTF 2.0 binary (.glb) export, written here: the JSON with nlohmann, the binary buffer
// by our own writer (every buffer view 4-byte aligned), the GLB header and its JSON and
// BIN chunks as the specification lays them out (README.md beside this file).
//
// Contents: 24 joint nodes named as kJointNames in SMPL's hierarchy (rest translations
// from the skeleton, rest rotations the identity), a skin over them (inverseBindMatrices
// and joints), a mesh of one box per bone skinned rigidly to the bone's joint so viewers
// show a body, and one animation "dance": the pelvis translation and every joint's
// rotation (quaternions x, y, z, w), LINEAR, at input times k / fps s (k = 0..N-1), so
// the clip's frame rate is exact and the animation runs (N - 1) / fps s. y up, metres:
// v_gltf = C v_ours, R_gltf = C R C^T with C = Rx(-90 deg); the body faces +z, glTF's
// front. glTF has no standard audio: a music file beside the .glb is named in
// asset.extras.music.

#include <cstddef>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "core/motion/skeleton.hpp"

namespace dancerl::interchange {

struct GltfExportOptions {
  std::string music_file;  // file name recorded in asset.extras.music; empty: none
  bool mesh = true;        // false: a jointed skeleton only (no mesh, no skin)
};

std::vector<std::byte> glb_bytes(const motion::Motion& motion, const motion::Skeleton& skeleton,
                                 const GltfExportOptions& options = {});

// Writes glb_bytes() to `path` (temporary file, then rename).
Status write_glb(const std::string& path, const motion::Motion& motion,
                 const motion::Skeleton& skeleton, const GltfExportOptions& options = {});

}  // namespace dancerl::interchange
