#include "storage/interchange/axes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

namespace dancerl::interchange {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Axes, OursToYUpKeepsLeftAndTurnsUpAndFacing) {
  // Ours: z up, the body faces -y, left +x. BVH / glTF: y up, faces +z, left +x.
  EXPECT_EQ(to_y_up(Vec3(0, 0, 1)), Vec3(0, 1, 0));
  EXPECT_EQ(to_y_up(Vec3(0, -1, 0)), Vec3(0, 0, 1));
  EXPECT_EQ(to_y_up(Vec3(1, 0, 0)), Vec3(1, 0, 0));
  EXPECT_EQ(from_y_up(to_y_up(Vec3(0.1, -2.5, 7))), Vec3(0.1, -2.5, 7));
  const Mat3 c = y_up_from_ours();
  EXPECT_TRUE(c.isApprox(axis_rotation(Axis::kX, -kPi / 2), 1e-15));
  const Vec3 v(0.3, -0.2, 0.9);
  EXPECT_EQ(c * v, to_y_up(v));
}

TEST(Axes, RotationsConjugateSoThatRotatedVectorsAgree) {
  const Mat3 r = Eigen::AngleAxisd(0.9, Vec3(0.2, -0.5, 0.8).normalized()).toRotationMatrix();
  const Vec3 v(0.4, 0.1, -0.7);
  EXPECT_LT((rotation_to_y_up(r) * to_y_up(v) - to_y_up(r * v)).norm(), 1e-15);
  EXPECT_LT((rotation_from_y_up(rotation_to_y_up(r)) - r).norm(), 1e-15);
  // Turning about our up axis (z) is turning about theirs (y).
  EXPECT_LT((rotation_to_y_up(axis_rotation(Axis::kZ, 0.5)) - axis_rotation(Axis::kY, 0.5)).norm(),
            1e-15);
}

TEST(Axes, ComposesInChannelOrder) {
  // "Zrotation Xrotation Yrotation" = Rz * Rx * Ry.
  const EulerOrder zxy = {Axis::kZ, Axis::kX, Axis::kY};
  const Mat3 expected =
      axis_rotation(Axis::kZ, 0.3) * axis_rotation(Axis::kX, -0.7) * axis_rotation(Axis::kY, 1.9);
  EXPECT_LT((euler_to_matrix(zxy, Vec3(0.3, -0.7, 1.9)) - expected).norm(), 1e-15);
}

TEST(Axes, DecomposesEveryOrderIncludingGimbalLock) {
  const std::array<EulerOrder, 6> orders = {{{Axis::kX, Axis::kY, Axis::kZ},
                                             {Axis::kX, Axis::kZ, Axis::kY},
                                             {Axis::kY, Axis::kX, Axis::kZ},
                                             {Axis::kY, Axis::kZ, Axis::kX},
                                             {Axis::kZ, Axis::kX, Axis::kY},
                                             {Axis::kZ, Axis::kY, Axis::kX}}};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (const EulerOrder& order : orders) {
    for (int trial = 0; trial < 500; ++trial) {
      Vec3 e(angle(rng), angle(rng) / 2, angle(rng));
      if (trial % 5 == 0) e[1] = (trial % 10 == 0 ? 1 : -1) * kPi / 2;  // exactly locked
      if (trial % 7 == 0) e[1] = kPi / 2 - 1e-9;                        // nearly locked
      const Mat3 r = euler_to_matrix(order, e);
      const Vec3 back = matrix_to_euler(order, r);
      ASSERT_LT((euler_to_matrix(order, back) - r).norm(), 1e-9) << trial;
      ASSERT_LE(std::abs(back[1]), kPi / 2 + 1e-12);
      // The solution nearest another set of angles is the same rotation.
      const Vec3 previous(angle(rng) * 3, angle(rng) * 3, angle(rng) * 3);
      const Vec3 near = matrix_to_euler_near(order, r, previous);
      ASSERT_LT((euler_to_matrix(order, near) - r).norm(), 1e-9) << trial;
    }
  }
}

TEST(Axes, NearestSolutionKeepsCurvesContinuous) {
  // A turn about Z from 0 to 3 turns: the principal angle wraps at 180 deg, the near one
  // keeps counting; an X flexion through 90 deg flips to the other solution and back.
  const EulerOrder zxy = {Axis::kZ, Axis::kX, Axis::kY};
  Vec3 previous = Vec3::Zero();
  for (int k = 1; k <= 300; ++k) {
    const double z = 6 * kPi * k / 300.0;
    const Vec3 e = matrix_to_euler_near(zxy, euler_to_matrix(zxy, Vec3(z, 0.2, -0.1)), previous);
    ASSERT_NEAR(e[0], z, 1e-9);
    previous = e;
  }
  previous = Vec3::Zero();
  for (int k = 1; k <= 200; ++k) {
    const double x = 2.6 * k / 200.0;  // up to 149 deg
    const Vec3 e = matrix_to_euler_near(zxy, euler_to_matrix(zxy, Vec3(0, x, 0)), previous);
    ASSERT_LT((e - previous).norm(), 0.1) << "jump at " << x;
    previous = e;
  }
}

}  // namespace
}  // namespace dancerl::interchange
