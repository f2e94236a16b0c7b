#include "core/physics/tracking_env.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace dancerl::physics {
namespace {

using namespace motion;
using namespace tracking;

constexpr int kHinges = 3 * (kNumJoints - 1);

size_t at(int frame, int joint) {
  return static_cast<size_t>(frame) * kNumJoints + joint;
}

// F_max tanh(|a|) a / |a|: a vector whose norm is bounded by `bound`, smoothly.
Vec3 squash(const double* a, double bound) {
  const Vec3 v(a[0], a[1], a[2]);
  const double n = v.norm();
  return n > 1e-12 ? Vec3(v * (bound * std::tanh(n) / n)) : Vec3(v * bound);
}

// World linear velocity of body b's origin from MuJoCo's com-based velocity (rotation;
// translation at the subtree centre of mass of the body's root).
Vec3 body_velocity(const mjModel* m, const mjData* d, int b) {
  const Vec3 w(d->cvel + 6 * b), v(d->cvel + 6 * b + 3);
  const Vec3 c(d->subtree_com + 3 * m->body_rootid[b]), p(d->xpos + 3 * b);
  return v + w.cross(p - c);
}

void put(std::vector<double>& out, int& i, const Vec3& v) {
  for (int c = 0; c < 3; ++c) out[i++] = v[c];
}
void put(std::vector<double>& out, int& i, const Mat3& r) {
  const Vec6 s = matrix_to_6d(r);
  for (int c = 0; c < 6; ++c) out[i++] = s[c];
}

}  // namespace

Vec3 EnvReference::linear_velocity(int f, int j) const {
  const int n = frames(), f0 = f == 0 ? 0 : f - 1, f1 = f == n - 1 ? f : f + 1;
  return (clip.positions.block<1, 3>(f1, 3 * j) - clip.positions.block<1, 3>(f0, 3 * j))
             .transpose() *
         (clip.fps / (f1 - f0));
}

Vec3 EnvReference::angular_velocity(int f, int j) const {
  // Central difference of the global rotation: the mean of the intervals around f.
  const int n = frames(), f0 = f == 0 ? 0 : f - 1, f1 = f == n - 1 ? f : f + 1;
  Vec3 w = Vec3::Zero();
  if (f > 0) w += rotation_vector(global[at(f, j)] * global[at(f - 1, j)].conjugate());
  if (f + 1 < n) w += rotation_vector(global[at(f + 1, j)] * global[at(f, j)].conjugate());
  return w * (clip.fps / (f1 - f0));
}

Result<std::shared_ptr<const Humanoid>> make_env_humanoid(const Skeleton& skeleton,
                                                          const TrackingEnvConfig& config) {
  if (!(config.physics_hz >= 50 && config.physics_hz <= 2000))
    return fail("tracking env: physics rate must be within [50, 2000] Hz");
  HumanoidConfig h = config.humanoid;
  h.timestep_s = 1.0 / config.physics_hz;
  return make_humanoid(skeleton, h);
}

TrackingEnv::TrackingEnv(std::shared_ptr<const Humanoid> humanoid, const TrackingEnvConfig& config)
    : humanoid_(std::move(humanoid)), config_(config), data_(humanoid_->make_data()) {}

Result<TrackingEnv> TrackingEnv::create(std::shared_ptr<const Humanoid> humanoid,
                                        const TrackingEnvConfig& config) {
  if (!humanoid) return fail("tracking env: no humanoid");
  if (std::abs(humanoid->model()->opt.timestep * config.physics_hz - 1) > 1e-6)
    return fail("tracking env: the humanoid's timestep is not 1 / physics_hz (make_env_humanoid)");
  if (config.future_frames < 1 || config.future_frames > 10)
    return fail("tracking env: future_frames must be within [1, 10]");
  if (!(config.fall_distance_m > 0) || !(config.residual_force_max_bw >= 0) ||
      !(config.residual_torque_max_bw_h >= 0) || !(config.hinge_action_scale_rad >= 0))
    return fail("tracking env: fall distance must be > 0, bounds and action scale >= 0");
  TrackingEnv env(std::move(humanoid), config);
  env.observation_.assign(env.observation_size(), 0.0);
  env.amp_.assign(kAmpFeatureSize, 0.0);
  return env;
}

std::string observation_layout_of(const TrackingEnvConfig& c) {
  char text[256];
  std::snprintf(text, sizeof text,
                "tracking-v1 bodies=%d hinges=%d future=%d obs=%d action=%d amp=%d "
                "physics_hz=%g hinge_scale=%g force_bw=%g torque_bwh=%g%s",
                kNumJoints, kHinges, c.future_frames,
                observation_size_of(c), kEnvActionSize, kAmpFeatureSize,
                c.physics_hz, c.hinge_action_scale_rad, c.residual_force_max_bw,
                c.residual_torque_max_bw_h, c.root_pd ? " root_pd" : "");
  return text;
}

std::string TrackingEnv::observation_layout() const {
  return observation_layout_of(config_);
}

Result<TrackingEnvConfig> env_config_from_layout(const std::string& layout,
                                                 const TrackingEnvConfig& base) {
  TrackingEnvConfig c = base;
  int bodies = 0, hinges = 0, obs = 0, actions = 0, amp = 0, used = 0;
  const int n = std::sscanf(layout.c_str(),
                            "tracking-v1 bodies=%d hinges=%d future=%d obs=%d action=%d amp=%d "
                            "physics_hz=%lf hinge_scale=%lf force_bw=%lf torque_bwh=%lf%n",
                            &bodies, &hinges, &c.future_frames, &obs, &actions, &amp, &c.physics_hz,
                            &c.hinge_action_scale_rad, &c.residual_force_max_bw,
                            &c.residual_torque_max_bw_h, &used);
  if (n != 10 || bodies != kNumJoints || hinges != kHinges || c.future_frames < 1)
    return fail("'" + layout + "' is not a tracking observation layout of this build");
  const std::string rest = layout.substr(static_cast<size_t>(used));
  if (rest != "" && rest != " root_pd")
    return fail("'" + layout + "' ends in '" + rest + "', unknown to this build");
  c.root_pd = rest == " root_pd";
  return c;
}

TrackingEnvConfig as_recorded(const TrackingEnvConfig& config) {
  auto recorded = env_config_from_layout(observation_layout_of(config), config);
  return recorded ? *recorded : config;
}

bool layouts_differ_in_dynamics_only(const std::string& a, const std::string& b) {
  auto ca = env_config_from_layout(a), cb = env_config_from_layout(b);
  if (!ca || !cb || a == b) return false;
  ca->physics_hz = cb->physics_hz;
  ca->residual_force_max_bw = cb->residual_force_max_bw;
  ca->residual_torque_max_bw_h = cb->residual_torque_max_bw_h;
  return observation_layout_of(*ca) == observation_layout_of(*cb);
}

Result<std::shared_ptr<const EnvReference>> prepare_env_reference(const Humanoid& h,
                                                                  const Motion& reference) {
  if (auto ok = check_motion(reference, "reference"); !ok) return std::unexpected(ok.error());
  const int n = reference.frames();
  if (n < 2) return fail("tracking env: the reference needs at least 2 frames");
  auto out = std::make_shared<EnvReference>();
  out->skeleton = &h.skeleton();
  out->clip = prepare(reference, h.skeleton());
  const Kinematics kin = forward_kinematics(reference, h.skeleton());
  out->global.resize(at(n, 0));
  for (int f = 0; f < n; ++f)
    for (int j = 0; j < kNumJoints; ++j)
      out->global[at(f, j)] = Quat(kin.global_rotation(f, j)).normalized();
  return std::shared_ptr<const EnvReference>(std::move(out));
}

Status TrackingEnv::reset(const Motion& reference, int start_frame) {
  auto prepared = prepare_env_reference(*humanoid_, reference);
  if (!prepared) return std::unexpected(prepared.error());
  return reset(std::move(*prepared), start_frame);
}

Status TrackingEnv::reset(std::shared_ptr<const EnvReference> reference, int start_frame) {
  if (!reference) return fail("tracking env: no reference");
  if (reference->skeleton != &humanoid_->skeleton())
    return fail("tracking env: the reference was prepared for another humanoid");
  const int n = reference->frames();
  if (start_frame < 0 || start_frame + 1 >= n)
    return fail("tracking env: start frame " + std::to_string(start_frame) +
                " must leave at least one step in a reference of " + std::to_string(n) + " frames");
  const Humanoid& h = *humanoid_;
  const mjModel* m = h.model();
  mjData* d = data_.get();
  reference_ = std::move(reference);
  const tracking::Reference& clip = reference_->clip;

  mj_resetData(m, d);
  d->time = start_frame / clip.fps;
  set_initial_state(h, clip, d, false);
  mj_step1(m, d);  // kinematics and velocities of the new state

  start_ = frame_ = start_frame;
  const int rows = n - start_frame;
  imitation_ = Imitation{};
  imitation_.body_weight_n = h.body_weight_n();
  imitation_.height_m = h.skeleton().height_m;
  imitation_.imitated.fps = clip.fps;
  imitation_.imitated.root_position = RowMatrixXd::Zero(rows, 3);
  imitation_.imitated.local_rotation = RowMatrixXd::Zero(rows, 3 * kNumJoints);
  imitation_.residual_wrench = RowMatrixXd::Zero(rows, 6);
  imitation_.body_distance_m.assign(rows, 0.0);
  imitation_.self_contact_force_bw.assign(rows, 0.0);
  record(frame_);
  previous_local_.fill(Quat::Identity());  // sim_frame's velocities are not used here
  previous_local_ = sim_frame().local;
  compute_observation();
  physics::amp_features(h, d, amp_);
  return {};
}

RewardFrame TrackingEnv::sim_frame() const {
  const Humanoid& h = *humanoid_;
  const mjData* d = data_.get();
  RewardFrame out;
  out.local[kPelvis] = root_quat(d, h.joint(kPelvis));
  for (int j = 0; j < kNumJoints; ++j) {
    const JointAddress& a = h.joint(j);
    if (j > 0) out.local[j] = hinge_quat(a.spec.axes, hinge_qpos(d, a));
    const double* q = d->xquat + 4 * a.body;
    out.global[j] = Quat(q[0], q[1], q[2], q[3]).normalized();
    out.position[j] = Vec3(d->xpos + 3 * a.body);
    out.velocity[j] = rotation_vector(previous_local_[j].conjugate() * out.local[j]);
  }
  return out;
}

double TrackingEnv::record(int k) {
  const Humanoid& h = *humanoid_;
  const mjData* d = data_.get();
  const int row = k - start_;
  Motion& out = imitation_.imitated;
  const JointAddress& root = h.joint(kPelvis);
  for (int c = 0; c < 3; ++c) out.root_position(row, c) = d->qpos[root.qpos + c];
  out.set_rotation(row, kPelvis, quat_to_axis_angle(root_quat(d, root)));
  double sum = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const JointAddress& a = h.joint(j);
    if (j > 0)
      out.set_rotation(row, j, quat_to_axis_angle(hinge_quat(a.spec.axes, hinge_qpos(d, a))));
    sum +=
        (Vec3(d->xpos + 3 * a.body) - reference_->clip.positions.block<1, 3>(k, 3 * j).transpose())
            .norm();
  }
  const double distance = sum / kNumJoints;
  imitation_.body_distance_m[row] = distance;
  return distance;
}

void TrackingEnv::compute_observation() {
  const Humanoid& h = *humanoid_;
  const mjModel* m = h.model();
  const mjData* d = data_.get();
  const int pelvis = h.joint(kPelvis).body;
  const Vec3 p0(d->xpos + 3 * pelvis);
  const Quat heading = heading_quat(root_quat(d, h.joint(kPelvis)));
  const Mat3 hT = heading.conjugate().toRotationMatrix(), hm = hT.transpose();
  std::array<Vec3, kNumJoints> position, linear, angular;
  std::array<Mat3, kNumJoints> rotation;
  for (int j = 0; j < kNumJoints; ++j) {
    const int b = h.joint(j).body;
    position[j] = Vec3(d->xpos + 3 * b);
    const double* q = d->xquat + 4 * b;
    rotation[j] = Quat(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    linear[j] = body_velocity(m, d, b);
    angular[j] = Vec3(d->cvel + 6 * b);
  }
  std::vector<double>& o = observation_;
  int i = 0;
  o[i++] = p0.z();
  for (int j = 1; j < kNumJoints; ++j)
    for (int c = 0; c < 3; ++c) o[i++] = d->qpos[h.joint(j).qpos + c];
  for (int j = 1; j < kNumJoints; ++j)
    for (int c = 0; c < 3; ++c) o[i++] = d->qvel[h.joint(j).dof + c];
  for (int j = 0; j < kNumJoints; ++j) put(o, i, Vec3(hT * (position[j] - p0)));
  for (int j = 0; j < kNumJoints; ++j) put(o, i, Mat3(hT * rotation[j]));
  for (int j = 0; j < kNumJoints; ++j) put(o, i, Vec3(hT * linear[j]));
  for (int j = 0; j < kNumJoints; ++j) put(o, i, Vec3(hT * angular[j]));
  const int last = reference_->clip.frames - 1;
  for (int step = 1; step <= config_.future_frames; ++step) {
    const int f = std::min(frame_ + step, last);
    for (int j = 0; j < kNumJoints; ++j)
      put(o, i,
          Vec3(hT * (reference_->clip.positions.block<1, 3>(f, 3 * j).transpose() - position[j])));
    for (int j = 0; j < kNumJoints; ++j)
      put(o, i,
          Mat3(hT * reference_->global[at(f, j)].toRotationMatrix() * rotation[j].transpose() *
               hm));
    for (int j = 0; j < kNumJoints; ++j)
      put(o, i, Vec3(hT * (reference_->linear_velocity(f, j) - linear[j])));
    for (int j = 0; j < kNumJoints; ++j)
      put(o, i, Vec3(hT * (reference_->angular_velocity(f, j) - angular[j])));
    for (int j = 1; j < kNumJoints; ++j) {
      const JointAddress& a = h.joint(j);
      const Vec3 goal = hinge_goal(a.spec, reference_->clip.q(f, j));
      for (int c = 0; c < 3; ++c)
        o[i++] = std::remainder(goal[c] - d->qpos[a.qpos + c], 2 * std::numbers::pi);
    }
  }
}

std::pair<Vec3, Vec3> TrackingEnv::root_pd_wrench(const Target& target, const Vec3& force,
                                                  const Vec3& torque) const {
  const Humanoid& h = *humanoid_;
  const mjData* d = data_.get();
  const JointAddress& root = h.joint(kPelvis);
  const Vec3 position(d->qpos[root.qpos], d->qpos[root.qpos + 1], d->qpos[root.qpos + 2]);
  const Quat orientation = root_quat(d, root);
  const Vec3 velocity(d->qvel[root.dof], d->qvel[root.dof + 1], d->qvel[root.dof + 2]);
  const Vec3 omega =
      orientation * Vec3(d->qvel[root.dof + 3], d->qvel[root.dof + 4], d->qvel[root.dof + 5]);
  const double weight = h.body_weight_n();
  const Vec3 f = clip_norm(force + config_.root_kp_n_per_m * (target.root_position - position) +
                               config_.root_kd_ns_per_m * (target.root_velocity - velocity),
                           config_.residual_force_max_bw * weight);
  const Vec3 rot_error = rotation_vector(target.rotation[kPelvis] * orientation.conjugate());
  const Vec3 t =
      clip_norm(torque + config_.root_kp_nm_per_rad * rot_error +
                    config_.root_kd_nms_per_rad * (target.angular_velocity[kPelvis] - omega),
                config_.residual_torque_max_bw_h * weight * h.skeleton().height_m);
  return {f, t};
}

Result<StepResult> TrackingEnv::step(std::span<const double> action) {
  if (frame_ < 0) return fail("tracking env: step before reset");
  if (static_cast<int>(action.size()) != action_size())
    return fail("tracking env: action has " + std::to_string(action.size()) + " values, expected " +
                std::to_string(action_size()));
  for (size_t i = 0; i < action.size(); ++i)
    if (!std::isfinite(action[i]))
      return fail("tracking env: action value " + std::to_string(i) + " is not finite");
  if (frame_ + 1 >= reference_->clip.frames)
    return fail("tracking env: the reference ended (truncated); reset first");
  const Humanoid& h = *humanoid_;
  const mjModel* m = h.model();
  mjData* d = data_.get();

  std::array<double, kHinges> offsets;
  for (int i = 0; i < kHinges; ++i) offsets[i] = config_.hinge_action_scale_rad * action[i];
  const Quat heading = heading_quat(root_quat(d, h.joint(kPelvis)));
  const double weight = h.body_weight_n();
  Vec3 force = heading * squash(action.data() + kHinges, config_.residual_force_max_bw * weight);
  Vec3 torque = heading * squash(action.data() + kHinges + 3,
                                 config_.residual_torque_max_bw_h * weight * h.skeleton().height_m);
  saved_qpos_.assign(d->qpos, d->qpos + m->nq);
  saved_qvel_.assign(d->qvel, d->qvel + m->nv);

  const int k = frame_;
  const double next_time = (k + 1) / reference_->clip.fps, dt = m->opt.timestep;
  const JointPdOptions pd{true, config_.gravity_compensation, config_.limit_net_torque};
  Target target;
  double contact_sum = 0;
  Vec3 force_sum = Vec3::Zero(), torque_sum = Vec3::Zero();
  int steps = 0;
  bool broke = false;
  do {
    if (steps > 0) mj_step1(m, d);  // the first step's ran at the end of the last call
    sample(reference_->clip, d->time, target);
    joint_pd(h, pd, target, offsets.data(), nullptr, d);
    if (config_.root_pd) {
      const auto [f, t] = root_pd_wrench(target, force, torque);
      apply_root_wrench(h, f, t, d);
      force_sum += f;
      torque_sum += t;
    } else {
      apply_root_wrench(h, force, torque, d);
    }
    mj_step2(m, d);
    contact_sum += self_contact_force(h, m, d);
    ++steps;
    if (unstable(m, d)) {
      broke = true;
      break;
    }
  } while (d->time < next_time - 0.5 * dt);
  imitation_.physics_steps += steps;
  if (broke) {
    // Back to the state before the step (the numbers after it are not physics), at the new
    // frame's time, so that the observation stays finite; the episode ends.
    std::copy(saved_qpos_.begin(), saved_qpos_.end(), d->qpos);
    std::copy(saved_qvel_.begin(), saved_qvel_.end(), d->qvel);
    for (int i = 0; i < m->nv; ++i) d->qacc_warmstart[i] = 0;
    for (int w = 0; w < mjNWARNING; ++w) d->warning[w].number = 0;
    d->time = next_time;
  }
  mj_step1(m, d);  // kinematics and velocities of the new state

  if (config_.root_pd) {  // the wrench applied: its mean over the physics steps
    force = force_sum / steps;
    torque = torque_sum / steps;
  }
  const int row = k - start_;
  for (int c = 0; c < 3; ++c) {
    imitation_.residual_wrench(row, c) = force[c];
    imitation_.residual_wrench(row, 3 + c) = torque[c];
  }
  imitation_.self_contact_force_bw[row] =
      broke || !std::isfinite(contact_sum) ? 0.0 : contact_sum / steps / weight;
  frame_ = k + 1;
  StepResult out;
  out.frame = frame_;
  out.body_distance_m = record(frame_);
  imitation_.residual_wrench.row(row + 1) = imitation_.residual_wrench.row(row);

  // r_G: eq. 5 for the new frame, eq. 1's residual term.
  RewardFrame ref;
  for (int j = 0; j < kNumJoints; ++j) {
    ref.local[j] = reference_->clip.q(frame_, j);
    ref.global[j] = reference_->global[at(frame_, j)];
    ref.position[j] = reference_->clip.positions.block<1, 3>(frame_, 3 * j).transpose();
    ref.velocity[j] =
        rotation_vector(reference_->clip.q(k, j).conjugate() * reference_->clip.q(frame_, j));
  }
  const RewardFrame sim = sim_frame();
  previous_local_ = sim.local;
  const FrameImitationReward r =
      imitation_frame_reward(ref, sim, reference_->clip.fps, config_.reward);
  out.imitation = r.total;
  out.terms = r.terms;
  out.errors = r.errors;
  out.residual_force_bw = force.norm() / weight;
  out.residual = residual_force_reward(out.residual_force_bw, config_.reward);
  out.reward = out.imitation + out.residual;

  out.terminal = broke || out.body_distance_m > config_.fall_distance_m;
  if (out.terminal) {
    Eigen::Matrix<double, kNumJoints, 3> p;
    for (int j = 0; j < kNumJoints; ++j) p.row(j) = Eigen::RowVector3d(sim.position[j]);
    out.failure = broke ? Failure::kUnstable : classify(p, reference_->clip, frame_);
    if (!imitation_.failed || broke) imitation_.failure = out.failure;
    if (!imitation_.failed) imitation_.first_failed_frame = frame_ - start_;
    imitation_.failed = true;
  }
  out.truncated = frame_ + 1 >= reference_->clip.frames;
  compute_observation();
  physics::amp_features(h, d, amp_);
  out.amp = amp_;
  return out;
}

Imitation TrackingEnv::imitation() const {
  Imitation out = imitation_;
  const int rows = std::max(frame_ - start_ + 1, 0);
  out.imitated.root_position.conservativeResize(rows, 3);
  out.imitated.local_rotation.conservativeResize(rows, 3 * kNumJoints);
  out.residual_wrench.conservativeResize(rows, 6);
  out.body_distance_m.resize(rows);
  out.self_contact_force_bw.resize(rows);
  return out;
}

}  // namespace dancerl::physics
