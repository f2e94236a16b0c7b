#include "synthesis/clearance.hpp"

#include <gtest/gtest.h>

#include "synthesis/ik.hpp"
#include "synthesis/moves.hpp"

namespace dancerl::corpus {
namespace {

TEST(Clearance, OverlapOfCapsules) {
  const Capsule a{Vec3(0, 0, 0), Vec3(1, 0, 0), 0.1};
  const Capsule b{Vec3(0.5, 0.15, -1), Vec3(0.5, 0.15, 1), 0.1};
  Vec3 on_a, on_b;
  EXPECT_NEAR(overlap(a, b, &on_a, &on_b), 0.05, 1e-12);
  EXPECT_LT((on_a - Vec3(0.5, 0, 0)).norm(), 1e-12);
  EXPECT_LT((on_b - Vec3(0.5, 0.15, 0)).norm(), 1e-12);
  const Capsule far{Vec3(3, 0, 0), Vec3(3, 0, 0), 0.1};
  EXPECT_NEAR(overlap(a, far), 0.2 - 2.0, 1e-12);
}

TEST(Clearance, TheNeutralStanceIsClear) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  const Pose p = neutral_pose(MoveContext{});
  EXPECT_LT(deepest_intrusion(pose_fk(p, Vec3(0, 0, 0.88), sk), sk).depth, 0.0);
}

TEST(Clearance, SeparateArmsPushesAHandOutOfTheChest) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  const Vec3 root(0, 0, 0.88);
  Pose p = neutral_pose(MoveContext{});
  const PoseFk fk = pose_fk(p, root, sk);
  solve_arm(p, kLeft, root, sk,
            0.5 * (fk.position[motion::kSpine2] + fk.position[motion::kSpine3]));
  const Intrusion before = deepest_intrusion(pose_fk(p, root, sk), sk);
  EXPECT_GT(before.depth, 0.05);
  EXPECT_NE(before.what.find("left"), std::string::npos) << before.what;
  EXPECT_LT(separate_arms(p, root, sk), 1e-3);
  EXPECT_LT(deepest_intrusion(pose_fk(p, root, sk), sk).depth, 1e-3);
  // The elbow still bends its own way.
  EXPECT_LE(motion::quat_to_axis_angle(p.local[motion::kLeftElbow]).z(), 1e-9);
}

}  // namespace
}  // namespace dancerl::corpus
