#include "synthesis/ik.hpp"

#include <gtest/gtest.h>

#include "synthesis/rng.hpp"

namespace dancerl::corpus {
namespace {

TEST(Ik, LegReachesReachableTargetsWithAnAnatomicalKnee) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  Rng rng(11);
  for (int i = 0; i < 200; ++i) {
    Pose p;
    set_leg(p, kLeft,
            {rng.uniform(-0.3, 0.8), rng.uniform(-0.2, 0.3), 0.0, rng.uniform(0.0, 1.0), 0.0});
    const Vec3 root(0, 0, 0.9);
    const Vec3 hip = pose_fk(p, root, sk).position[motion::kLeftHip];
    // Targets around the foot's reach: 0.35 .. 0.8 m from the hip, mostly below it.
    const Vec3 dir = Vec3(rng.uniform(-0.5, 0.5), rng.uniform(-0.6, 0.6), -1.0).normalized();
    const Vec3 target = hip + rng.uniform(0.35, 0.8) * dir;
    EXPECT_LT(solve_leg(p, kLeft, root, sk, target), 1e-12);
    const PoseFk fk = pose_fk(p, root, sk);
    EXPECT_LT((fk.position[motion::kLeftAnkle] - target).norm(), 1e-6);
    const Vec3 knee = motion::quat_to_axis_angle(p.local[motion::kLeftKnee]);
    EXPECT_GE(knee.x(), 0.0);
    EXPECT_NEAR(knee.y(), 0.0, 1e-12);
    EXPECT_NEAR(knee.z(), 0.0, 1e-12);
  }
}

TEST(Ik, OutOfReachReportsTheShortfall) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  Pose p;
  const Vec3 root(0, 0, 0.9);
  const Vec3 hip = pose_fk(p, root, sk).position[motion::kRightHip];
  const double leg =
      sk.offsets.row(motion::kRightKnee).norm() + sk.offsets.row(motion::kRightAnkle).norm();
  EXPECT_NEAR(solve_leg(p, kRight, root, sk, hip + Vec3(0, 0, -(leg + 0.1))), 0.1, 1e-3);
}

TEST(Ik, TwistKeepsTheAnkleAndTurnsTheLegLikeAYaw) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  Pose p;
  set_leg(p, kLeft, {0.1, 0.0, 0.0, 0.2, -0.1});
  const Vec3 root(0, 0, 0.9);
  const PoseFk before = pose_fk(p, root, sk);
  twist_leg(p, kLeft, root, sk, 0.4);
  const PoseFk after = pose_fk(p, root, sk);
  EXPECT_LT((after.position[motion::kLeftAnkle] - before.position[motion::kLeftAnkle]).norm(),
            1e-9);
  EXPECT_NEAR(wrap_angle(forward_yaw(after.global[motion::kLeftKnee]) -
                         forward_yaw(before.global[motion::kLeftKnee])),
              0.4, 0.02);
}

TEST(Ik, ArmReachesTheChestWithAFlexedElbow) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  for (const Side side : {kLeft, kRight}) {
    Pose p;
    set_arm(p, side, Vec3(0.3, 0.2, -0.9), 0.4, Vec3(0, 1, 0));
    const Vec3 root(0, 0, 0.9);
    const PoseFk fk = pose_fk(p, root, sk);
    const Vec3 target = 0.5 * (fk.position[motion::kSpine2] + fk.position[motion::kSpine3]);
    EXPECT_LT(solve_arm(p, side, root, sk, target), 1e-12);
    const int hand = side == kLeft ? motion::kLeftHand : motion::kRightHand;
    const int elbow = side == kLeft ? motion::kLeftElbow : motion::kRightElbow;
    EXPECT_LT((pose_fk(p, root, sk).position[static_cast<size_t>(hand)] - target).norm(), 1e-6);
    const Vec3 aa = motion::quat_to_axis_angle(p.local[static_cast<size_t>(elbow)]);
    EXPECT_GT(-side_sign(side) * aa.z(), 1.5) << "strongly flexed, the anatomical way";
  }
}

TEST(Ik, RestPoseSolesTouchTheFloor) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  const SoleGeometry sole = sole_geometry(sk);
  const PoseFk fk = pose_fk(Pose(), sk.offsets.row(0).transpose(), sk);
  EXPECT_NEAR(lowest_sole_z(sole, fk, kLeft), 0.0, 1e-9);
  EXPECT_NEAR(lowest_sole_z(sole, fk, kRight), 0.0, 1e-9);
  // Pointing the toes lowers the toe tip below the ball.
  Pose p;
  set_leg(p, kLeft, {0, 0, 0, 0, 0.5});
  EXPECT_LT(lowest_sole_z(sole, pose_fk(p, sk.offsets.row(0).transpose(), sk), kLeft), -0.03);
}

}  // namespace
}  // namespace dancerl::corpus
