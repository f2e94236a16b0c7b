#include "synthesis/artifacts.hpp"

#include <gtest/gtest.h>

#include <array>

#include "core/motion/fk.hpp"
#include "tests/synthesis/checks.hpp"

namespace dancerl::corpus {
namespace {

struct Made {
  Dance dance;
  ArtifactPlan plan;
  motion::Motion motion;
};

Made dance_with(std::span<const std::string_view> types, uint64_t seed) {
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  DanceRequest r;
  r.track = make_track_spec(seed, 1, Style::kHipHop);
  r.dancer = make_dancer(seed, 2);
  r.seed = seed;
  const int frames = static_cast<int>(std::floor(r.track.duration_s * r.fps));
  Rng rng(seed);
  Made m;
  m.plan = plan_artifacts(types, frames, r.fps, rng);
  r.no_flight = m.plan.no_flight;
  r.skate = m.plan.skate;
  m.dance = synthesize_dance(r, sk);
  apply_artifacts(m.dance, m.plan, sk);
  m.motion = to_motion(m.dance.poses, m.dance.roots, m.dance.fps);
  return m;
}

TEST(Artifacts, PlansAreInsideTheClipAndApart) {
  Rng rng(1);
  const std::array<std::string_view, 3> types = {kArmThroughBody, kFootSkate, kFloating};
  for (int i = 0; i < 50; ++i) {
    const ArtifactPlan plan = plan_artifacts(types, 900, 30.0, rng);
    ASSERT_EQ(plan.labels.size(), 3u);
    for (size_t k = 0; k < plan.labels.size(); ++k) {
      const ArtifactLabel& a = plan.labels[k];
      EXPECT_GE(a.start_frame, 45);
      EXPECT_LE(a.end_frame, 900 - 45);
      EXPECT_GE(a.end_frame - a.start_frame, 30);
      if (k > 0) {
        EXPECT_GE(a.start_frame, plan.labels[k - 1].end_frame);
      }
    }
    EXPECT_EQ(plan.skate.size(), 1u);
    EXPECT_EQ(plan.no_flight.size(), 2u);
  }
}

TEST(Artifacts, FloatingLiftsBothFeetWellOffTheFloor) {
  const std::array<std::string_view, 1> types = {kFloating};
  const Made m = dance_with(types, 21);
  ASSERT_EQ(m.plan.labels.size(), 1u);
  const ArtifactLabel& a = m.plan.labels[0];
  EXPECT_GE(a.magnitude, 0.2);
  EXPECT_LE(a.magnitude, 0.4);
  const testing::FootStats in =
      testing::foot_stats(m.motion, motion::make_skeleton(1.70), a.start_frame, a.end_frame);
  int up = 0;
  for (const double z : in.lowest_sole) up += z > 0.15;
  EXPECT_GE(up, (a.end_frame - a.start_frame) / 2) << "both feet > 0.15 m for most of the event";
  for (size_t f = 0; f < m.dance.airborne.size(); ++f) {
    if (static_cast<int>(f) >= a.start_frame - 20 && static_cast<int>(f) < a.end_frame + 20) {
      EXPECT_FALSE(m.dance.airborne[f]) << "no jump explains it";
    }
  }
}

TEST(Artifacts, ArmThroughBodyPutsTheHandInsideTheTorsoOrHead) {
  const std::array<std::string_view, 2> types = {kArmThroughBody, kArmThroughBody};
  int torso = 0, head = 0;
  for (uint64_t seed = 30; seed < 40 && (torso == 0 || head == 0); ++seed) {
    const Made m = dance_with(types, seed);
    const motion::Kinematics k = motion::forward_kinematics(m.motion, motion::make_skeleton(1.70));
    for (const ArtifactLabel& a : m.plan.labels) {
      const int hand = a.part == "left_arm" ? motion::kLeftHand : motion::kRightHand;
      int inside = 0;
      for (int f = a.start_frame; f < a.end_frame; ++f) {
        const Eigen::Vector3d p = k.position(f, hand);
        if (a.target == "torso") {
          inside += testing::distance_to_torso_axis(k, f, p) < 0.08;  // torso half-depth ~0.1 m
        } else {
          const Eigen::Vector3d centre =
              k.position(f, motion::kHead) +
              k.global_rotation(f, motion::kHead) * Eigen::Vector3d(0, 0, 0.09);
          inside += (p - centre).norm() < 0.06;  // head radius ~0.09 m
        }
      }
      EXPECT_GE(inside, (a.end_frame - a.start_frame) / 2) << a.part << " into " << a.target;
      (a.target == "torso" ? torso : head)++;
      // Before and after the event the hand is well outside the torso axis.
      if (a.target == "torso") {
        EXPECT_GT(testing::distance_to_torso_axis(k, a.start_frame - 5,
                                                  k.position(a.start_frame - 5, hand)),
                  0.1);
      }
    }
  }
  EXPECT_GT(torso, 0);
  EXPECT_GT(head, 0);
}

TEST(Artifacts, FootSkateMakesWeightBearingFeetSlide) {
  const std::array<std::string_view, 1> types = {kFootSkate};
  const Made m = dance_with(types, 23);
  ASSERT_EQ(m.plan.labels.size(), 1u);
  const ArtifactLabel& a = m.plan.labels[0];
  const motion::Skeleton sk = motion::make_skeleton(1.70);
  const testing::FootStats in = testing::foot_stats(m.motion, sk, a.start_frame, a.end_frame);
  EXPECT_GT(in.max_support_slide, 0.014);
  EXPECT_GT(in.slides, 10);
  const testing::FootStats before = testing::foot_stats(m.motion, sk, 0, a.start_frame);
  EXPECT_EQ(before.slides, 0);
}

}  // namespace
}  // namespace dancerl::corpus
