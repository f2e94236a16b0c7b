#include "core/physics/inverse_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace dancerl::physics {
namespace {

using namespace motion;
using namespace tracking;

// A point of the reference body near the floor.
struct Support {
  Vec3 point;
  int body;
};

void collect_supports(const mjModel* m, const mjData* d, double height, std::vector<Support>& out) {
  out.clear();
  for (int g = 0; g < m->ngeom; ++g) {
    const int body = m->geom_bodyid[g];
    if (body == 0) continue;  // the floor
    const Vec3 c(d->geom_xpos + 3 * g);
    const double* R = d->geom_xmat + 9 * g;  // row-major, columns = geom axes in world
    const double* size = m->geom_size + 3 * g;
    switch (m->geom_type[g]) {
      case mjGEOM_BOX:
        for (int corner = 0; corner < 8; ++corner) {
          Vec3 p = c;
          for (int a = 0; a < 3; ++a) {
            const double sign = (corner >> a) & 1 ? 1.0 : -1.0;
            for (int r = 0; r < 3; ++r) p[r] += sign * size[a] * R[3 * r + a];
          }
          if (p.z() < height) out.push_back({Vec3(p.x(), p.y(), std::min(p.z(), 0.0)), body});
        }
        break;
      case mjGEOM_CAPSULE: {
        const Vec3 axis(R[2], R[5], R[8]);
        for (double sign : {-1.0, 1.0}) {
          const Vec3 p = c + sign * size[1] * axis - Vec3(0, 0, size[0]);
          if (p.z() < height) out.push_back({Vec3(p.x(), p.y(), std::min(p.z(), 0.0)), body});
        }
        break;
      }
      case mjGEOM_SPHERE: {
        const Vec3 p = c - Vec3(0, 0, size[0]);
        if (p.z() < height) out.push_back({Vec3(p.x(), p.y(), std::min(p.z(), 0.0)), body});
        break;
      }
      default:
        break;
    }
  }
}

// Contact forces at the supports that carry the wrench w (world force, world torque about
// `origin`) as well as they can: weighted minimum-norm least squares (horizontal forces cost
// 4x vertical ones), supports pulling (f_z < 0) dropped and the rest solved again, horizontal
// forces clipped to the friction cone.
void distribute(const std::vector<Support>& supports, const Vec3& origin,
                const Eigen::Matrix<double, 6, 1>& w, double friction, std::vector<Vec3>& force) {
  const int n = static_cast<int>(supports.size());
  force.assign(n, Vec3::Zero());
  std::vector<bool> active(n, true);
  for (int round = 0; round < 4; ++round) {
    Eigen::Matrix<double, 6, 6> a = 1e-4 * Eigen::Matrix<double, 6, 6>::Identity();
    std::vector<Eigen::Matrix<double, 6, 3>> cols(n);
    int count = 0;
    for (int i = 0; i < n; ++i) {
      if (!active[i]) continue;
      ++count;
      const Vec3 r = supports[i].point - origin;
      Eigen::Matrix<double, 6, 3> c;
      c.topRows<3>().setIdentity();
      c.bottomRows<3>() << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
      const Eigen::Vector3d inv_weight(0.25, 0.25, 1.0);
      cols[i] = c;
      a += c * inv_weight.asDiagonal() * c.transpose();
    }
    if (count == 0) return;
    const Eigen::Matrix<double, 6, 1> y = a.ldlt().solve(w);
    bool dropped = false;
    for (int i = 0; i < n; ++i) {
      if (!active[i]) continue;
      force[i] = Eigen::Vector3d(0.25, 0.25, 1.0).asDiagonal() * (cols[i].transpose() * y);
      if (force[i].z() < 0) {
        active[i] = false;
        force[i].setZero();
        dropped = true;
      }
    }
    if (!dropped) break;
  }
  for (Vec3& f : force) {
    const double horizontal = std::hypot(f.x(), f.y()), cap = friction * f.z();
    if (horizontal > cap && horizontal > 0) {
      f.x() *= cap / horizontal;
      f.y() *= cap / horizontal;
    }
  }
}

}  // namespace

FeedForward inverse_dynamics(const Humanoid& h, const Reference& r, const ImitatorConfig& config,
                             mjData* d) {
  const mjModel* m = h.model();
  const int n = r.frames, nv = m->nv;
  RowMatrixXd qpos(n, m->nq), qvel(n, nv);
  const JointAddress& root = h.joint(kPelvis);
  auto omega = [&](int f, int j) -> Vec3 {  // a frame's velocity: mean of its two intervals
    if (n < 2) return Vec3::Zero();
    if (f == 0) return r.w(0, j);
    if (f == n - 1) return r.w(n - 2, j);
    return 0.5 * (r.w(f - 1, j) + r.w(f, j));
  };
  for (int f = 0; f < n; ++f) {
    const Quat& q0 = r.q(f, kPelvis);
    for (int c = 0; c < 3; ++c) qpos(f, root.qpos + c) = r.root(f, c);
    qpos(f, root.qpos + 3) = q0.w();
    qpos(f, root.qpos + 4) = q0.x();
    qpos(f, root.qpos + 5) = q0.y();
    qpos(f, root.qpos + 6) = q0.z();
    const int f0 = std::max(f - 1, 0), f1 = std::min(f + 1, n - 1);
    const Vec3 v = f1 > f0 ? Vec3((r.root.row(f1) - r.root.row(f0)).transpose() * r.fps /
                                  static_cast<double>(f1 - f0))
                           : Vec3::Zero();
    const Vec3 w_local = q0.conjugate() * omega(f, kPelvis);
    for (int c = 0; c < 3; ++c) {
      qvel(f, root.dof + c) = v[c];
      qvel(f, root.dof + 3 + c) = w_local[c];
    }
    for (int j = 1; j < kNumJoints; ++j) {
      const JointAddress& a = h.joint(j);
      const Vec3 angles = fitting_angles(a.spec, r.q(f, j).toRotationMatrix());
      const Vec3 rates = hinge_rates(hinge_jacobian(a.spec.axes, angles), omega(f, j));
      for (int i = 0; i < 3; ++i) {
        qpos(f, a.qpos + i) = angles[i];
        qvel(f, a.dof + i) = rates[i];
      }
    }
  }
  FeedForward out;
  out.joint = RowMatrixXd::Zero(n, nv);
  out.root = RowMatrixXd::Zero(n, 6);
  std::vector<double> result(nv), contact(nv);
  std::vector<Support> supports;
  std::vector<Vec3> forces;
  for (int f = 0; f < n; ++f) {
    const int f0 = std::max(f - 1, 0), f1 = std::min(f + 1, n - 1);
    for (int i = 0; i < m->nq; ++i) d->qpos[i] = qpos(f, i);
    for (int i = 0; i < nv; ++i) {
      d->qvel[i] = qvel(f, i);
      d->qacc[i] = f1 > f0 ? (qvel(f1, i) - qvel(f0, i)) * r.fps / (f1 - f0) : 0.0;
    }
    mj_kinematics(m, d);
    mj_comPos(m, d);
    mj_comVel(m, d);
    mj_rne(m, d, 1, result.data());  // M qacc + bias (gravity, Coriolis)
    const Quat q0 = r.q(f, kPelvis);
    const Vec3 origin(d->xpos + 3 * root.body);
    Eigen::Matrix<double, 6, 1> w;
    const Vec3 torque_world =
        q0 * Vec3(result[root.dof + 3], result[root.dof + 4], result[root.dof + 5]);
    for (int c = 0; c < 3; ++c) {
      w[c] = result[root.dof + c];
      w[3 + c] = torque_world[c];
    }
    collect_supports(m, d, config.support_height_m, supports);
    distribute(supports, origin, w, config.support_friction, forces);
    std::fill(contact.begin(), contact.end(), 0.0);
    Eigen::Matrix<double, 6, 1> carried = Eigen::Matrix<double, 6, 1>::Zero();
    for (size_t i = 0; i < supports.size(); ++i) {
      if (forces[i].isZero()) continue;
      mjtNum point[3] = {supports[i].point.x(), supports[i].point.y(), supports[i].point.z()};
      mjtNum force[3] = {forces[i].x(), forces[i].y(), forces[i].z()};
      mjtNum zero[3] = {0, 0, 0};
      mj_applyFT(m, d, force, zero, point, supports[i].body, contact.data());
      const Vec3 moment = (supports[i].point - origin).cross(forces[i]);
      for (int c = 0; c < 3; ++c) {
        carried[c] += forces[i][c];
        carried[3 + c] += moment[c];
      }
    }
    for (int i = 0; i < nv; ++i) out.joint(f, i) = result[i] - contact[i];
    for (int c = 0; c < 6; ++c) out.joint(f, root.dof + c) = 0;
    out.root.row(f) = (w - carried).transpose();
  }
  return out;
}

}  // namespace dancerl::physics
