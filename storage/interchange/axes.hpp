#pragma once
// Axis and rotation conventions of the interchange formats (README.md beside this file).
//
// Ours (core/motion): z up, metres, the rest pose faces -y with its left side towards +x.
// BVH and glTF: y up; the rest pose then faces +z with its left towards +x, which is
// glTF's own convention (+y up, +z forward, -x right) and SMPL's native frame.
// With C = Rx(-90 deg):  v_yup = C v_ours = (x, z, -y),  R_yup = C R C^T.
// The conversions are permutations with a sign, so they are exact in floating point.

#include <array>
#include <string>

#include "core/motion/rotation.hpp"

namespace dancerl::interchange {

using motion::Mat3;
using motion::Vec3;

// C = Rx(-90 deg).
Mat3 y_up_from_ours();
inline Vec3 to_y_up(const Vec3& v) {
  return {v.x(), v.z(), -v.y()};
}
inline Vec3 from_y_up(const Vec3& v) {
  return {v.x(), -v.z(), v.y()};
}
Mat3 rotation_to_y_up(const Mat3& r);    // C R C^T
Mat3 rotation_from_y_up(const Mat3& r);  // C^T R C

enum class Axis { kX = 0, kY = 1, kZ = 2 };
char axis_letter(Axis axis);  // 'X', 'Y', 'Z'

// Active rotation by `radians` about a coordinate axis.
Mat3 axis_rotation(Axis axis, double radians);

// Three distinct axes: R = R_order[0](e0) R_order[1](e1) R_order[2](e2), which is how a BVH
// CHANNELS line "Zrotation Xrotation Yrotation" composes (order {Z, X, Y}).
using EulerOrder = std::array<Axis, 3>;
Mat3 euler_to_matrix(const EulerOrder& order, const Vec3& radians);

// Angles (radians) with R = euler_to_matrix(order, angles); the middle angle is in
// [-pi/2, pi/2] and at gimbal lock the last angle is 0. Exact up to rounding everywhere.
Vec3 matrix_to_euler(const EulerOrder& order, const Mat3& r);

// The same rotation's angles chosen closest to `previous` (the other Tait-Bryan solution
// (e0 + pi, pi - e1, e2 + pi) and every 2 pi shift are considered), so that the curves of a
// clip are continuous instead of jumping by 360 deg or flipping at +-90 deg.
Vec3 matrix_to_euler_near(const EulerOrder& order, const Mat3& r, const Vec3& previous);

}  // namespace dancerl::interchange
