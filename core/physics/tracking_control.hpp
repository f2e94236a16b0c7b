#pragma once
// The pieces of the tracking controller that the tracker (TrackingImitator, imitator.cpp) and
// the learning environment (TrackingEnv, tracking_env.cpp) share: the reference prepared for
// the simulation, its sample at a time, the reference's hinge angles (fitted to the limits),
// putting the body onto the reference, the per-hinge PD (kp e + kd qdot_ref, the -kd qdot half
// as MuJoCo's implicit joint damping, gravity compensation of hanging subtrees, torque
// limits), and the state tests (contacts, instability, the fall classification).

#include <mujoco/mujoco.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "core/motion/fk.hpp"
#include "core/motion/motion.hpp"
#include "core/physics/humanoid.hpp"
#include "core/physics/imitator.hpp"

namespace dancerl::physics::tracking {

using motion::axis_angle_to_quat;
using motion::forward_kinematics;
using motion::kNumJoints;
using motion::kParents;
using motion::kPelvis;
using motion::Motion;
using motion::RowMatrixXd;
using motion::Skeleton;
using motion::slerp;

// The reference, prepared once per clip: rotations as quaternions and the angular velocity
// of every interval between frames (constant within it, consistent with slerp).
struct Reference {
  double fps = 30;
  int frames = 0;
  std::vector<Quat> rotation;     // (frames * 24): joint 0 global, others local
  std::vector<Vec3> velocity;     // ((frames - 1) * 24): joints >= 1 in the body frame, 0 world
  motion::RowMatrixXd root;       // (frames x 3)
  motion::RowMatrixXd positions;  // (frames x 72) FK joint positions

  const Quat& q(int f, int j) const {
    return rotation[static_cast<size_t>(f) * motion::kNumJoints + j];
  }
  const Vec3& w(int f, int j) const {
    return velocity[static_cast<size_t>(f) * motion::kNumJoints + j];
  }
};

// The reference at time t: interpolated pose and the interval's velocities.
struct Target {
  std::array<Quat, motion::kNumJoints> rotation;
  std::array<Vec3, motion::kNumJoints> angular_velocity;
  Vec3 root_position, root_velocity;
  int frame = 0, next = 0;  // the interval [frame, next] and the fraction s within it
  double s = 0;
};

// The joint half of the controller, as ImitatorConfig describes it.
struct JointPdOptions {
  bool hinge_space_pd = true;
  bool gravity_compensation = true;
  bool limit_net_torque = true;
};

// Defined here, in an unnamed namespace, so that the tracker compiles them into its own
// translation unit as it always has: what the compiler inlines decides where it fuses
// multiply-adds, and the tracker's results stay the same to the last bit.
namespace {

// The reference of a clip on a skeleton.
inline Reference prepare(const Motion& motion, const Skeleton& skeleton) {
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

// t in seconds from the reference's first frame; past its end, the last frame at rest.
inline void sample(const Reference& r, double t, Target& out) {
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

// v scaled down to max_norm if it is longer.
inline Vec3 clip_norm(const Vec3& v, double max_norm) {
  const double n = v.norm();
  return n > max_norm && n > 0 ? Vec3(v * (max_norm / n)) : v;
}

// qdot with J qdot = omega, damped near gimbal lock so it stays bounded.
inline Vec3 hinge_rates(const Mat3& jacobian, const Vec3& omega) {
  const Mat3 a = jacobian.transpose() * jacobian + 1e-4 * Mat3::Identity();
  return a.inverse() * (jacobian.transpose() * omega);
}

// Of the two Tait-Bryan solutions (q0, q1, q2) and (q0 + pi, pi - q1, q2 + pi), wrapped, the
// one whose limit violation is smaller (hinge_angles always returns |q1| <= pi/2, which for a
// hip twisted past 90 degrees lies far outside the box while the other solution is inside or
// near it).
inline Vec3 fitting_angles(const JointSpec& spec, const Mat3& rotation) {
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

// fitting_angles clamped to the joint's limits: the PD's target.
inline Vec3 hinge_goal(const JointSpec& spec, const Quat& rotation) {
  Vec3 goal = fitting_angles(spec, rotation.toRotationMatrix());
  for (int i = 0; i < 3; ++i)
    goal[i] = std::clamp(goal[i], spec.range_rad[i].first, spec.range_rad[i].second);
  return goal;
}

// A joint's three hinge angles.
inline Vec3 hinge_qpos(const mjData* d, const JointAddress& a) {
  return Vec3(d->qpos[a.qpos], d->qpos[a.qpos + 1], d->qpos[a.qpos + 2]);
}

// The pelvis's orientation from its free joint, normalized.
inline Quat root_quat(const mjData* d, const JointAddress& a) {
  const double* q = d->qpos + a.qpos + 3;
  return Quat(q[0], q[1], q[2], q[3]).normalized();  // MuJoCo: w, x, y, z
}

// Puts the body in the reference's pose with its velocity (the interval's, as sample gives
// it). At time 0 (reset = true: a fresh mjData state) or at d->time (reset = false: only the
// state changes; the time and the applied forces stay).
inline void set_initial_state(const Humanoid& h, const Reference& r, mjData* d, bool reset = true) {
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

// Bit k of subtree_masks()[j]: joint k is j or below it.
inline std::array<std::uint32_t, kNumJoints> subtree_masks() {
  std::array<std::uint32_t, kNumJoints> mask{};
  for (int j = kNumJoints - 1; j >= 0; --j) {
    mask[j] |= 1u << j;
    if (kParents[j] >= 0) mask[kParents[j]] |= mask[j];
  }
  return mask;
}

// Bit j: body j touches the floor (contacts are current after mj_step1's collision).
inline std::uint32_t floor_contacts(const Humanoid& h, const mjData* d) {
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
inline double self_contact_force(const Humanoid& h, const mjModel* m, const mjData* d) {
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

// Joint torques into ctrl (and the damping's share into qfrc_applied) for every hinge, towards
// the target's rotations. `offsets` (69: 3 per joint 1..23, radians, or null) move the hinge-
// space targets, clamped to the limits again; `feed_forward` ((frames x nv) or null) adds the
// reference's inverse-dynamics torques, interpolated at the target's time.
inline void joint_pd(const Humanoid& h, const JointPdOptions& c, const Target& t,
                     const double* offsets, const RowMatrixXd* ff, mjData* d) {
  const mjModel* m = h.model();
  static const std::array<std::uint32_t, kNumJoints> kSubtree = subtree_masks();
  const std::uint32_t touching = c.gravity_compensation && !ff ? floor_contacts(h, d) : ~0u;
  const bool model_damps = !h.config().damping_as_armature;  // MuJoCo applies -kd qdot
  auto feed = [&](int column) {
    return (1 - t.s) * (*ff)(t.frame, column) + t.s * (*ff)(t.next, column);
  };
  for (int j = 1; j < kNumJoints; ++j) {
    const JointAddress& a = h.joint(j);
    const Vec3 angles = hinge_qpos(d, a);
    const Mat3 jac = hinge_jacobian(a.spec.axes, angles);
    Vec3 p;
    if (c.hinge_space_pd) {
      // Per hinge, towards the reference's hinge angles clamped to the limits (moved by the
      // offsets and clamped again).
      Vec3 goal = hinge_goal(a.spec, t.rotation[j]);
      for (int i = 0; i < 3; ++i) {
        if (offsets)
          goal[i] = std::clamp(goal[i] + offsets[3 * (j - 1) + i], a.spec.range_rad[i].first,
                               a.spec.range_rad[i].second);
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
      if (ff) tau += feed(a.dof + i);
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
}

// A wrench on the pelvis (world force in N, world torque in N m about the pelvis origin) into
// xfrc_applied, which acts at the body's centre of mass.
inline void apply_root_wrench(const Humanoid& h, const Vec3& force, const Vec3& torque, mjData* d) {
  // xfrc_applied acts at the body's centre of mass; the wrench is defined at the joint.
  const int body = h.joint(kPelvis).body;
  const Vec3 origin(d->xpos + 3 * body), com(d->xipos + 3 * body);
  const Vec3 torque_at_com = torque + (origin - com).cross(force);
  for (int k = 0; k < 3; ++k) {
    d->xfrc_applied[6 * body + k] = force[k];
    d->xfrc_applied[6 * body + 3 + k] = torque_at_com[k];
  }
}

// NaN or MuJoCo's warnings of bad accelerations, velocities or positions.
inline bool unstable(const mjModel* m, const mjData* d) {
  if (d->warning[mjWARN_BADQACC].number > 0 || d->warning[mjWARN_BADQVEL].number > 0 ||
      d->warning[mjWARN_BADQPOS].number > 0)
    return true;
  for (int i = 0; i < m->nq; ++i)
    if (!std::isfinite(d->qpos[i])) return true;
  return false;
}

// The height of the highest joint above the lowest.
inline double posture_height(const Eigen::Matrix<double, kNumJoints, 3>& p) {
  return p.col(2).maxCoeff() - p.col(2).minCoeff();
}

// Fell when the body lost height against its own support: the height of its highest joint
// above its lowest is more than 0.1 m below the reference's (a body tipping over, lying or
// collapsing); otherwise the body kept its posture and was left behind (a floating, flying
// or sliding reference), which also leaves it below or beside the reference.
inline Failure classify(const Eigen::Matrix<double, kNumJoints, 3>& sim, const Reference& r,
                        int k) {
  Eigen::Matrix<double, kNumJoints, 3> ref;
  for (int j = 0; j < kNumJoints; ++j) ref.row(j) = r.positions.block<1, 3>(k, 3 * j);
  constexpr double kLostHeight_m = 0.1;
  return posture_height(ref) - posture_height(sim) > kLostHeight_m ? Failure::kFell
                                                                   : Failure::kLeftBehind;
}

}  // namespace

}  // namespace dancerl::physics::tracking
