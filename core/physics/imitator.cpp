#include "core/physics/imitator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>

#include "core/motion/fk.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;

// The reference, prepared once per call: rotations as quaternions and the angular velocity
// of every interval between frames (constant within it, consistent with slerp).
struct Reference {
  double fps = 30;
  int frames = 0;
  std::vector<Quat> rotation;  // (frames * 24): joint 0 global, others local
  std::vector<Vec3> velocity;  // ((frames - 1) * 24): joints >= 1 in the body frame, 0 world
  RowMatrixXd root;            // (frames x 3)
  RowMatrixXd positions;       // (frames x 72) FK joint positions

  const Quat& q(int f, int j) const { return rotation[static_cast<size_t>(f) * kNumJoints + j]; }
  const Vec3& w(int f, int j) const { return velocity[static_cast<size_t>(f) * kNumJoints + j]; }
};

Reference prepare(const Motion& motion, const Skeleton& skeleton) {
  Reference r;
  r.fps = motion.fps;
  r.frames = motion.frames();
  r.root = motion.root_position;
  r.positions = forward_kinematics(motion, skeleton).positions;
  r.rotation.resize(static_cast<size_t>(r.frames) * kNumJoints);
  for (int f = 0; f < r.frames; ++f)
    for (int j = 0; j < kNumJoints; ++j)
      r.rotation[static_cast<size_t>(f) * kNumJoints + j] =
          axis_angle_to_quat(motion.rotation(f, j)).normalized();
  r.velocity.assign(static_cast<size_t>(std::max(r.frames - 1, 0)) * kNumJoints, Vec3::Zero());
  for (int f = 0; f + 1 < r.frames; ++f)
    for (int j = 0; j < kNumJoints; ++j) {
      const Quat step = j == 0 ? r.q(f + 1, j) * r.q(f, j).conjugate()   // world frame
                               : r.q(f, j).conjugate() * r.q(f + 1, j);  // body frame
      r.velocity[static_cast<size_t>(f) * kNumJoints + j] = rotation_vector(step) * r.fps;
    }
  return r;
}

// The reference at time t: interpolated pose and the interval's velocities.
struct Target {
  std::array<Quat, kNumJoints> rotation;
  std::array<Vec3, kNumJoints> angular_velocity;
  Vec3 root_position, root_velocity;
  int frame = 0, next = 0;  // the interval [frame, next] and the fraction s within it
  double s = 0;
};

void sample(const Reference& r, double t, Target& out) {
  const double x = std::max(t * r.fps, 0.0);
  int i = static_cast<int>(std::floor(x));
  double s = x - i;
  const bool moving = i + 1 < r.frames;
  if (!moving) {
    i = r.frames - 1;
    s = 0;
  }
  const int i1 = moving ? i + 1 : i;
  for (int j = 0; j < kNumJoints; ++j) {
    out.rotation[j] = s == 0 ? r.q(i, j) : slerp(r.q(i, j), r.q(i1, j), s);
    out.angular_velocity[j] = moving ? r.w(i, j) : Vec3::Zero();
  }
  out.root_position = (1 - s) * r.root.row(i).transpose() + s * r.root.row(i1).transpose();
  out.root_velocity = (r.root.row(i1) - r.root.row(i)).transpose() * r.fps;
  out.frame = i;
  out.next = i1;
  out.s = s;
}

Vec3 clip_norm(const Vec3& v, double max_norm) {
  const double n = v.norm();
  return n > max_norm && n > 0 ? Vec3(v * (max_norm / n)) : v;
}

// qdot with J qdot = omega, damped near gimbal lock so it stays bounded.
Vec3 hinge_rates(const Mat3& jacobian, const Vec3& omega) {
  const Mat3 a = jacobian.transpose() * jacobian + 1e-4 * Mat3::Identity();
  return a.inverse() * (jacobian.transpose() * omega);
}


// The hinge angles of a rotation that best fit the joint's limits: of the two Tait-Bryan
// solutions (q0, q1, q2) and (q0 + pi, pi - q1, q2 + pi), wrapped, the one whose limit
// violation is smaller (hinge_angles always returns |q1| <= pi/2, which for a hip twisted
// past 90 degrees lies far outside the box while the other solution is inside or near it).
Vec3 fitting_angles(const JointSpec& spec, const Mat3& rotation) {
  const Vec3 a = hinge_angles(spec.axes, rotation);
  auto wrap = [](double x) { return std::remainder(x, 2 * std::numbers::pi); };
  const Vec3 b(wrap(a[0] + std::numbers::pi), wrap(std::numbers::pi - a[1]),
               wrap(a[2] + std::numbers::pi));
  auto violation = [&](const Vec3& q) {
    double v = 0;
    for (int i = 0; i < 3; ++i)
      v += std::max(spec.range_rad[i].first - q[i], 0.0) +
           std::max(q[i] - spec.range_rad[i].second, 0.0);
    return v;
  };
  return violation(b) < violation(a) ? b : a;
}

Vec3 hinge_qpos(const mjData* d, const JointAddress& a) {
  return Vec3(d->qpos[a.qpos], d->qpos[a.qpos + 1], d->qpos[a.qpos + 2]);
}

Quat root_quat(const mjData* d, const JointAddress& a) {
  const double* q = d->qpos + a.qpos + 3;
  return Quat(q[0], q[1], q[2], q[3]).normalized();  // MuJoCo: w, x, y, z
}

// Puts the body in the reference's first pose with its velocity.
// At time 0 (reset = true: a fresh mjData state) or at d->time (a reset after a failure:
// only the state, the time and the applied forces stay).
void set_initial_state(const Humanoid& h, const Reference& r, mjData* d, bool reset = true) {
  const mjModel* m = h.model();
  if (reset) mj_resetData(m, d);
  Target t;
  sample(r, reset ? 0.0 : d->time, t);
  if (!reset)
    for (int i = 0; i < m->nv; ++i) d->qacc_warmstart[i] = 0;
  const JointAddress& root = h.joint(kPelvis);
  for (int c = 0; c < 3; ++c) d->qpos[root.qpos + c] = t.root_position[c];
  const Quat& q0 = t.rotation[kPelvis];
  d->qpos[root.qpos + 3] = q0.w();
  d->qpos[root.qpos + 4] = q0.x();
  d->qpos[root.qpos + 5] = q0.y();
  d->qpos[root.qpos + 6] = q0.z();
  const Vec3 w_local = q0.conjugate() * t.angular_velocity[kPelvis];  // free joint: body frame
  for (int c = 0; c < 3; ++c) {
    d->qvel[root.dof + c] = t.root_velocity[c];
    d->qvel[root.dof + 3 + c] = w_local[c];
  }
  for (int j = 1; j < kNumJoints; ++j) {
    const JointAddress& a = h.joint(j);
    Vec3 angles = fitting_angles(a.spec, t.rotation[j].toRotationMatrix());
    for (int i = 0; i < 3; ++i)
      angles[i] = std::clamp(angles[i], a.spec.range_rad[i].first, a.spec.range_rad[i].second);
    const Vec3 rates = hinge_rates(hinge_jacobian(a.spec.axes, angles), t.angular_velocity[j]);
    for (int i = 0; i < 3; ++i) {
      d->qpos[a.qpos + i] = angles[i];
      d->qvel[a.dof + i] = rates[i];
    }
  }
}


// Inverse dynamics of the reference, per frame (ImitatorConfig::inverse_dynamics).
struct FeedForward {
  RowMatrixXd joint;  // (frames x nv) generalized forces for the hinge dofs (root dofs 0)
  RowMatrixXd root;   // (frames x 6) what the supports cannot carry: world force (N), world
                      // torque about the pelvis origin (N m)
};

// A point of the reference body near the floor.
struct Support {
  Vec3 point;
  int body;
};

void collect_supports(const mjModel* m, const mjData* d, double height,
                      std::vector<Support>& out) {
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

struct Bounds {
  double force_n, torque_nm;
};

// Bit k of subtree_mask()[j]: joint k is j or below it.
std::array<std::uint32_t, kNumJoints> subtree_masks() {
  std::array<std::uint32_t, kNumJoints> mask{};
  for (int j = kNumJoints - 1; j >= 0; --j) {
    mask[j] |= 1u << j;
    if (kParents[j] >= 0) mask[kParents[j]] |= mask[j];
  }
  return mask;
}

// Bit j: body j touches the floor (contacts are current after mj_step1's collision).
std::uint32_t floor_contacts(const Humanoid& h, const mjData* d) {
  std::uint32_t touching = 0;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    const int other = c.geom1 == h.floor_geom()   ? c.geom2
                      : c.geom2 == h.floor_geom() ? c.geom1
                                                  : -1;
    const int joint = h.joint_of_geom(other);
    if (joint >= 0) touching |= 1u << joint;
  }
  return touching;
}

// Summed normal force (N) of the contacts between two body parts, not the floor, as the
// constraint solver of the last mj_step2 left them.
double self_contact_force(const Humanoid& h, const mjModel* m, const mjData* d) {
  double total = 0;
  for (int i = 0; i < d->ncon; ++i) {
    const mjContact& c = d->contact[i];
    if (c.geom1 == h.floor_geom() || c.geom2 == h.floor_geom() || c.efc_address < 0) continue;
    mjtNum force[6];
    mj_contactForce(m, d, i, force);
    total += force[0];  // the normal component, in the contact frame
  }
  return total;
}

// Joint torques into ctrl and the residual wrench into xfrc_applied; returns the wrench.
Eigen::Matrix<double, 6, 1> control(const Humanoid& h, const ImitatorConfig& c, const Bounds& b,
                                    const Target& t, const FeedForward* ff, mjData* d) {
  const mjModel* m = h.model();
  static const std::array<std::uint32_t, kNumJoints> kSubtree = subtree_masks();
  const std::uint32_t touching = c.gravity_compensation && !ff ? floor_contacts(h, d) : ~0u;
  const bool model_damps = !h.config().damping_as_armature;  // MuJoCo applies -kd qdot
  auto feed = [&](const RowMatrixXd& table, int column) {
    return (1 - t.s) * table(t.frame, column) + t.s * table(t.next, column);
  };
  for (int j = 1; j < kNumJoints; ++j) {
    const JointAddress& a = h.joint(j);
    const Vec3 angles = hinge_qpos(d, a);
    const Mat3 jac = hinge_jacobian(a.spec.axes, angles);
    Vec3 p;
    if (c.hinge_space_pd) {
      // Per hinge, towards the reference's hinge angles clamped to the limits.
      Vec3 goal = fitting_angles(a.spec, t.rotation[j].toRotationMatrix());
      for (int i = 0; i < 3; ++i) {
        goal[i] = std::clamp(goal[i], a.spec.range_rad[i].first, a.spec.range_rad[i].second);
        p[i] = a.gains.kp * std::remainder(goal[i] - angles[i], 2 * std::numbers::pi);
      }
    } else {
      // Along the rotation from the current to the reference orientation (body frame).
      const Quat current = hinge_quat(a.spec.axes, angles);
      const Vec3 error = rotation_vector(current.conjugate() * t.rotation[j]);
      p = a.gains.kp * (jac.transpose() * error);
    }
    const Vec3 rates = hinge_rates(jac, t.angular_velocity[j]);
    // Gravity and velocity-product compensation (MuJoCo's bias force, from the RNE of
    // mj_step1) for joints whose subtree hangs free: there it is exactly the torque that
    // holds the subtree; a subtree on the floor is carried by the contacts instead.
    const bool hanging = (kSubtree[j] & touching) == 0;
    for (int i = 0; i < 3; ++i) {
      const double kd = model_damps ? m->dof_damping[a.dof + i] : a.gains.kd;
      const double qdot = d->qvel[a.dof + i];
      double tau = p[i] + kd * rates[i];
      if (hanging) tau += d->qfrc_bias[a.dof + i];
      if (ff) tau += feed(ff->joint, a.dof + i);
      if (c.limit_net_torque) {
        // The motor limit bounds the PD's whole output, kp e + kd (qdot_ref - qdot) + ff:
        // MuJoCo's implicit damping -kd qdot is part of it, so the motor may add kd qdot on
        // top (through qfrc_applied). Otherwise the damping eats the torque budget and caps
        // every joint's speed at limit / kd (3 rad/s for a shoulder). With the damping as
        // armature (HumanoidConfig) the model does not damp and ctrl is the whole output.
        d->ctrl[a.actuator + i] =
            std::clamp(tau - kd * qdot, -a.torque_limit_nm, a.torque_limit_nm);
        d->qfrc_applied[a.dof + i] = model_damps ? kd * qdot : 0.0;
      } else {
        d->ctrl[a.actuator + i] = std::clamp(tau, -a.torque_limit_nm, a.torque_limit_nm);
        d->qfrc_applied[a.dof + i] = model_damps ? 0.0 : -kd * qdot;
      }
    }
  }
  const JointAddress& root = h.joint(kPelvis);
  const Vec3 position(d->qpos[root.qpos], d->qpos[root.qpos + 1], d->qpos[root.qpos + 2]);
  const Quat orientation = root_quat(d, root);
  const Vec3 velocity(d->qvel[root.dof], d->qvel[root.dof + 1], d->qvel[root.dof + 2]);
  const Vec3 omega =
      orientation * Vec3(d->qvel[root.dof + 3], d->qvel[root.dof + 4], d->qvel[root.dof + 5]);
  Vec3 force_ff = Vec3::Zero(), torque_ff = Vec3::Zero();
  if (ff)
    for (int k = 0; k < 3; ++k) {
      force_ff[k] = feed(ff->root, k);
      torque_ff[k] = feed(ff->root, 3 + k);
    }
  const Vec3 force = clip_norm(force_ff + c.root_kp_n_per_m * (t.root_position - position) +
                                   c.root_kd_ns_per_m * (t.root_velocity - velocity),
                               b.force_n);
  const Vec3 rot_error = rotation_vector(t.rotation[kPelvis] * orientation.conjugate());
  const Vec3 torque = clip_norm(torque_ff + c.root_kp_nm_per_rad * rot_error +
                                    c.root_kd_nms_per_rad * (t.angular_velocity[kPelvis] - omega),
                                b.torque_nm);
  // xfrc_applied acts at the body's centre of mass; the wrench is defined at the joint.
  const int body = root.body;
  const Vec3 origin(d->xpos + 3 * body), com(d->xipos + 3 * body);
  const Vec3 torque_at_com = torque + (origin - com).cross(force);
  for (int k = 0; k < 3; ++k) {
    d->xfrc_applied[6 * body + k] = force[k];
    d->xfrc_applied[6 * body + 3 + k] = torque_at_com[k];
  }
  Eigen::Matrix<double, 6, 1> wrench;
  for (int k = 0; k < 3; ++k) {  // element-wise: GCC 12 misreads `<< force, torque` (AVX)
    wrench[k] = force[k];
    wrench[3 + k] = torque[k];
  }
  return wrench;
}

bool unstable(const mjModel* m, const mjData* d) {
  if (d->warning[mjWARN_BADQACC].number > 0 || d->warning[mjWARN_BADQVEL].number > 0 ||
      d->warning[mjWARN_BADQPOS].number > 0)
    return true;
  for (int i = 0; i < m->nq; ++i)
    if (!std::isfinite(d->qpos[i])) return true;
  return false;
}

// Writes frame k of the imitated motion from the state (kinematics must be current) and
// returns the mean joint distance to the reference; `sim` receives the joint positions.
double record(const Humanoid& h, const Reference& r, const mjData* d, int k, Motion& out,
              Eigen::Matrix<double, kNumJoints, 3>& sim) {
  const JointAddress& root = h.joint(kPelvis);
  for (int c = 0; c < 3; ++c) out.root_position(k, c) = d->qpos[root.qpos + c];
  out.set_rotation(k, kPelvis, quat_to_axis_angle(root_quat(d, root)));
  for (int j = 1; j < kNumJoints; ++j) {
    const JointAddress& a = h.joint(j);
    out.set_rotation(k, j, quat_to_axis_angle(hinge_quat(a.spec.axes, hinge_qpos(d, a))));
  }
  double sum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    sim.row(j) = Eigen::RowVector3d(d->xpos + 3 * h.joint(j).body);
    sum += (sim.row(j) - r.positions.block<1, 3>(k, 3 * j)).norm();
  }
  return sum / kNumJoints;
}

double distance_to(const Eigen::Matrix<double, kNumJoints, 3>& sim, const Reference& r, int k) {
  double sum = 0;
  for (int j = 0; j < kNumJoints; ++j)
    sum += (sim.row(j) - r.positions.block<1, 3>(k, 3 * j)).norm();
  return sum / kNumJoints;
}

// Fell when the body lost height against its own support: the height of its highest joint
// above its lowest is more than 0.1 m below the reference's (a body tipping over, lying or
// collapsing); otherwise the body kept its posture and was left behind (a floating, flying
// or sliding reference), which also leaves it below or beside the reference.
double posture_height(const Eigen::Matrix<double, kNumJoints, 3>& p) {
  return p.col(2).maxCoeff() - p.col(2).minCoeff();
}

Failure classify(const Eigen::Matrix<double, kNumJoints, 3>& sim, const Reference& r, int k) {
  Eigen::Matrix<double, kNumJoints, 3> ref;
  for (int j = 0; j < kNumJoints; ++j) ref.row(j) = r.positions.block<1, 3>(k, 3 * j);
  constexpr double kLostHeight_m = 0.1;
  return posture_height(ref) - posture_height(sim) > kLostHeight_m ? Failure::kFell
                                                                   : Failure::kLeftBehind;
}

}  // namespace

const char* failure_name(Failure failure) {
  switch (failure) {
    case Failure::kNone:
      return "none";
    case Failure::kFell:
      return "fell";
    case Failure::kLeftBehind:
      return "left_behind";
    case Failure::kUnstable:
      return "unstable";
  }
  return "unknown";
}

double Imitation::max_residual_force_bw() const {
  if (residual_wrench.rows() == 0 || body_weight_n <= 0) return 0;
  return residual_wrench.leftCols(3).rowwise().norm().maxCoeff() / body_weight_n;
}

double Imitation::mean_self_contact_force_bw() const {
  if (self_contact_force_bw.empty()) return 0;
  double sum = 0;
  for (const double f : self_contact_force_bw) sum += f;
  return sum / static_cast<double>(self_contact_force_bw.size());
}

double Imitation::mean_residual_force_bw() const {
  if (residual_wrench.rows() == 0 || body_weight_n <= 0) return 0;
  return residual_wrench.leftCols(3).rowwise().norm().mean() / body_weight_n;
}

Status check_motion(const Motion& m, const char* what) {
  const std::string name(what);
  if (m.frames() < 1) return fail(name + ": empty (no frames)");
  if (m.root_position.cols() != 3)
    return fail(name + ": root_position has " + std::to_string(m.root_position.cols()) +
                " columns, expected 3");
  if (m.local_rotation.cols() != 3 * kNumJoints)
    return fail(name + ": local_rotation has " + std::to_string(m.local_rotation.cols()) +
                " columns, expected 72 (24 joints x 3)");
  if (m.local_rotation.rows() != m.root_position.rows())
    return fail(name + ": " + std::to_string(m.root_position.rows()) + " root positions but " +
                std::to_string(m.local_rotation.rows()) + " rotation frames");
  if (!(m.fps > 0 && m.fps <= 1000)) return fail(name + ": frame rate must be in (0, 1000]");
  for (int f = 0; f < m.frames(); ++f)
    if (!m.root_position.row(f).allFinite() || !m.local_rotation.row(f).allFinite())
      return fail(name + ": non-finite value (NaN or inf) in frame " + std::to_string(f));
  return {};
}

TrackingImitator::TrackingImitator(std::shared_ptr<const Humanoid> humanoid, ImitatorConfig config)
    : humanoid_(std::move(humanoid)), config_(config) {}

Result<Imitation> TrackingImitator::imitate(const Motion& reference) const {
  std::unique_ptr<ImitationWorkspace> workspace;
  {
    std::lock_guard lock(pool_mutex_);
    if (!pool_.empty()) {
      workspace = std::move(pool_.back());
      pool_.pop_back();
    }
  }
  if (!workspace) workspace = std::make_unique<ImitationWorkspace>();
  auto result = imitate(reference, *workspace);
  std::lock_guard lock(pool_mutex_);
  pool_.push_back(std::move(workspace));
  return result;
}

Result<Imitation> TrackingImitator::imitate(const Motion& reference,
                                            ImitationWorkspace& workspace) const {
  if (auto ok = check_motion(reference, "reference"); !ok) return std::unexpected(ok.error());
  if (!(config_.fall_distance_m > 0) || !(config_.residual_force_max_bw >= 0) ||
      !(config_.residual_torque_max_bw_h >= 0))
    return fail("imitator: fall distance must be > 0 and residual bounds >= 0");
  const Humanoid& h = *humanoid_;
  const mjModel* m = h.model();
  if (!workspace.data || workspace.model != m) {
    workspace.data = h.make_data();
    workspace.inverse.reset();
    workspace.model = m;
  }
  mjData* d = workspace.data.get();

  const Reference r = prepare(reference, h.skeleton());
  const int n = r.frames;
  const Bounds bounds{config_.residual_force_max_bw * h.body_weight_n(),
                      config_.residual_torque_max_bw_h * h.body_weight_n() * h.skeleton().height_m};
  Imitation out;
  out.body_weight_n = h.body_weight_n();
  out.height_m = h.skeleton().height_m;
  out.imitated.fps = reference.fps;
  out.imitated.root_position.resize(n, 3);
  out.imitated.local_rotation.resize(n, 3 * kNumJoints);
  out.residual_wrench = RowMatrixXd::Zero(n, 6);
  out.body_distance_m.assign(n, 0.0);
  out.self_contact_force_bw.assign(n, 0.0);

  FeedForward feed_forward;
  const FeedForward* feed = nullptr;
  if (config_.inverse_dynamics) {
    if (!workspace.inverse) workspace.inverse = h.make_data();
    feed_forward = inverse_dynamics(h, r, config_, workspace.inverse.get());
    feed = &feed_forward;
  }
  set_initial_state(h, r, d);
  const double dt = m->opt.timestep;
  Target target;
  Eigen::Matrix<double, kNumJoints, 3> sim;
  int held_from = n;  // frames from here on repeat the last recorded pose
  for (int k = 0; k < n; ++k) {
    if (k + 1 < n) {
      mj_step1(m, d);
    } else {
      mj_kinematics(m, d);
    }
    const double distance = record(h, r, d, k, out.imitated, sim);
    out.body_distance_m[k] = distance;
    if (config_.reset_on_failure && distance > config_.fall_distance_m && k + 1 < n &&
        !(config_.stop_at_failure && !out.failed)) {
      // Put the body back onto the reference (its pose and velocity at this time) and go
      // on: the frames it lagged are scored, the rest of the clip is not lost to one slip.
      if (!out.failed) {
        out.failed = true;
        out.first_failed_frame = k;
        out.failure = classify(sim, r, k);
      }
      ++out.resets;
      set_initial_state(h, r, d, false);
      mj_step1(m, d);
    }
    if (!out.failed && distance > config_.fall_distance_m) {
      out.failed = true;
      out.first_failed_frame = k;
      out.failure = classify(sim, r, k);
      if (config_.stop_at_failure) {
        held_from = k + 1;
        break;
      }
    }
    if (k + 1 == n) {
      sample(r, d->time, target);
      out.residual_wrench.row(k) = control(h, config_, bounds, target, feed, d).transpose();
      break;
    }
    // Physics steps until the time of frame k + 1; the first step's mj_step1 ran above.
    const double next_time = (k + 1) / r.fps;
    Eigen::Matrix<double, 6, 1> wrench_sum = Eigen::Matrix<double, 6, 1>::Zero();
    double contact_sum = 0;
    int steps = 0;
    bool broke = false;
    do {
      if (steps > 0) mj_step1(m, d);
      sample(r, d->time, target);
      wrench_sum += control(h, config_, bounds, target, feed, d);
      mj_step2(m, d);
      contact_sum += self_contact_force(h, m, d);
      ++steps;
      if (unstable(m, d)) {
        broke = true;
        break;
      }
    } while (d->time < next_time - 0.5 * dt);
    out.physics_steps += steps;
    out.residual_wrench.row(k) = (wrench_sum / steps).transpose();
    // An unstable step's forces are not physics (and may not be finite): left out.
    out.self_contact_force_bw[k] = broke || !std::isfinite(contact_sum) ? 0.0 : contact_sum / steps / h.body_weight_n();
    if (broke) {
      // Instability overrides an earlier fall or lag: it says the numbers are not physics.
      if (!out.failed) out.first_failed_frame = k + 1;
      out.failed = true;
      out.failure = Failure::kUnstable;
      held_from = k + 1;
      break;
    }
  }
  // Hold the last recorded pose (frame held_from - 1) for the frames not simulated.
  for (int k = held_from; k < n; ++k) {
    out.imitated.root_position.row(k) = out.imitated.root_position.row(held_from - 1);
    out.imitated.local_rotation.row(k) = out.imitated.local_rotation.row(held_from - 1);
    out.body_distance_m[k] = distance_to(sim, r, k);
  }
  return out;
}

}  // namespace dancerl::physics
