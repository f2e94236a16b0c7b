#include "synthesis/grounding.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "synthesis/moves.hpp"

namespace dancerl::corpus {
namespace {

FrameIntent standing() {
  FrameIntent f;
  f.pose = neutral_pose(MoveContext{});
  return f;
}

Vec3 ankle(const Grounder& g, const motion::Skeleton& sk, int frame, Side side) {
  return pose_fk(g.poses()[static_cast<size_t>(frame)], g.roots()[static_cast<size_t>(frame)], sk)
      .position[static_cast<size_t>(leg_joints(side).ankle)];
}

TEST(Grounding, PlantedFeetStayWhileThePelvisBouncesAndKneesBendForwards) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  Grounder g(sk, {});
  std::vector<FrameIntent> block;
  for (int i = 0; i < 30; ++i) {
    FrameIntent f = standing();
    f.pelvis_offset = Vec3(0.04 * std::sin(i * 0.3), 0, -0.1 * (1 - std::cos(i * 0.4)) / 2);
    block.push_back(f);
  }
  g.add_block(block);
  const SoleGeometry sole = sole_geometry(sk);
  for (int i = 0; i < g.frames(); ++i) {
    for (const Side s : {kLeft, kRight}) {
      EXPECT_LT((ankle(g, sk, i, s) - ankle(g, sk, 0, s)).norm(), 1e-6);
      EXPECT_NEAR(
          lowest_sole_z(
              sole,
              pose_fk(g.poses()[static_cast<size_t>(i)], g.roots()[static_cast<size_t>(i)], sk), s),
          0.0, 1e-6);
      const Vec3 knee = motion::quat_to_axis_angle(
          g.poses()[static_cast<size_t>(i)].local[static_cast<size_t>(leg_joints(s).knee)]);
      EXPECT_GT(knee.x(), 0.0);
    }
  }
  // The pelvis went down by the offset, and the knees bent for it.
  // (within 3 mm: the pelvis also comes down a little wherever a leg would be straight)
  EXPECT_NEAR(g.roots()[8].z() - g.roots()[0].z(), -0.1 * (1 - std::cos(8 * 0.4)) / 2, 3e-3);
}

TEST(Grounding, AStepLiftsTheFootClearAndPlantsItWhereItLands) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  Grounder g(sk, {});
  std::vector<FrameIntent> block;
  for (int i = 0; i < 40; ++i) {
    FrameIntent f = standing();
    // The left leg swings out sideways over frames 10..19 and stays out.
    const double out = 0.25 * smoothstep((i - 10) / 10.0);
    LegAngles leg{0.07, out, 0.08, 0.15, -0.07};
    set_leg(f.pose, kLeft, leg);
    f.planted = {i < 10 || i >= 20, true};
    f.weight_left = i < 20 ? 0.0 : 0.5;
    block.push_back(f);
  }
  g.add_block(block);
  const SoleGeometry sole = sole_geometry(sk);
  double highest = 0;
  for (int i = 10; i < 20; ++i)
    highest = std::max(highest, lowest_sole_z(sole,
                                              pose_fk(g.poses()[static_cast<size_t>(i)],
                                                      g.roots()[static_cast<size_t>(i)], sk),
                                              kLeft));
  EXPECT_GT(highest, 0.03) << "the swinging foot clears the floor";
  const Vec3 before = ankle(g, sk, 9, kLeft), landed = ankle(g, sk, 20, kLeft);
  EXPECT_GT(landed.x() - before.x(), 0.15) << "it landed out to the left";
  for (int i = 20; i < 40; ++i) EXPECT_LT((ankle(g, sk, i, kLeft) - landed).norm(), 1e-6);
  for (int i = 0; i < 40; ++i)
    EXPECT_LT((ankle(g, sk, i, kRight) - ankle(g, sk, 0, kRight)).norm(), 1e-6);
}

TEST(Grounding, FlightFollowsABallisticParabola) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  Grounder g(sk, {});
  std::vector<FrameIntent> block;
  for (int i = 0; i < 30; ++i) {
    FrameIntent f = standing();
    f.airborne = i >= 10 && i < 20;
    block.push_back(f);
  }
  g.add_block(block);
  const double dt = 1.0 / 30.0;
  for (int i = 10; i < 19; ++i) {
    const double second = g.roots()[static_cast<size_t>(i + 1)].z() -
                          2 * g.roots()[static_cast<size_t>(i)].z() +
                          g.roots()[static_cast<size_t>(i - 1)].z();
    EXPECT_NEAR(second / (dt * dt), -9.81, 1e-6);
  }
  // Flight time 11 frames: the apex is g T^2 / 8 above take-off.
  EXPECT_NEAR(g.roots()[14].z() - g.roots()[9].z(), 9.81 * (5 * dt) * (6 * dt) / 2, 1e-9);
  const SoleGeometry sole = sole_geometry(sk);
  const PoseFk apex = pose_fk(g.poses()[14], g.roots()[14], sk);
  EXPECT_GT(std::min(lowest_sole_z(sole, apex, kLeft), lowest_sole_z(sole, apex, kRight)), 0.1);
}

TEST(Grounding, SkateWindowMakesThePlantedFeetGlide) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  GroundingConfig config;
  config.skate.push_back({10, 30, Vec2(0.6, 0.0)});
  Grounder g(sk, config);
  g.add_block(std::vector<FrameIntent>(40, standing()));
  const double moved = ankle(g, sk, 35, kLeft).x() - ankle(g, sk, 5, kLeft).x();
  // 20 frames at 0.6 m/s with 5-frame ramps at both ends.
  EXPECT_GT(moved, 0.25);
  EXPECT_LT(moved, 0.4);
  EXPECT_GT(ankle(g, sk, 20, kLeft).x() - ankle(g, sk, 19, kLeft).x(), 0.019);
}

}  // namespace
}  // namespace dancerl::corpus
