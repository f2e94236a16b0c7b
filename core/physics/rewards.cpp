#include "core/physics/rewards.hpp"

#include <cmath>
#include <string>

#include "core/motion/fk.hpp"
#include "core/physics/hinges.hpp"

namespace dancerl::physics {
namespace {

using namespace motion;

// Geodesic angle between two unit quaternions, in [0, pi].
double angle_between(const Quat& a, const Quat& b) {
  const Quat d = a.conjugate() * b;
  return 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
}

struct Prepared {
  Kinematics kinematics;
  std::vector<Quat> local;   // (frames * 24)
  std::vector<Quat> global;  // (frames * 24)
  const Quat& l(int f, int j) const { return local[static_cast<size_t>(f) * kNumJoints + j]; }
  const Quat& g(int f, int j) const { return global[static_cast<size_t>(f) * kNumJoints + j]; }
};

Prepared prepare(const Motion& m, const Skeleton& skeleton) {
  Prepared p;
  p.kinematics = forward_kinematics(m, skeleton);
  const size_t n = static_cast<size_t>(m.frames()) * kNumJoints;
  p.local.resize(n);
  p.global.resize(n);
  for (int f = 0; f < m.frames(); ++f)
    for (int j = 0; j < kNumJoints; ++j) {
      const size_t i = static_cast<size_t>(f) * kNumJoints + j;
      p.local[i] = axis_angle_to_quat(m.rotation(f, j)).normalized();
      p.global[i] = Quat(p.kinematics.global_rotation(f, j)).normalized();
    }
  return p;
}

// Angular velocity of joint j's local rotation over the interval starting at frame f (the
// last frame uses the interval before it), body frame, per frame.
Vec3 local_velocity(const Prepared& p, int frames, int f, int j) {
  if (frames < 2) return Vec3::Zero();
  const int a = std::min(f, frames - 2);
  return rotation_vector(p.l(a, j).conjugate() * p.l(a + 1, j));
}

Status check_pair(const Motion& reference, const Motion& imitated) {
  if (auto ok = check_motion(reference, "reference"); !ok) return ok;
  if (auto ok = check_motion(imitated, "imitated motion"); !ok) return ok;
  if (reference.frames() != imitated.frames())
    return fail("imitation reward: reference has " + std::to_string(reference.frames()) +
                " frames, imitated motion " + std::to_string(imitated.frames()));
  if (std::abs(reference.fps - imitated.fps) > 1e-9)
    return fail("imitation reward: reference and imitated motion differ in frame rate");
  return {};
}

void frame_of(const Prepared& p, int frames, int f, RewardFrame& out) {
  for (int j = 0; j < kNumJoints; ++j) {
    out.local[j] = p.l(f, j);
    out.global[j] = p.g(f, j);
    out.position[j] = p.kinematics.position(f, j);
    out.velocity[j] = local_velocity(p, frames, f, j);
  }
}

}  // namespace

FrameImitationReward imitation_frame_reward(const RewardFrame& x, const RewardFrame& y, double fps,
                                            const RewardConfig& config) {
  auto norm = [&](double length) { return config.squared_errors ? length * length : length; };
  std::array<double, kNumImitationTerms> e{};
  for (int j = 0; j < kNumJoints; ++j) {
    e[kLocalRotation] += norm(angle_between(x.local[j], y.local[j]));
    const Vec3 dw = (x.velocity[j] - y.velocity[j]) * fps;
    e[kJointVelocity] += norm(dw.norm());
    e[kWorldPosition] += norm((x.position[j] - y.position[j]).norm());
    e[kGlobalRotation] += norm(angle_between(x.global[j], y.global[j]));
  }
  FrameImitationReward out;
  for (int s = 0; s < kNumImitationTerms; ++s) {
    e[s] /= kNumJoints;
    out.terms[s] = config.weights[s] * std::exp(-config.scales[s] * e[s]);
    out.errors[s] = e[s];
    out.total += out.terms[s];
  }
  return out;
}

double residual_force_reward(double force_bw, const RewardConfig& config) {
  return config.residual_weight * std::exp(-config.residual_scale * force_bw * force_bw);
}

Result<ImitationReward> imitation_reward(const Motion& reference, const Motion& imitated,
                                         const Skeleton& skeleton, const RewardConfig& config) {
  if (auto ok = check_pair(reference, imitated); !ok) return std::unexpected(ok.error());
  const int n = reference.frames();
  const Prepared x = prepare(reference, skeleton);
  const Prepared y = prepare(imitated, skeleton);
  ImitationReward out;
  out.per_frame.resize(n);
  out.per_frame_terms.resize(n);
  RewardFrame a, b;
  for (int f = 0; f < n; ++f) {
    frame_of(x, n, f, a);
    frame_of(y, n, f, b);
    const FrameImitationReward r = imitation_frame_reward(a, b, reference.fps, config);
    for (int s = 0; s < kNumImitationTerms; ++s) {
      out.terms[s] += r.terms[s] / n;
      out.errors[s] += r.errors[s] / n;
    }
    out.per_frame[f] = r.total;
    out.per_frame_terms[f] = r.terms;
    out.total += r.total / n;
  }
  return out;
}

Result<PolicyReward> policy_reward(const Motion& reference, const Imitation& imitation,
                                   const Skeleton& skeleton, const RewardConfig& config) {
  auto imit = imitation_reward(reference, imitation.imitated, skeleton, config);
  if (!imit) return std::unexpected(imit.error());
  const int n = reference.frames();
  if (imitation.residual_wrench.rows() != n || imitation.residual_wrench.cols() != 6)
    return fail("policy reward: residual wrench must be frames x 6");
  if (!(imitation.body_weight_n > 0)) return fail("policy reward: body weight must be > 0");
  if (!imitation.residual_wrench.allFinite()) return fail("policy reward: non-finite wrench");
  PolicyReward out;
  out.per_frame.assign(n, 0.0);
  const int failed_from =
      imitation.failed && imitation.first_failed_frame >= 0 ? imitation.first_failed_frame : n;
  for (int f = 0; f < std::min(failed_from, n); ++f) {
    const double force_bw =
        imitation.residual_wrench.row(f).head<3>().norm() / imitation.body_weight_n;
    const double residual = residual_force_reward(force_bw, config);
    out.per_frame[f] = imit->per_frame[f] + residual;
    out.imitation += imit->per_frame[f] / n;
    out.residual += residual / n;
  }
  out.total = out.imitation + out.residual;
  return out;
}

Result<AntiFreezingReward> anti_freezing_reward(const Motion& motion, const RewardConfig& config) {
  if (auto ok = check_motion(motion); !ok) return std::unexpected(ok.error());
  const int n = motion.frames();
  constexpr int kChannels = 3 * kNumJoints + 3;
  const double unit = config.anti_freezing_per_second ? motion.fps : 1.0;
  // Per-frame changes of the 75 parameters: (n - 1) x 75.
  RowMatrixXd velocity(std::max(n - 1, 0), kChannels);
  std::vector<Quat> prev(kNumJoints), next(kNumJoints);
  for (int j = 0; j < kNumJoints && n > 0; ++j) prev[j] = axis_angle_to_quat(motion.rotation(0, j));
  for (int f = 0; f + 1 < n; ++f) {
    for (int j = 0; j < kNumJoints; ++j) {
      next[j] = axis_angle_to_quat(motion.rotation(f + 1, j));
      velocity.block<1, 3>(f, 3 * j) = rotation_vector(prev[j].conjugate() * next[j]).transpose();
    }
    velocity.block<1, 3>(f, 3 * kNumJoints) =
        motion.root_position.row(f + 1) - motion.root_position.row(f);
    std::swap(prev, next);
  }
  velocity *= unit;
  AntiFreezingReward out;
  if (n >= 2) out.velocity = velocity.squaredNorm() / static_cast<double>(velocity.size());
  if (n >= 3) {
    const RowMatrixXd acceleration = (velocity.bottomRows(n - 2) - velocity.topRows(n - 2)) * unit;
    out.acceleration = acceleration.squaredNorm() / static_cast<double>(acceleration.size());
  }
  out.total = out.velocity + out.acceleration;
  return out;
}

}  // namespace dancerl::physics
