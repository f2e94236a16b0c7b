#include "core/physics/amp_features.hpp"

#include <cmath>

#include "core/motion/fk.hpp"
#include "core/physics/tracking_control.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;

// One state as the features see it, world frame.
struct AmpState {
  Vec3 root_position, root_velocity, root_angular_velocity;
  Quat root;
  std::array<Mat3, kNumJoints> local;           // joints >= 1
  std::array<Vec3, kNumJoints> local_velocity;  // joints >= 1, joint frame
  std::array<Vec3, kAmpKeyBodies.size()> key;   // world positions
};

void write(const AmpState& s, double* out) {
  const Quat heading = heading_quat(s.root);
  const Quat inverse = heading.conjugate();
  out[0] = s.root_position.z();
  const Vec6 root = matrix_to_6d((inverse * s.root).toRotationMatrix());
  for (int i = 0; i < 6; ++i) out[1 + i] = root[i];
  const Vec3 v = inverse * s.root_velocity, w = inverse * s.root_angular_velocity;
  for (int i = 0; i < 3; ++i) {
    out[7 + i] = v[i];
    out[10 + i] = w[i];
  }
  for (int j = 1; j < kNumJoints; ++j) {
    const Vec6 r = matrix_to_6d(s.local[j]);
    for (int i = 0; i < 6; ++i) out[13 + 6 * (j - 1) + i] = r[i];
    for (int i = 0; i < 3; ++i) out[151 + 3 * (j - 1) + i] = s.local_velocity[j][i];
  }
  for (size_t k = 0; k < kAmpKeyBodies.size(); ++k) {
    const Vec3 p = inverse * (s.key[k] - s.root_position);
    for (int i = 0; i < 3; ++i) out[220 + 3 * k + i] = p[i];
  }
}

}  // namespace

Quat heading_quat(const Quat& pelvis) {
  const Vec3 x = pelvis * Vec3::UnitX();
  const double yaw = std::atan2(x.y(), x.x());  // atan2(0, 0) = 0 for a vertical x axis
  return Quat(Eigen::AngleAxisd(yaw, Vec3::UnitZ()));
}

void amp_features(const Humanoid& h, const mjData* d, std::span<double> out) {
  AmpState s;
  const JointAddress& root = h.joint(kPelvis);
  s.root = tracking::root_quat(d, root);
  for (int c = 0; c < 3; ++c) {
    s.root_position[c] = d->qpos[root.qpos + c];
    s.root_velocity[c] = d->qvel[root.dof + c];  // the free joint's: world frame
  }
  s.root_angular_velocity =
      s.root * Vec3(d->qvel[root.dof + 3], d->qvel[root.dof + 4], d->qvel[root.dof + 5]);
  for (int j = 1; j < kNumJoints; ++j) {
    const JointAddress& a = h.joint(j);
    const Vec3 angles = tracking::hinge_qpos(d, a);
    const Vec3 rates(d->qvel[a.dof], d->qvel[a.dof + 1], d->qvel[a.dof + 2]);
    s.local[j] = hinge_rotation(a.spec.axes, angles);
    s.local_velocity[j] = hinge_jacobian(a.spec.axes, angles) * rates;
  }
  for (size_t k = 0; k < kAmpKeyBodies.size(); ++k)
    s.key[k] = Vec3(d->xpos + 3 * h.joint(kAmpKeyBodies[k]).body);
  write(s, out.data());
}

Result<RowMatrixXd> amp_features(const Motion& m, const Skeleton& skeleton) {
  if (auto ok = check_motion(m, "motion"); !ok) return std::unexpected(ok.error());
  const int n = m.frames();
  if (n < 2) return fail("AMP features: the motion needs at least 2 frames for velocities");
  const RowMatrixXd positions = joint_positions(m, skeleton);
  std::vector<Quat> q(static_cast<size_t>(n) * kNumJoints);
  for (int f = 0; f < n; ++f)
    for (int j = 0; j < kNumJoints; ++j)
      q[static_cast<size_t>(f) * kNumJoints + j] =
          axis_angle_to_quat(m.rotation(f, j)).normalized();
  auto at = [&](int f, int j) -> const Quat& { return q[static_cast<size_t>(f) * kNumJoints + j]; };
  // Angular velocity over the interval [f, f + 1]: the pelvis's in the world frame, the
  // other joints' local one in the joint's frame.
  auto interval = [&](int f, int j) -> Vec3 {
    const Quat step =
        j == 0 ? at(f + 1, j) * at(f, j).conjugate() : at(f, j).conjugate() * at(f + 1, j);
    return rotation_vector(step) * m.fps;
  };
  // Central differences: the mean of the two intervals around a frame.
  auto velocity = [&](int f, int j) -> Vec3 {
    if (f == 0) return interval(0, j);
    if (f == n - 1) return interval(n - 2, j);
    return 0.5 * (interval(f - 1, j) + interval(f, j));
  };
  RowMatrixXd out(n, kAmpFeatureSize);
  AmpState s;
  for (int f = 0; f < n; ++f) {
    const int f0 = f == 0 ? 0 : f - 1, f1 = f == n - 1 ? f : f + 1;
    s.root = at(f, kPelvis);
    s.root_position = m.root_position.row(f).transpose();
    s.root_velocity =
        (m.root_position.row(f1) - m.root_position.row(f0)).transpose() * m.fps / double(f1 - f0);
    s.root_angular_velocity = velocity(f, kPelvis);
    for (int j = 1; j < kNumJoints; ++j) {
      s.local[j] = at(f, j).toRotationMatrix();
      s.local_velocity[j] = velocity(f, j);
    }
    for (size_t k = 0; k < kAmpKeyBodies.size(); ++k)
      s.key[k] = positions.block<1, 3>(f, 3 * kAmpKeyBodies[k]).transpose();
    write(s, out.row(f).data());
  }
  return out;
}

}  // namespace dancerl::physics
