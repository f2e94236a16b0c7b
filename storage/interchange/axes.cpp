#include "storage/interchange/axes.hpp"

#include <cmath>
#include <numbers>

namespace dancerl::interchange {
namespace {

int index(Axis a) {
  return static_cast<int>(a);
}

// +1 when (i, j, k) is a cyclic permutation of (0, 1, 2), else -1: e_i x e_j = s e_k.
double parity(const EulerOrder& order) {
  const int i = index(order[0]), j = index(order[1]);
  return (j - i + 3) % 3 == 1 ? 1.0 : -1.0;
}

// x + 2 pi n closest to target.
double nearest_turn(double x, double target) {
  const double two_pi = 2.0 * std::numbers::pi;
  return x + two_pi * std::round((target - x) / two_pi);
}

}  // namespace

Mat3 y_up_from_ours() {
  Mat3 c;
  c << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return c;
}

// Written as index shuffles rather than products so that no rounding enters.
Mat3 rotation_to_y_up(const Mat3& r) {
  const Mat3 c = y_up_from_ours();
  return c * r * c.transpose();
}

Mat3 rotation_from_y_up(const Mat3& r) {
  const Mat3 c = y_up_from_ours();
  return c.transpose() * r * c;
}

char axis_letter(Axis axis) {
  return "XYZ"[index(axis)];
}

Mat3 axis_rotation(Axis axis, double radians) {
  return Eigen::AngleAxisd(radians, Vec3::Unit(index(axis))).toRotationMatrix();
}

Mat3 euler_to_matrix(const EulerOrder& order, const Vec3& radians) {
  return axis_rotation(order[0], radians[0]) * axis_rotation(order[1], radians[1]) *
         axis_rotation(order[2], radians[2]);
}

// Tait-Bryan R = R_i(a) R_j(b) R_k(c), s = parity of (i, j, k):
//   R[i][k] = s sin b,  (-s R[j][k], R[k][k]) = cos b (sin a, cos a),
//   (-s R[i][j], R[i][i]) = cos b (sin c, cos c).
// At gimbal lock (cos b ~ 0) take c = 0: column j is R_i(a) e_j, so
//   (s R[k][j], R[j][j]) = (sin a, cos a).
Vec3 matrix_to_euler(const EulerOrder& order, const Mat3& r) {
  const int i = index(order[0]), j = index(order[1]), k = index(order[2]);
  const double s = parity(order);
  const double cos_b = std::hypot(r(i, i), r(i, j));
  const double b = std::atan2(s * r(i, k), cos_b);
  if (cos_b < 1e-12) return {std::atan2(s * r(k, j), r(j, j)), b, 0.0};
  return {std::atan2(-s * r(j, k), r(k, k)), b, std::atan2(-s * r(i, j), r(i, i))};
}

Vec3 matrix_to_euler_near(const EulerOrder& order, const Mat3& r, const Vec3& previous) {
  const Vec3 first = matrix_to_euler(order, r);
  const Vec3 second(first[0] + std::numbers::pi, std::numbers::pi - first[1],
                    first[2] + std::numbers::pi);
  Vec3 best = first;
  double best_distance = INFINITY;
  for (const Vec3& candidate : {first, second}) {
    Vec3 shifted;
    for (int c = 0; c < 3; ++c) shifted[c] = nearest_turn(candidate[c], previous[c]);
    const double distance = (shifted - previous).squaredNorm();
    if (distance < best_distance) {
      best_distance = distance;
      best = shifted;
    }
  }
  return best;
}

}  // namespace dancerl::interchange
