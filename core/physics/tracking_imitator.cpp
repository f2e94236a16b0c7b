#include "core/physics/tracking_imitator.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>

#include "core/motion/fk.hpp"
#include "core/physics/humanoid.hpp"
#include "core/physics/inverse_dynamics.hpp"
#include "core/physics/tracking_control.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;
using namespace tracking;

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

struct ImitationWorkspace::State {
  DataPtr data;
  DataPtr inverse;                 // the reference's state, for its inverse dynamics
  const mjModel* model = nullptr;  // the model `data` was made for
};

ImitationWorkspace::ImitationWorkspace() : state_(std::make_unique<State>()) {}
ImitationWorkspace::~ImitationWorkspace() = default;
ImitationWorkspace::ImitationWorkspace(ImitationWorkspace&&) noexcept = default;
ImitationWorkspace& ImitationWorkspace::operator=(ImitationWorkspace&&) noexcept = default;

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
  if (!workspace.state_) workspace.state_ = std::make_unique<ImitationWorkspace::State>();
  ImitationWorkspace::State& state = *workspace.state_;
  if (!state.data || state.model != m) {
    state.data = h.make_data();
    state.inverse.reset();
    state.model = m;
  }
  mjData* d = state.data.get();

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
    if (!state.inverse) state.inverse = h.make_data();
    feed_forward = inverse_dynamics(h, r, config_, state.inverse.get());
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
