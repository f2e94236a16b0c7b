#include "synthesis/pose.hpp"

#include <gtest/gtest.h>

#include "core/motion/fk.hpp"
#include "synthesis/rng.hpp"

namespace dancerl::corpus {
namespace {

using motion::Skeleton;

Pose random_pose(Rng& rng) {
  Pose p;
  for (auto& q : p.local)
    q = motion::axis_angle_to_quat(Vec3(rng.normal(), rng.normal(), rng.normal()) * 0.5);
  return p;
}

TEST(Pose, FkMatchesTheMotionLibrary) {
  const Skeleton sk = motion::make_skeleton(1.70);
  Rng rng(3);
  std::vector<Pose> poses;
  std::vector<Vec3> roots;
  for (int f = 0; f < 5; ++f) {
    poses.push_back(random_pose(rng));
    roots.push_back(Vec3(rng.normal(), rng.normal(), 1.0));
  }
  const motion::Motion m = to_motion(poses, roots, 30.0);
  const motion::Kinematics k = motion::forward_kinematics(m, sk);
  for (int f = 0; f < 5; ++f) {
    const PoseFk fk = pose_fk(poses[static_cast<size_t>(f)], roots[static_cast<size_t>(f)], sk);
    for (int j = 0; j < motion::kNumJoints; ++j)
      EXPECT_LT((fk.position[static_cast<size_t>(j)] - k.position(f, j)).norm(), 1e-9) << j;
  }
}

// The sign conventions the moves rely on (pose.hpp's table), checked against FK.
TEST(Pose, LegsBendTheAnatomicalWay) {
  const Skeleton sk = motion::make_skeleton(1.70);
  Pose p;
  set_leg(p, kLeft, {0.0, 0.0, 0.0, 1.0, 0.0});  // knee flexed
  PoseFk fk = pose_fk(p, Vec3(0, 0, 1), sk);
  EXPECT_GT(fk.position[motion::kLeftAnkle].y(), fk.position[motion::kLeftKnee].y() + 0.2)
      << "a flexed knee puts the ankle behind it (+y is backwards)";
  set_leg(p, kLeft, {0.8, 0.0, 0.0, 0.0, 0.0});  // hip flexed
  fk = pose_fk(p, Vec3(0, 0, 1), sk);
  EXPECT_LT(fk.position[motion::kLeftKnee].y(), -0.2) << "hip flexion moves the knee forwards";
  set_leg(p, kRight, {0.0, 0.4, 0.0, 0.0, 0.0});  // right hip abducted
  fk = pose_fk(p, Vec3(0, 0, 1), sk);
  EXPECT_LT(fk.position[motion::kRightAnkle].x(), fk.position[motion::kRightHip].x() - 0.1)
      << "abduction moves the right foot further right (-x)";
  set_leg(p, kLeft, {0.0, 0.0, 0.0, 0.0, 0.6});  // toes pointed
  fk = pose_fk(p, Vec3(0, 0, 1), sk);
  EXPECT_LT(fk.position[motion::kLeftFoot].z(), fk.position[motion::kLeftAnkle].z() - 0.06);
}

TEST(Pose, ArmsPointWhereAskedAndElbowsFlexTowardsTheHint) {
  const Skeleton sk = motion::make_skeleton(1.70);
  for (const Side side : {kLeft, kRight}) {
    const int shoulder = side == kLeft ? motion::kLeftShoulder : motion::kRightShoulder;
    const int elbow = side == kLeft ? motion::kLeftElbow : motion::kRightElbow;
    const int wrist = side == kLeft ? motion::kLeftWrist : motion::kRightWrist;
    for (const Vec3& d : {Vec3(0, 0, -1), Vec3(0, 1, 0), Vec3(0.5, 0.3, 0.8), Vec3(1, 0, 0)}) {
      Pose p;
      set_arm(p, side, d, 0.0, Vec3(0, 1, 0));
      const PoseFk fk = pose_fk(p, Vec3(0, 0, 1), sk);
      const Vec3 upper =
          (fk.position[static_cast<size_t>(elbow)] - fk.position[static_cast<size_t>(shoulder)])
              .normalized();
      EXPECT_LT((upper - from_side(side, d).normalized()).norm(), 1e-9);
    }
    // Arm forwards, elbow flexed 90 degrees with the hint "up": the forearm points up.
    Pose p;
    set_arm(p, side, Vec3(0, 1, 0), 1.5707963, Vec3(0, 0, 1));
    PoseFk fk = pose_fk(p, Vec3(0, 0, 1), sk);
    Vec3 fore = (fk.position[static_cast<size_t>(wrist)] - fk.position[static_cast<size_t>(elbow)])
                    .normalized();
    EXPECT_GT(fore.z(), 0.99);
    // Arm down, hint forwards: the forearm comes forwards (-y), never backwards.
    set_arm(p, side, Vec3(0, 0, -1), 1.2, Vec3(0, 1, 0));
    fk = pose_fk(p, Vec3(0, 0, 1), sk);
    fore = (fk.position[static_cast<size_t>(wrist)] - fk.position[static_cast<size_t>(elbow)])
               .normalized();
    EXPECT_LT(fore.y(), -0.9);
    // The elbow's rotation is a hinge about -z (left) / +z (right), flexed >= 0.
    const Vec3 aa = motion::quat_to_axis_angle(p.local[static_cast<size_t>(elbow)]);
    EXPECT_NEAR(aa.z(), -side_sign(side) * 1.2, 1e-9);
  }
}

TEST(Pose, MirrorReflectsTheBody) {
  const Skeleton sk = motion::make_skeleton(1.70);
  Rng rng(5);
  const Pose p = random_pose(rng);
  const PoseFk a = pose_fk(p, Vec3(0.3, 0.2, 1.0), sk);
  const PoseFk b = pose_fk(mirror(p), Vec3(-0.3, 0.2, 1.0), sk);
  for (int j = 0; j < motion::kNumJoints; ++j) {
    const Vec3 pa = a.position[static_cast<size_t>(motion::kMirror[static_cast<size_t>(j)])];
    const Vec3 pb = b.position[static_cast<size_t>(j)];
    EXPECT_LT((Vec3(-pa.x(), pa.y(), pa.z()) - pb).norm(), 1e-9) << j;
  }
}

TEST(Pose, TrunkAndHeadHelpersBendForwards) {
  const Skeleton sk = motion::make_skeleton(1.70);
  Pose p;
  set_trunk(p, 0.5, 0, 0);
  const PoseFk fk = pose_fk(p, Vec3(0, 0, 1), sk);
  EXPECT_LT(fk.position[motion::kNeck].y(), -0.1);
  Pose q;
  set_trunk(q, 0, 0.5, 0);
  EXPECT_GT(pose_fk(q, Vec3(0, 0, 1), sk).position[motion::kNeck].x(), 0.1)
      << "left bend goes to +x";
}

TEST(Pose, RampsAndAccents) {
  EXPECT_DOUBLE_EQ(smoothstep(-1), 0.0);
  EXPECT_DOUBLE_EQ(smoothstep(0.5), 0.5);
  EXPECT_DOUBLE_EQ(smoothstep(2), 1.0);
  EXPECT_DOUBLE_EQ(accent(0.0), 1.0);
  EXPECT_NEAR(accent(0.5), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(window(0.5, 0.4, 0.6, 0.1), 1.0);
  EXPECT_DOUBLE_EQ(window(0.2, 0.4, 0.6, 0.1), 0.0);
}

}  // namespace
}  // namespace dancerl::corpus
