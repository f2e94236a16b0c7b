#include "core/metrics/foot_contact.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/motion/fk.hpp"

namespace dancerl::metrics {
namespace {

// Five frames, every joint at the origin except these (m):
//   root x    0    0    0.01 0.03 0.03     v_x = 0, 0.3, 0.6, 0 m/s   a_x = 9, 9, -18 m/s^2
//   root z    1    1    1    1    0.99     v_z = 0, 0, 0, -0.3         a_z = 0, 0, -9 -> 0
//   |a| = 9, 9, 18 -> a_n = 0.5, 0.5, 1
//   L_Ankle y 0    0    0.01 0.03 0.03     steps (frame t+1 -> t+2): 0.01, 0.02, 0
//   L_Foot  x 0    0    0.03 0.04 0.09     steps 0.03, 0.01, 0.05 (z also moves: ignored)
//   R_Ankle x 0    0    0.02 0.04 0.06     steps 0.02, 0.02, 0.02
//   R_Foot  y 0    0    0.04 0.05 0.08     steps 0.04, 0.01, 0.03
//   m_L = 0.01, 0.01, 0     m_R = 0.02, 0.01, 0.02
//   terms 0.01*0.02*0.5 = 1e-4, 0.01*0.01*0.5 = 5e-5, 0 -> mean 5e-5 -> PFC = 0.5
motion::RowMatrixXd hand_clip() {
  motion::RowMatrixXd p = motion::RowMatrixXd::Zero(5, 72);
  const double root_x[] = {0, 0, 0.01, 0.03, 0.03}, root_z[] = {1, 1, 1, 1, 0.99};
  const double la_y[] = {0, 0, 0.01, 0.03, 0.03}, lf_x[] = {0, 0, 0.03, 0.04, 0.09};
  const double ra_x[] = {0, 0, 0.02, 0.04, 0.06}, rf_y[] = {0, 0, 0.04, 0.05, 0.08};
  for (int f = 0; f < 5; ++f) {
    p(f, 0) = root_x[f];
    p(f, 2) = root_z[f];
    p(f, 3 * motion::kLeftAnkle + 1) = la_y[f];
    p(f, 3 * motion::kLeftFoot + 0) = lf_x[f];
    p(f, 3 * motion::kLeftFoot + 2) = 0.5 * f;
    p(f, 3 * motion::kRightAnkle + 0) = ra_x[f];
    p(f, 3 * motion::kRightFoot + 1) = rf_y[f];
  }
  return p;
}

TEST(FootContact, AgreesWithAHandComputation) {
  const auto r = physical_foot_contact(hand_clip());
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_NEAR(r->pfc, 0.5, 1e-9);
  EXPECT_NEAR(r->max_root_acceleration, 18.0, 1e-9);
  const double a[] = {0.5, 0.5, 1.0}, ml[] = {0.01, 0.01, 0.0}, mr[] = {0.02, 0.01, 0.02};
  for (int t = 0; t < 3; ++t) {
    EXPECT_NEAR(r->root_acceleration[t], a[t], 1e-9);
    EXPECT_NEAR(r->left_displacement[t], ml[t], 1e-12);
    EXPECT_NEAR(r->right_displacement[t], mr[t], 1e-12);
  }
}

TEST(FootContact, UpwardAccelerationCountsDownwardDoesNot) {
  // The root rising at the end instead: a_z = 0, 0, +9, |a_2| = sqrt(18^2 + 9^2) = 20.1246,
  // a_n = 9/20.1246 = 0.447214 (twice), 1; m_L m_R = 2e-4, 1e-4, 0;
  // PFC = 1e4 * (2e-4 + 1e-4) * 0.447214 / 3 = 0.447214.
  motion::RowMatrixXd p = hand_clip();
  p(4, 2) = 1.01;
  const auto r = physical_foot_contact(p);
  ASSERT_TRUE(r.has_value());
  EXPECT_NEAR(r->root_acceleration[0], 9.0 / std::sqrt(18.0 * 18.0 + 81.0), 1e-9);
  EXPECT_NEAR(r->pfc, 1e4 * 3e-4 * 9.0 / std::sqrt(405.0) / 3.0, 1e-9);
}

TEST(FootContact, SkatingScoresHigherThanPlantedFeet) {
  // A bouncing, swaying body (root up and down 5 cm at 2 Hz, sideways 5 cm at 1.5 Hz).
  const auto skeleton = motion::make_skeleton();
  motion::Motion m = motion::rest_motion(90, skeleton);
  for (int f = 0; f < 90; ++f) {
    const double t = f / 30.0;
    m.root_position(f, 0) += 0.05 * std::sin(2 * std::numbers::pi * 1.5 * t);
    m.root_position(f, 2) += 0.05 * std::sin(2 * std::numbers::pi * 2.0 * t);
  }
  // Skating: the feet ride along with the root. Planted: the same clip with both feet held
  // where they started (as if the legs absorbed the sway).
  const motion::RowMatrixXd skating = motion::forward_kinematics(m, skeleton).positions;
  motion::RowMatrixXd planted = skating;
  for (int joint : {motion::kLeftAnkle, motion::kLeftFoot, motion::kRightAnkle, motion::kRightFoot})
    for (int f = 0; f < 90; ++f)
      planted.block<1, 3>(f, 3 * joint) = skating.block<1, 3>(0, 3 * joint);
  const auto s = physical_foot_contact(skating), p = physical_foot_contact(planted);
  ASSERT_TRUE(s.has_value() && p.has_value());
  std::printf("PFC skating %.4f, planted %.4f\n", s->pfc, p->pfc);
  EXPECT_EQ(p->pfc, 0.0);
  EXPECT_GT(s->pfc, 0.3);
}

TEST(FootContact, ConstantVelocityAndBadInput) {
  motion::RowMatrixXd p = motion::RowMatrixXd::Zero(4, 72);
  // Uniform drift: a = 0 up to rounding (0.1 is not a binary fraction, so |a| ~ 1e-13), which
  // normalising by max |a| would blow up to 1 (PFC = 100); below 1e-6 m/s^2 it counts as 0.
  for (int f = 0; f < 4; ++f) p.row(f).setConstant(0.1 * f);
  const auto r = physical_foot_contact(p);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->pfc, 0.0);  // EDGE would give 0/0 or 100
  EXPECT_FALSE(physical_foot_contact(motion::RowMatrixXd::Zero(2, 72)).has_value());
  EXPECT_FALSE(physical_foot_contact(motion::RowMatrixXd::Zero(5, 71)).has_value());
  p(2, 7) = std::nan("");
  const auto bad = physical_foot_contact(p);
  ASSERT_FALSE(bad.has_value());
  EXPECT_NE(bad.error().message.find("PFC"), std::string::npos);
}

}  // namespace
}  // namespace dancerl::metrics
