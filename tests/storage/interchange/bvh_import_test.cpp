// Import of skeletons that are not ours: CMU's names, extra joints (LHipJoint, Neck1,
// fingers) with rotations of their own, other channel orders, CMU's length unit, an
// A-pose rest pose and a rest pose facing the other way.
#include "storage/interchange/bvh_import.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <optional>

#include "core/motion/fk.hpp"
#include "storage/interchange/axes.hpp"
#include "storage/interchange/bvh_export.hpp"
#include "tests/storage/interchange/test_motion.hpp"

namespace dancerl::interchange {
namespace {

namespace M = motion;
constexpr double kCmuUnit = 0.0254 / 0.45;  // m per CMU BVH unit

// A source skeleton: each joint carries one SMPL joint's rotation, or none (an extra
// joint with rotation `extra`, whose child compensates it).
struct SourceJoint {
  std::string name;
  int parent = -1;
  Vec3 offset = Vec3::Zero();  // y up, file units
  int smpl = -1;
  std::optional<Vec3> end_site;
  Mat3 extra = Mat3::Identity();
};

struct Source {
  std::vector<SourceJoint> joints;
  EulerOrder order = {Axis::kZ, Axis::kY, Axis::kX};
  double unit_m = 1.0;

  int add(const std::string& name, int parent, const Vec3& offset, int smpl = -1) {
    joints.push_back({name, parent, offset, smpl, std::nullopt, Mat3::Identity()});
    return static_cast<int>(joints.size()) - 1;
  }

  void write_joint(std::string& out, int j) const {
    const SourceJoint& s = joints[static_cast<size_t>(j)];
    char buffer[200];
    std::snprintf(buffer, sizeof buffer, "%s %s\n{\nOFFSET %.9f %.9f %.9f\n",
                  s.parent < 0 ? "ROOT" : "JOINT", s.name.c_str(), s.offset.x(), s.offset.y(),
                  s.offset.z());
    out += buffer;
    std::string ch;
    for (const Axis a : order) ch += std::string(" ") + axis_letter(a) + "rotation";
    out += s.parent < 0 ? "CHANNELS 6 Xposition Yposition Zposition" + ch + "\n"
                        : "CHANNELS 3" + ch + "\n";
    for (size_t c = 0; c < joints.size(); ++c)
      if (joints[c].parent == j) write_joint(out, static_cast<int>(c));
    if (s.end_site) {
      std::snprintf(buffer, sizeof buffer, "End Site\n{\nOFFSET %.9f %.9f %.9f\n}\n",
                    s.end_site->x(), s.end_site->y(), s.end_site->z());
      out += buffer;
    }
    out += "}\n";
  }
  void order_of(int j, std::vector<int>& order_out) const {
    order_out.push_back(j);
    for (size_t c = 0; c < joints.size(); ++c)
      if (joints[c].parent == j) order_of(static_cast<int>(c), order_out);
  }

  // The motion's local rotations on this skeleton (y up), extras included and compensated.
  std::string text(const M::Motion& m) const {
    std::string out = "HIERARCHY\n";
    write_joint(out, 0);
    std::vector<int> dfs;
    order_of(0, dfs);
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "MOTION\nFrames: %d\nFrame Time: %.7f\n", m.frames(),
                  1.0 / m.fps);
    out += buffer;
    for (int f = 0; f < m.frames(); ++f) {
      const Vec3 root = to_y_up(m.root_position.row(f).transpose()) / unit_m;
      std::snprintf(buffer, sizeof buffer, "%.9f %.9f %.9f", root.x(), root.y(), root.z());
      out += buffer;
      for (const int j : dfs) {
        const SourceJoint& s = joints[static_cast<size_t>(j)];
        Mat3 local = s.smpl >= 0 ? rotation_to_y_up(M::axis_angle_to_matrix(m.rotation(f, s.smpl)))
                                 : s.extra;
        // Undo the rotation of the extra joints between this joint and its SMPL parent.
        if (s.parent >= 0 && joints[static_cast<size_t>(s.parent)].smpl < 0)
          local = joints[static_cast<size_t>(s.parent)].extra.transpose() * local;
        const Vec3 e = matrix_to_euler(order, local) * (180.0 / std::numbers::pi);
        std::snprintf(buffer, sizeof buffer, " %.9f %.9f %.9f", e[0], e[1], e[2]);
        out += buffer;
      }
      out += "\n";
    }
    return out;
  }
};

Vec3 ours_offset(int j, double scale) {
  return to_y_up(M::make_skeleton().offsets.row(j).transpose()) * scale;
}

// A CMU-style skeleton (names and extra joints of the CMU BVH conversions), 10% taller
// than ours, in CMU units, its rest pose a T-pose like ours.
Source cmu_like() {
  Source s;
  s.unit_m = kCmuUnit;
  const double k = 1.1 / kCmuUnit;
  const M::Skeleton ours = M::make_skeleton();
  const int hips = s.add("Hips", -1, Vec3::Zero(), M::kPelvis);
  for (const bool left : {true, false}) {
    const std::string side = left ? "Left" : "Right";
    const int hipjoint = s.add(left ? "LHipJoint" : "RHipJoint", hips, Vec3::Zero());
    s.joints.back().extra = axis_rotation(Axis::kZ, left ? 0.2 : -0.15);
    const int up =
        s.add(side + "UpLeg", hipjoint, ours_offset(left ? M::kLeftHip : M::kRightHip, k),
              left ? M::kLeftHip : M::kRightHip);
    const int leg =
        s.add(side + "Leg", up, ours_offset(M::kLeftKnee, k), left ? M::kLeftKnee : M::kRightKnee);
    const int foot = s.add(side + "Foot", leg, ours_offset(M::kLeftAnkle, k),
                           left ? M::kLeftAnkle : M::kRightAnkle);
    s.add(side + "ToeBase", foot, ours_offset(M::kLeftFoot, k),
          left ? M::kLeftFoot : M::kRightFoot);
    s.joints.back().end_site = to_y_up(leaf_end_offset(ours, M::kLeftFoot)) * k;
  }
  const int lower = s.add("LowerBack", hips, ours_offset(M::kSpine1, k), M::kSpine1);
  const int spine = s.add("Spine", lower, ours_offset(M::kSpine2, k), M::kSpine2);
  const int spine1 = s.add("Spine1", spine, ours_offset(M::kSpine3, k), M::kSpine3);
  const int neck = s.add("Neck", spine1, ours_offset(M::kNeck, k), M::kNeck);
  const int neck1 = s.add("Neck1", neck, 0.5 * ours_offset(M::kHead, k));
  s.joints.back().extra = axis_rotation(Axis::kX, 0.3);
  s.add("Head", neck1, 0.5 * ours_offset(M::kHead, k), M::kHead);
  s.joints.back().end_site = Vec3(0, 0.13 * 1.7 * k, 0);
  for (const bool left : {true, false}) {
    const std::string side = left ? "Left" : "Right";
    const auto L = [&](int l, int r) { return left ? l : r; };
    const int collar =
        s.add(side + "Shoulder", spine1, ours_offset(L(M::kLeftCollar, M::kRightCollar), k),
              L(M::kLeftCollar, M::kRightCollar));
    const int arm =
        s.add(side + "Arm", collar, ours_offset(L(M::kLeftShoulder, M::kRightShoulder), k),
              L(M::kLeftShoulder, M::kRightShoulder));
    const int fore = s.add(side + "ForeArm", arm, ours_offset(L(M::kLeftElbow, M::kRightElbow), k),
                           L(M::kLeftElbow, M::kRightElbow));
    const int hand = s.add(side + "Hand", fore, ours_offset(L(M::kLeftWrist, M::kRightWrist), k),
                           L(M::kLeftWrist, M::kRightWrist));
    s.add(side + "FingerBase", hand, ours_offset(L(M::kLeftHand, M::kRightHand), k),
          L(M::kLeftHand, M::kRightHand));
    s.joints.back().end_site = to_y_up(leaf_end_offset(ours, L(M::kLeftHand, M::kRightHand))) * k;
    s.add(left ? "LThumb" : "RThumb", hand, Vec3(left ? 1 : -1, 0, 1));
    s.joints.back().end_site = Vec3(left ? 0.5 : -0.5, 0, 0.5);
  }
  return s;
}

TEST(BvhImportCmu, NamesExtraJointsChannelOrderAndUnit) {
  const M::Motion original = testing::varied_motion(90, 120.0, 5);  // 120 fps, 0.74 s
  const Source cmu = cmu_like();
  const auto clip = parse_bvh(cmu.text(original), "cmu.bvh");
  ASSERT_TRUE(clip) << clip.error().message;
  const auto imported = import_bvh_clip(*clip, "cmu.bvh");
  ASSERT_TRUE(imported) << imported.error().message;
  EXPECT_EQ(imported->naming, "mocap");
  EXPECT_EQ(imported->unit, "CMU unit (1/0.45 inch)");
  EXPECT_NEAR(imported->source_hip_height * imported->scale_m_per_unit, 0.901 * 1.1, 1e-3);
  EXPECT_EQ(imported->source_fps, 120.0);
  EXPECT_EQ(imported->source_joints, 29);
  EXPECT_EQ(imported->source_joint[M::kSpine1], "LowerBack");
  EXPECT_EQ(imported->source_joint[M::kSpine3], "Spine1");
  EXPECT_EQ(imported->source_joint[M::kLeftCollar], "LeftShoulder");
  EXPECT_EQ(imported->source_joint[M::kLeftShoulder], "LeftArm");
  EXPECT_EQ(imported->source_joint[M::kLeftFoot], "LeftToeBase");
  ASSERT_EQ(imported->warnings.size(), 2u);
  EXPECT_EQ(
      imported->warnings[0],
      "joints not in SMPL-24, composed into the joints below them: LHipJoint RHipJoint Neck1");
  EXPECT_EQ(imported->warnings[1], "joints not in SMPL-24, ignored: LThumb RThumb");
  // 90 frames at 120 fps -> floor(89 / 4) + 1 = 23 frames at 30 fps.
  ASSERT_EQ(imported->motion.frames(), 23);
  const M::Motion expected = M::resample(original, 30.0);
  const double error_m = testing::max_joint_error_m(expected, imported->motion);
  std::printf("CMU-style import: max joint position error %.6f mm\n", error_m * 1e3);
  EXPECT_LT(error_m, 1e-5);
}

TEST(BvhImportCmu, MixamoNamesWithPrefix) {
  Source s = cmu_like();
  for (SourceJoint& j : s.joints) {
    if (j.name == "LowerBack")
      j.name = "Spine";
    else if (j.name == "Spine")
      j.name = "Spine1";
    else if (j.name == "Spine1")
      j.name = "Spine2";
    j.name = "mixamorig:" + j.name;
  }
  const auto clip = parse_bvh(s.text(testing::varied_motion(10)), "mixamo.bvh");
  ASSERT_TRUE(clip) << clip.error().message;
  const auto imported = import_bvh_clip(*clip, "mixamo.bvh");
  ASSERT_TRUE(imported) << imported.error().message;
  EXPECT_EQ(imported->source_joint[M::kSpine1], "mixamorig:Spine");
  EXPECT_EQ(imported->source_joint[M::kSpine3], "mixamorig:Spine2");
  EXPECT_LT(testing::max_joint_error_m(testing::varied_motion(10), imported->motion), 1e-5);
}

// Our skeleton in BVH form (SMPL names, metres) with every offset passed through `f`.
Source smpl_source(const std::function<Vec3(int, const Vec3&)>& f) {
  Source s;
  s.order = {Axis::kX, Axis::kY, Axis::kZ};
  const M::Skeleton ours = M::make_skeleton();
  for (int j = 0; j < M::kNumJoints; ++j) {
    s.add(std::string(M::kJointNames[j]), M::kParents[j],
          j == 0 ? Vec3::Zero() : f(j, ours_offset(j, 1.0)), j);
    const Vec3 end = to_y_up(leaf_end_offset(ours, j));
    if (end.norm() > 0) s.joints.back().end_site = f(j, end);
  }
  return s;
}

TEST(BvhImportRest, APoseSourceIsReproducedAsShown) {
  // The source's arms hang 45 deg below horizontal in its rest pose: with all rotations
  // zero the import must show arms 45 deg down, not a T-pose.
  const double down = std::numbers::pi / 4;
  const Source apose = smpl_source([&](int j, const Vec3& o) {
    const bool arm = j >= M::kLeftElbow || j == M::kLeftHand || j == M::kRightHand;
    if (!arm || j == M::kLeftShoulder || j == M::kRightShoulder) return o;
    const double sign = o.x() > 0 ? -1.0 : 1.0;  // left arm turns about -z, right about +z
    return Vec3(axis_rotation(Axis::kZ, sign * down) * o);
  });
  M::Motion still = M::rest_motion(3, M::make_skeleton());
  const auto clip = parse_bvh(apose.text(still), "apose.bvh");
  ASSERT_TRUE(clip) << clip.error().message;
  const auto imported = import_bvh_clip(*clip, "apose.bvh");
  ASSERT_TRUE(imported) << imported.error().message;
  const M::Kinematics k = M::forward_kinematics(imported->motion, M::make_skeleton());
  for (const auto& [a, b] :
       {std::pair{M::kLeftShoulder, M::kLeftElbow}, {M::kRightElbow, M::kRightWrist}}) {
    const Vec3 bone = (k.position(1, b) - k.position(1, a)).normalized();
    EXPECT_NEAR(std::asin(-bone.z()), down, 1e-6) << M::kJointNames[a];  // z is up in ours
    EXPECT_NEAR(bone.y(), 0.0, 1e-6);
  }
  // The rest of the body stays in the T-pose.
  EXPECT_LT((k.position(1, M::kLeftKnee) -
             M::rest_positions(M::make_skeleton()).row(M::kLeftKnee).transpose())
                .norm(),
            1e-6);
}

TEST(BvhImportRest, SourceFacingTheOtherWay) {
  // Rest pose turned 180 deg about y (faces -z, left at -x): the import faces +y in ours.
  const Mat3 turn = axis_rotation(Axis::kY, std::numbers::pi);
  const Source back = smpl_source([&](int, const Vec3& o) { return Vec3(turn * o); });
  const auto clip = parse_bvh(back.text(M::rest_motion(2, M::make_skeleton())), "back.bvh");
  ASSERT_TRUE(clip);
  const auto imported = import_bvh_clip(*clip, "back.bvh");
  ASSERT_TRUE(imported) << imported.error().message;
  const M::Kinematics k = M::forward_kinematics(imported->motion, M::make_skeleton());
  const Vec3 pelvis = k.position(0, M::kPelvis);
  EXPECT_NEAR((k.position(0, M::kLeftHip) - pelvis).x(), -0.081175, 1e-6);
  EXPECT_NEAR((k.position(0, M::kLeftFoot) - pelvis).y(), 0.131784, 1e-6);  // toes towards +y
  EXPECT_NEAR((k.position(0, M::kLeftWrist) - pelvis).x(), -0.73355, 1e-6);
}

TEST(BvhImportScale, ScaleFlagOverridesDetection) {
  const M::Motion m = testing::varied_motion(5);
  const auto clip = parse_bvh(bvh_text(m, M::make_skeleton()), "m.bvh");
  ASSERT_TRUE(clip);
  const auto imported = import_bvh_clip(*clip, "m.bvh", {.scale_m_per_unit = 0.5});
  ASSERT_TRUE(imported);
  EXPECT_EQ(imported->unit, "--scale");
  EXPECT_NEAR(imported->motion.root_position(2, 2), 0.5 * m.root_position(2, 2), 1e-6);
}

}  // namespace
}  // namespace dancerl::interchange
