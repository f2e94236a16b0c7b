#include "storage/interchange/bvh_import.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/motion/rotation.hpp"
#include "core/motion/skeleton.hpp"
#include "storage/interchange/bvh_export.hpp"

namespace dancerl::interchange {
namespace {

using motion::kNumJoints;
using motion::kParents;
namespace J = motion;  // joint enumerators: J::kLeftHip, ...

std::string lower_name(const std::string& name) {
  std::string s =
      name.substr(name.find_last_of(':') == std::string::npos ? 0 : name.find_last_of(':') + 1);
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  if (s.starts_with("mixamorig") && s.size() > 9) s = s.substr(9);
  return s;
}

// Left-side aliases; the right side swaps "left"/"l" for "right"/"r".
const std::array<std::vector<std::string>, kNumJoints>& alias_table() {
  static const std::array<std::vector<std::string>, kNumJoints> table = [] {
    std::array<std::vector<std::string>, kNumJoints> t;
    const auto sided = [&](int left, int right, std::vector<std::string> names) {
      t[left] = names;
      // (append, not "right" + substr: g++ 12's -Wrestrict false positive)
      for (std::string& n : names) {
        std::string right = n.starts_with("left") ? "right" : "r";
        right.append(n, n.starts_with("left") ? 4 : 1, std::string::npos);
        n = std::move(right);
      }
      t[right] = names;
    };
    t[J::kPelvis] = {"pelvis", "hips", "hip"};
    sided(J::kLeftHip, J::kRightHip,
          {"l_hip", "left_hip", "leftupleg", "leftupperleg", "leftthigh", "lthigh", "lefthip"});
    sided(J::kLeftKnee, J::kRightKnee,
          {"l_knee", "left_knee", "leftleg", "leftlowerleg", "leftlowleg", "leftshin", "lshin",
           "leftknee"});
    sided(J::kLeftAnkle, J::kRightAnkle,
          {"l_ankle", "left_ankle", "leftfoot", "leftankle", "lfoot"});
    sided(J::kLeftFoot, J::kRightFoot,
          {"l_foot", "left_foot", "lefttoebase", "lefttoe", "lefttoes", "ltoe"});
    t[J::kNeck] = {"neck"};
    t[J::kHead] = {"head"};
    sided(J::kLeftCollar, J::kRightCollar,
          {"l_collar", "left_collar", "leftshoulder", "leftcollar", "leftclavicle", "lcollar",
           "lclavicle"});
    sided(J::kLeftShoulder, J::kRightShoulder,
          {"l_shoulder", "left_shoulder", "leftarm", "leftupperarm", "leftuparm", "lshldr",
           "lhumerus"});
    sided(J::kLeftElbow, J::kRightElbow,
          {"l_elbow", "left_elbow", "leftforearm", "leftlowerarm", "leftlowarm", "leftelbow",
           "lforearm"});
    sided(J::kLeftWrist, J::kRightWrist,
          {"l_wrist", "left_wrist", "lefthand", "leftwrist", "lhand"});
    sided(J::kLeftHand, J::kRightHand,
          {"l_hand", "left_hand", "leftfingerbase", "lefthandmiddle1", "lefthandindex1"});
    return t;
  }();
  return table;
}

// Joints an import cannot do without; the others default to the identity.
constexpr std::array<int, 13> kRequired = {
    J::kPelvis,     J::kLeftHip,    J::kRightHip,     J::kLeftKnee,      J::kRightKnee,
    J::kLeftAnkle,  J::kRightAnkle, J::kLeftShoulder, J::kRightShoulder, J::kLeftElbow,
    J::kRightElbow, J::kLeftWrist,  J::kRightWrist};

// The child that gives joint j its bone direction (-1: a leaf; the pelvis is special).
constexpr std::array<int, kNumJoints> kPrimaryChild = {-1,
                                                       J::kLeftKnee,
                                                       J::kRightKnee,
                                                       J::kSpine2,
                                                       J::kLeftAnkle,
                                                       J::kRightAnkle,
                                                       J::kSpine3,
                                                       J::kLeftFoot,
                                                       J::kRightFoot,
                                                       J::kNeck,
                                                       -1,
                                                       -1,
                                                       J::kHead,
                                                       J::kLeftShoulder,
                                                       J::kRightShoulder,
                                                       -1,
                                                       J::kLeftElbow,
                                                       J::kRightElbow,
                                                       J::kLeftWrist,
                                                       J::kRightWrist,
                                                       J::kLeftHand,
                                                       J::kRightHand,
                                                       -1,
                                                       -1};

bool is_below(const BvhClip& clip, int joint, int ancestor) {
  for (int p = clip.joints[joint].parent; p >= 0; p = clip.joints[p].parent)
    if (p == ancestor) return true;
  return false;
}

std::string where(const std::string& path, int line) {
  return path + ":" + std::to_string(line) + ": ";
}

struct Mapping {
  std::array<int, kNumJoints> source;  // source joint of each SMPL joint, -1: none
  bool smpl_names = true;
};

Result<Mapping> map_joints(const BvhClip& clip, const std::string& path) {
  Mapping m;
  m.source.fill(-1);
  std::vector<std::string> names;
  for (const BvhJoint& j : clip.joints) names.push_back(lower_name(j.name));
  for (int s = 0; s < kNumJoints; ++s) {
    const auto& aliases = alias_table()[s];
    for (size_t a = 0; a < aliases.size() && m.source[s] < 0; ++a)
      for (size_t k = 0; k < names.size(); ++k)
        if (names[k] == aliases[a]) {
          m.source[s] = static_cast<int>(k);
          if (a > 1) m.smpl_names = false;
          break;
        }
  }
  for (const int s : kRequired)
    if (m.source[s] < 0) {
      std::string tried;
      for (const auto& a : alias_table()[s]) tried += (tried.empty() ? "" : ", ") + a;
      return fail(where(path, clip.root_line) +
                  "the hierarchy does not map to SMPL-24: no joint for " +
                  std::string(motion::kJointNames[s]) + " (looked for " + tried + ")");
    }
  const int pelvis = m.source[J::kPelvis];
  const int top = m.source[J::kNeck] >= 0 ? m.source[J::kNeck] : m.source[J::kHead];
  if (top < 0)
    return fail(where(path, clip.root_line) +
                "the hierarchy does not map to SMPL-24: no joint for Neck or Head");
  if (!is_below(clip, top, pelvis))
    return fail(where(path, clip.joints[top].line) + "joint '" + clip.joints[top].name +
                "' (Neck/Head) is not below '" + clip.joints[pelvis].name + "' (Pelvis)");
  // Spine1..3 from the chain strictly between the pelvis and the neck (head).
  std::vector<int> chain;
  for (int p = clip.joints[top].parent; p != pelvis; p = clip.joints[p].parent) chain.push_back(p);
  std::reverse(chain.begin(), chain.end());
  const int k = static_cast<int>(chain.size());
  if (k >= 1) m.source[J::kSpine3] = chain[k - 1];
  if (k >= 2) m.source[J::kSpine1] = chain[0];
  if (k >= 3) m.source[J::kSpine2] = chain[k / 2];
  // Every mapped joint must sit below the source joint of its nearest mapped SMPL ancestor.
  for (int s = 1; s < kNumJoints; ++s) {
    if (m.source[s] < 0) continue;
    int a = kParents[s];
    while (a > 0 && m.source[a] < 0) a = kParents[a];
    if (!is_below(clip, m.source[s], m.source[a])) {
      const BvhJoint& j = clip.joints[m.source[s]];
      return fail(where(path, j.line) + "the hierarchy does not map to SMPL-24: joint '" + j.name +
                  "' (" + std::string(motion::kJointNames[s]) + ") is not below '" +
                  clip.joints[m.source[a]].name + "' (" + std::string(motion::kJointNames[a]) +
                  ")");
    }
  }
  for (int s = 0; s < kNumJoints; ++s)
    for (int t = s + 1; t < kNumJoints; ++t)
      if (m.source[s] >= 0 && m.source[s] == m.source[t])
        return fail(where(path, clip.joints[m.source[s]].line) + "joint '" +
                    clip.joints[m.source[s]].name + "' maps to both " +
                    std::string(motion::kJointNames[s]) + " and " +
                    std::string(motion::kJointNames[t]));
  return m;
}

std::vector<Vec3> rest_positions(const BvhClip& clip) {
  std::vector<Vec3> p(clip.joints.size());
  for (size_t j = 0; j < clip.joints.size(); ++j) {
    const BvhJoint& joint = clip.joints[j];
    p[j] = (joint.parent < 0 ? Vec3::Zero() : p[joint.parent]) + joint.offset;
  }
  return p;
}

struct UnitGuess {
  double scale;
  const char* name;
};

}  // namespace

const std::vector<std::string>& joint_aliases(int smpl_joint) {
  return alias_table()[smpl_joint];
}

Result<BvhImport> import_bvh(const std::string& path, const BvhImportOptions& options) {
  const auto clip = read_bvh(path);
  if (!clip) return std::unexpected(clip.error());
  return import_bvh_clip(*clip, path, options);
}

namespace {

// The source joints that SMPL-24 lacks, as warnings: composed into a mapped joint below them,
// or ignored.
void warn_unmapped_joints(const BvhClip& clip, const std::array<int, kNumJoints>& src,
                          std::vector<std::string>& warnings) {
  std::vector<bool> used(clip.joints.size(), false);
  for (const int s : src)
    if (s >= 0) used[s] = true;
  std::string composed, dropped;
  for (size_t j = 0; j < clip.joints.size(); ++j) {
    if (used[j]) continue;
    bool has_mapped_below = false;
    for (const int s : src) has_mapped_below |= s >= 0 && is_below(clip, s, static_cast<int>(j));
    (has_mapped_below ? composed : dropped) += (std::string(" ") + clip.joints[j].name);
  }
  if (!composed.empty())
    warnings.push_back("joints not in SMPL-24, composed into the joints below them:" + composed);
  if (!dropped.empty()) warnings.push_back("joints not in SMPL-24, ignored:" + dropped);
}

// Metres per file unit into `out`: --scale, or the unit that puts the hips nearest an
// adult's ~0.9 m (refused when none is within a factor 2.5).
Status choose_unit(const BvhClip& clip, const std::string& path, const BvhImportOptions& options,
                   double hip_height, BvhImport& out) {
  if (options.scale_m_per_unit) {
    if (!(*options.scale_m_per_unit > 0) || !std::isfinite(*options.scale_m_per_unit))
      return fail("--scale must be a positive number of metres per file unit");
    out.scale_m_per_unit = *options.scale_m_per_unit;
    out.unit = "--scale";
    return {};
  }
  static constexpr UnitGuess kUnits[] = {{1.0, "m"},
                                         {0.01, "cm"},
                                         {0.001, "mm"},
                                         {0.0254, "inch"},
                                         {0.0254 / 0.45, "CMU unit (1/0.45 inch)"}};
  double best = INFINITY;
  for (const UnitGuess& u : kUnits) {
    const double miss = std::abs(std::log(hip_height * u.scale / 0.9));  // adult hips ~0.9 m
    if (miss < best) {
      best = miss;
      out.scale_m_per_unit = u.scale;
      out.unit = u.name;
    }
  }
  if (!(best < std::log(2.5)))
    return fail(where(path, clip.root_line) + "cannot tell the unit from the hip height (" +
                std::to_string(hip_height) + " file units); pass --scale (metres per unit)");
  return {};
}

}  // namespace

Result<BvhImport> import_bvh_clip(const BvhClip& clip, const std::string& path,
                                  const BvhImportOptions& options) {
  const auto mapped = map_joints(clip, path);
  if (!mapped) return std::unexpected(mapped.error());
  const std::array<int, kNumJoints>& src = mapped->source;
  BvhImport out;
  out.naming = mapped->smpl_names ? "SMPL" : "mocap";
  out.source_frames = clip.frames();
  out.source_joints = static_cast<int>(clip.joints.size());
  for (int s = 0; s < kNumJoints; ++s)
    if (src[s] >= 0)
      out.source_joint[s] = clip.joints[src[s]].name;
    else
      out.warnings.push_back("no source joint for " + std::string(motion::kJointNames[s]) +
                             ": identity rotation");
  warn_unmapped_joints(clip, src, out.warnings);

  // Rest pose of the source (all channels zero, y up) and its body frame B, which maps our
  // rest body axes (x left, y up, z forward in BVH's frame) onto the source's.
  const std::vector<Vec3> rest = rest_positions(clip);
  const int top = src[J::kNeck] >= 0 ? src[J::kNeck] : src[J::kHead];
  const Vec3 up = (rest[top] - rest[src[J::kPelvis]]).normalized();
  Vec3 left = rest[src[J::kLeftHip]] - rest[src[J::kRightHip]];
  left -= left.dot(up) * up;
  if (left.norm() < 1e-9) {
    left = rest[src[J::kLeftShoulder]] - rest[src[J::kRightShoulder]];
    left -= left.dot(up) * up;
  }
  if (!(up.allFinite() && left.norm() > 1e-9))
    return fail(where(path, clip.root_line) +
                "the rest pose is degenerate (hips, shoulders or neck coincide)");
  left.normalize();
  Mat3 body;
  body.col(0) = left;
  body.col(1) = up;
  body.col(2) = left.cross(up);

  // Units from the hip height: the pelvis above the lowest rest point, along `up`.
  double hip_height = 0;
  for (size_t j = 0; j < clip.joints.size(); ++j) {
    hip_height = std::max(hip_height, (rest[src[J::kPelvis]] - rest[j]).dot(up));
    if (clip.joints[j].end_site)
      hip_height = std::max(hip_height,
                            (rest[src[J::kPelvis]] - rest[j] - *clip.joints[j].end_site).dot(up));
  }
  out.source_hip_height = hip_height;
  if (auto ok = choose_unit(clip, path, options, hip_height, out); !ok)
    return std::unexpected(ok.error());

  // A_j: our rest bone direction (after B) turned onto the source's.
  const motion::Skeleton ours = motion::make_skeleton();
  const auto ours_rest = motion::rest_positions(ours);
  std::array<Mat3, kNumJoints> align;
  for (int s = 0; s < kNumJoints; ++s) {
    align[s] = s == 0 ? body : align[kParents[s]];
    if (s == 0 || src[s] < 0) continue;
    int t = kPrimaryChild[s];
    while (t >= 0 && src[t] < 0) t = kPrimaryChild[t];
    Vec3 d_ours, d_src;
    if (t >= 0) {
      d_ours = to_y_up((ours_rest.row(t) - ours_rest.row(s)).transpose());
      d_src = rest[src[t]] - rest[src[s]];
    } else {
      const BvhJoint& j = clip.joints[src[s]];
      d_ours = to_y_up(leaf_end_offset(ours, s));
      if (j.end_site)
        d_src = *j.end_site;
      else if (j.children.size() == 1)
        d_src = clip.joints[j.children[0]].offset;
      else
        continue;
    }
    if (d_ours.norm() < 1e-9 || d_src.norm() < 1e-9) continue;
    const Eigen::Quaterniond turn = Eigen::Quaterniond::FromTwoVectors(body * d_ours, d_src);
    align[s] = turn.toRotationMatrix() * body;
  }

  // Every frame: the source's forward kinematics, then our locals from the globals.
  const int n = clip.frames();
  const double to_rad = std::numbers::pi / 180.0;
  motion::Motion m;
  m.fps = 1.0 / clip.frame_time_s;
  if (std::abs(m.fps - std::round(m.fps)) < 1e-4 * m.fps) m.fps = std::round(m.fps);
  out.source_fps = m.fps;
  m.root_position.resize(n, 3);
  m.local_rotation.resize(n, 3 * kNumJoints);
  std::vector<Mat3> global(clip.joints.size());
  std::vector<Vec3> position(clip.joints.size());
  std::array<Mat3, kNumJoints> ours_global;
  for (int f = 0; f < n; ++f) {
    for (size_t j = 0; j < clip.joints.size(); ++j) {
      const BvhJoint& joint = clip.joints[j];
      Mat3 local = Mat3::Identity();
      Vec3 translation = joint.offset;
      for (size_t c = 0; c < joint.channels.size(); ++c) {
        const double v = clip.values(f, joint.first_channel + static_cast<int>(c));
        const Channel& ch = joint.channels[c];
        if (ch.kind == ChannelKind::kRotation)
          local = local * axis_rotation(ch.axis, v * to_rad);
        else
          translation[static_cast<int>(ch.axis)] = v;  // replaces the OFFSET's component
      }
      if (joint.parent < 0) {
        global[j] = local;
        position[j] = translation;
      } else {
        global[j] = global[joint.parent] * local;
        position[j] = position[joint.parent] + global[joint.parent] * translation;
      }
    }
    for (int s = 0; s < kNumJoints; ++s) {
      // A joint the source lacks keeps the identity local rotation: its parent's global.
      ours_global[s] =
          src[s] >= 0 ? rotation_from_y_up(global[src[s]] * align[s]) : ours_global[kParents[s]];
      const Mat3 local =
          s == 0 ? ours_global[0] : Mat3(ours_global[kParents[s]].transpose() * ours_global[s]);
      m.set_rotation(f, s, motion::matrix_to_axis_angle(local));
    }
    const Vec3 root = from_y_up(position[src[J::kPelvis]]);
    for (int c = 0; c < 3; ++c) m.root_position(f, c) = root[c] * out.scale_m_per_unit;
  }
  out.motion =
      std::abs(m.fps - options.fps) < 1e-9 ? std::move(m) : motion::resample(m, options.fps);
  out.motion.fps = options.fps;
  return out;
}

}  // namespace dancerl::interchange
