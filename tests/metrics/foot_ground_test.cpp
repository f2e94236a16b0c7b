#include "core/metrics/foot_ground.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/motion/skeleton.hpp"

namespace dancerl::metrics {
namespace {

// Four frames, every joint at height 1 m except these (m):
//   frame 0: L_Foot 0.05, R_Foot 0.08   lowest 0.05  -> floating 5 cm
//   frame 1: R_Ankle -0.02, L_Foot 0.01 lowest -0.02 -> penetration 2 cm
//   frame 2: Pelvis 0.00 (a body lying on the floor) lowest 0 -> 0
//   frame 3: every joint 1 m (a jump)    lowest 1    -> floating 100 cm
//   FGD = (5 + 2 + 0 + 100) / 4 = 26.75 cm, penetration 0.5 cm, floating 26.25 cm
motion::RowMatrixXd hand_clip() {
  motion::RowMatrixXd p = motion::RowMatrixXd::Zero(4, 72);
  for (int f = 0; f < 4; ++f)
    for (int j = 0; j < 24; ++j) p(f, 3 * j + 2) = 1.0;
  p(0, 3 * motion::kLeftFoot + 2) = 0.05;
  p(0, 3 * motion::kRightFoot + 2) = 0.08;
  p(1, 3 * motion::kRightAnkle + 2) = -0.02;
  p(1, 3 * motion::kLeftFoot + 2) = 0.01;
  p(2, 2) = 0.0;
  p(2, 0) = 7.0;  // horizontal position does not matter
  return p;
}

TEST(FootGround, AgreesWithAHandComputation) {
  auto r = foot_ground_deviation(hand_clip());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_NEAR(r->fgd_cm, 26.75, 1e-12);
  EXPECT_NEAR(r->penetration_cm, 0.5, 1e-12);
  EXPECT_NEAR(r->floating_cm, 26.25, 1e-12);
  ASSERT_EQ(r->lowest_height_m.size(), 4u);
  EXPECT_NEAR(r->lowest_height_m[0], 0.05, 1e-15);
  EXPECT_NEAR(r->lowest_height_m[1], -0.02, 1e-15);
  EXPECT_NEAR(r->lowest_height_m[2], 0.0, 1e-15);
  EXPECT_NEAR(r->lowest_height_m[3], 1.0, 1e-15);
}

// A raised floor: the same clip against a ground at 0.05 m. Lowest heights -> 0, -0.07,
// -0.05, 0.95: FGD = (0 + 7 + 5 + 95) / 4 = 26.75 cm, penetration 3 cm, floating 23.75 cm.
TEST(FootGround, GroundHeightShiftsBothSides) {
  auto r = foot_ground_deviation(hand_clip(), {.ground_height_m = 0.05});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_NEAR(r->fgd_cm, 26.75, 1e-12);
  EXPECT_NEAR(r->penetration_cm, 3.0, 1e-12);
  EXPECT_NEAR(r->floating_cm, 23.75, 1e-12);
}

TEST(FootGround, BadInputIsAnErrorNamingTheMetric) {
  motion::RowMatrixXd p = hand_clip();
  p(1, 5) = std::nan("");
  auto r = foot_ground_deviation(p);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("foot-ground"), std::string::npos) << r.error().message;
  EXPECT_FALSE(foot_ground_deviation(motion::RowMatrixXd::Zero(3, 70)));
  EXPECT_FALSE(foot_ground_deviation(hand_clip(), {.ground_height_m = INFINITY}));
}

}  // namespace
}  // namespace dancerl::metrics
