#include "core/metrics/foot_contact.hpp"

#include <algorithm>

namespace dancerl::metrics {

Result<FootContactResult> physical_foot_contact(const RowMatrixXd& positions, double fps) {
  if (auto ok = check_positions(positions, 3, "PFC"); !ok) return std::unexpected(ok.error());
  if (!(fps > 0)) return fail("PFC: fps must be positive");
  const double dt = 1.0 / fps;
  const int steps = static_cast<int>(positions.rows()) - 2;
  FootContactResult r;
  r.root_acceleration.resize(steps);
  r.left_displacement.resize(steps);
  r.right_displacement.resize(steps);

  double max_a = 0;
  for (int t = 0; t < steps; ++t) {
    const Vec3 v0 = (joint_position(positions, t + 1, 0) - joint_position(positions, t, 0)) / dt;
    const Vec3 v1 =
        (joint_position(positions, t + 2, 0) - joint_position(positions, t + 1, 0)) / dt;
    Vec3 a = (v1 - v0) / dt;
    a.z() = std::max(a.z(), 0.0);  // falling (gravity) is free; only upward pushes need feet
    r.root_acceleration[t] = a.norm();
    max_a = std::max(max_a, a.norm());
  }
  auto horizontal_step = [&](int t, int joint) {
    const Vec3 d =
        joint_position(positions, t + 2, joint) - joint_position(positions, t + 1, joint);
    return d.head<2>().norm();
  };
  double sum = 0;
  for (int t = 0; t < steps; ++t) {
    r.root_acceleration[t] = max_a > kMinRootAcceleration ? r.root_acceleration[t] / max_a : 0.0;
    r.left_displacement[t] =
        std::min(horizontal_step(t, motion::kLeftAnkle), horizontal_step(t, motion::kLeftFoot));
    r.right_displacement[t] =
        std::min(horizontal_step(t, motion::kRightAnkle), horizontal_step(t, motion::kRightFoot));
    sum += r.left_displacement[t] * r.right_displacement[t] * r.root_acceleration[t];
  }
  r.pfc = 1e4 * sum / steps;
  r.max_root_acceleration = max_a;
  return r;
}

}  // namespace dancerl::metrics
