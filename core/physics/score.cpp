#include "core/physics/score.hpp"

#include <chrono>
#include <cmath>
#include <string>

#include "core/metrics/foot_contact.hpp"
#include "core/metrics/foot_ground.hpp"
#include "core/metrics/geometric_features.hpp"
#include "core/metrics/kinetic_features.hpp"
#include "core/motion/fk.hpp"
#include "core/physics/humanoid.hpp"

namespace dancerl::physics {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Rewards must never be NaN (the learner normalizes them): a non-finite value is replaced by
// the worst score and marks the imitation failed. Not expected to happen (the imitator holds
// the last pose when MuJoCo goes unstable), so this is a last guard.
double finite_or(double value, double worst, Score& score) {
  if (std::isfinite(value)) return value;
  score.failed = true;
  if (score.first_failed_frame < 0) score.first_failed_frame = 0;
  score.failure = failure_name(Failure::kUnstable);
  return worst;
}

}  // namespace

const double* Score::metric(std::string_view name) const {
  for (const auto& [key, value] : metrics)
    if (key == name) return &value;
  return nullptr;
}

metrics::BodyModel body_model_from_geoms(const std::vector<PartGeom>& geoms) {
  metrics::BodyModel body;
  for (const PartGeom& g : geoms) {
    metrics::BodyPart p;
    p.joint = g.joint;
    switch (g.shape) {
      case PartGeom::Shape::kCapsule:
        p.shape = metrics::BodyPart::Shape::kCapsule;
        p.from = g.from;
        p.to = g.to;
        p.radius_m = g.radius_m;
        break;
      case PartGeom::Shape::kBox:
        p.shape = metrics::BodyPart::Shape::kBox;
        p.from = g.centre;
        p.half_size_m = g.half_size;
        break;
      case PartGeom::Shape::kSphere:
        p.shape = metrics::BodyPart::Shape::kSphere;
        p.from = g.centre;
        p.radius_m = g.radius_m;
        break;
    }
    body.parts.push_back(p);
  }
  body.excluded_pairs = excluded_body_pairs();
  return body;
}

Scorer::Scorer(const ScoreConfig& config) : config_(config) {
  auto humanoid = make_humanoid(motion::make_skeleton(config.height_m), config.humanoid);
  if (humanoid) {
    humanoid_ = *humanoid;
  } else {
    build_error_ = humanoid.error();
    return;
  }
  prepare();
}

Scorer::Scorer(std::shared_ptr<const Humanoid> humanoid, const ScoreConfig& config)
    : config_(config), humanoid_(std::move(humanoid)) {
  if (!humanoid_) {
    build_error_ = Error{"scorer: no humanoid given"};
    return;
  }
  config_.height_m = humanoid_->skeleton().height_m;
  config_.humanoid = humanoid_->config();
  prepare();
}

void Scorer::prepare() {
  imitator_ = std::make_unique<TrackingImitator>(humanoid_, config_.imitator);
  const motion::Skeleton& skeleton = humanoid_->skeleton();
  body_ = config_.penetration_volumes == PenetrationVolumes::kPhysics
              ? body_model_from_geoms(part_geoms(skeleton))
              : metrics::default_body_model(skeleton);
}

Result<Score> Scorer::score(const motion::Motion& reference, std::span<const double> beat_times_s) {
  if (!humanoid_) return std::unexpected(build_error_);
  if (auto ok = check_motion(reference, "motion"); !ok) return std::unexpected(ok.error());
  if (reference.frames() < 3)
    return fail("motion: " + std::to_string(reference.frames()) +
                " frames; scoring needs at least 3 (velocities and accelerations)");
  for (double t : beat_times_s)
    if (!std::isfinite(t)) return fail("beats: a beat time is not finite");
  const motion::Skeleton& skeleton = humanoid_->skeleton();

  Score score;
  auto start = std::chrono::steady_clock::now();
  auto imitation = external_ ? external_->imitate(reference) : imitator_->imitate(reference, workspace_);
  if (!imitation) return std::unexpected(imitation.error());
  auto imit = imitation_reward(reference, imitation->imitated, skeleton, config_.rewards);
  if (!imit) return std::unexpected(imit.error());
  auto policy = policy_reward(reference, *imitation, skeleton, config_.rewards);
  if (!policy) return std::unexpected(policy.error());
  auto anti = anti_freezing_reward(reference, config_.rewards);
  if (!anti) return std::unexpected(anti.error());
  score.imitate_seconds = seconds_since(start);

  score.failed = imitation->failed;
  score.first_failed_frame = imitation->first_failed_frame;
  score.failure = failure_name(imitation->failure);
  score.physics_steps = imitation->physics_steps;
  score.r_imit = finite_or(imit->total, 0.0, score);
  score.r_policy = finite_or(policy->total, 0.0, score);
  score.r_anti = finite_or(anti->total, 0.0, score);

  start = std::chrono::steady_clock::now();
  auto& m = score.metrics;
  const motion::Kinematics kinematics = motion::forward_kinematics(reference, skeleton);
  const metrics::PenetrationOptions penetration_options{.mesh = config_.penetration_mesh};
  auto penetration = metrics::penetration(kinematics, body_, penetration_options);
  if (!penetration) return std::unexpected(penetration.error());
  m.emplace_back("penetration_rate", penetration->rate);
  score.penetrating_parts = std::move(penetration->parts_per_frame);
  auto pfc = metrics::physical_foot_contact(kinematics.positions, reference.fps);
  if (!pfc) return std::unexpected(pfc.error());
  m.emplace_back("pfc", pfc->pfc);
  auto fgd = metrics::foot_ground_deviation(kinematics.positions);
  if (!fgd) return std::unexpected(fgd.error());
  m.emplace_back("fgd", fgd->fgd_cm);
  if (!beat_times_s.empty()) {
    const auto beats = metrics::beat_frames_from_times(beat_times_s, reference.fps);
    // BAS is undefined when no beat lies in the clip: the metric is left out then.
    auto bas = metrics::beat_alignment_score(kinematics.positions, beats, config_.beat_alignment);
    if (bas) m.emplace_back("bas", *bas);
  }
  auto magnitude = metrics::magnitude_of_motion(reference, config_.magnitude);
  if (!magnitude) return std::unexpected(magnitude.error());
  m.emplace_back("magnitude", *magnitude);
  m.emplace_back("mean_residual_force", imitation->mean_residual_force_bw());
  m.emplace_back("max_residual_force", imitation->max_residual_force_bw());
  m.emplace_back("self_contact_force", imitation->mean_self_contact_force_bw());
  double distance_sum = 0, distance_max = 0;
  for (double d : imitation->body_distance_m) {
    distance_sum += d;
    distance_max = std::max(distance_max, d);
  }
  m.emplace_back("mean_body_distance", distance_sum / reference.frames());
  m.emplace_back("max_body_distance", distance_max);
  m.emplace_back("r_imit_local_rotation", imit->terms[kLocalRotation]);
  m.emplace_back("r_imit_joint_velocity", imit->terms[kJointVelocity]);
  m.emplace_back("r_imit_world_position", imit->terms[kWorldPosition]);
  m.emplace_back("r_imit_global_rotation", imit->terms[kGlobalRotation]);
  m.emplace_back("r_policy_residual", policy->residual);
  m.emplace_back("r_anti_velocity", anti->velocity);
  m.emplace_back("r_anti_acceleration", anti->acceleration);
  if (config_.imitated_metrics) {
    const motion::Kinematics sim = motion::forward_kinematics(imitation->imitated, skeleton);
    auto sim_penetration = metrics::penetration(sim, body_, penetration_options);
    if (!sim_penetration) return std::unexpected(sim_penetration.error());
    m.emplace_back("imitated_penetration_rate", sim_penetration->rate);
    auto sim_pfc = metrics::physical_foot_contact(sim.positions, reference.fps);
    if (!sim_pfc) return std::unexpected(sim_pfc.error());
    m.emplace_back("imitated_pfc", sim_pfc->pfc);
  }
  if (config_.features) {
    auto kinetic = metrics::kinetic_features(
        kinematics.positions, metrics::KineticOptions{.frame_time_s = 1.0 / reference.fps});
    if (!kinetic) return std::unexpected(kinetic.error());
    score.kinetic_features.assign(kinetic->data(), kinetic->data() + kinetic->size());
    auto geometric =
        metrics::geometric_features(kinematics.positions, metrics::geometric_options_for(skeleton));
    if (!geometric) return std::unexpected(geometric.error());
    score.geometric_features.assign(geometric->data(), geometric->data() + geometric->size());
  }
  for (auto& [name, value] : m)
    if (!std::isfinite(value)) value = 0;  // metrics are checked finite; a last guard
  score.metrics_seconds = seconds_since(start);
  score.imitated = std::move(imitation->imitated);
  return score;
}

}  // namespace dancerl::physics
