#include "core/physics/imitator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>

#include "core/motion/fk.hpp"
#include "core/physics/tracking_control.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;
using namespace tracking;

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

// Joint torques into ctrl and the residual wrench into xfrc_applied; returns the wrench.
Eigen::Matrix<double, 6, 1> control(const Humanoid& h, const ImitatorConfig& c, const Bounds& b,
                                    const Target& t, const FeedForward* ff, mjData* d) {
  joint_pd(h, {c.hinge_space_pd, c.gravity_compensation, c.limit_net_torque}, t, nullptr,
           ff ? &ff->joint : nullptr, d);
  const JointAddress& root = h.joint(kPelvis);
  const Vec3 position(d->qpos[root.qpos], d->qpos[root.qpos + 1], d->qpos[root.qpos + 2]);
  const Quat orientation = root_quat(d, root);
  const Vec3 velocity(d->qvel[root.dof], d->qvel[root.dof + 1], d->qvel[root.dof + 2]);
  const Vec3 omega =
      orientation * Vec3(d->qvel[root.dof + 3], d->qvel[root.dof + 4], d->qvel[root.dof + 5]);
  auto feed = [&](const RowMatrixXd& table, int column) {
    return (1 - t.s) * table(t.frame, column) + t.s * table(t.next, column);
  };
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
  apply_root_wrench(h, force, torque, d);
  Eigen::Matrix<double, 6, 1> wrench;
  for (int k = 0; k < 3; ++k) {  // element-wise: GCC 12 misreads `<< force, torque` (AVX)
    wrench[k] = force[k];
    wrench[3 + k] = torque[k];
  }
  return wrench;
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
    out.self_contact_force_bw[k] =
        broke || !std::isfinite(contact_sum) ? 0.0 : contact_sum / steps / h.body_weight_n();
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
