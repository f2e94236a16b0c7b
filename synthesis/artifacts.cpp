#include "synthesis/artifacts.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "synthesis/ik.hpp"

namespace dancerl::corpus {

ArtifactPlan plan_artifacts(std::span<const std::string_view> types, int frames, double fps,
                            Rng& rng) {
  ArtifactPlan plan;
  const int margin = static_cast<int>(1.5 * fps);
  const int gap = static_cast<int>(0.7 * fps);
  for (const std::string_view type : types) {
    const int length = static_cast<int>(std::lround(fps * rng.uniform(1.0, 1.2)));
    const int lo = margin, hi = frames - margin - length;
    if (hi <= lo) continue;
    // Up to 50 draws for a place clear of the events already placed.
    for (int attempt = 0; attempt < 50; ++attempt) {
      const int start = rng.uniform_int(lo, hi);
      const int end = start + length;
      bool clear = true;
      for (const ArtifactLabel& other : plan.labels)
        if (start < other.end_frame + gap && other.start_frame < end + gap) clear = false;
      if (!clear) continue;
      ArtifactLabel label;
      label.type = std::string(type);
      label.start_frame = start;
      label.end_frame = end;
      if (type == kArmThroughBody) {
        label.part = rng.chance(0.5) ? "left_arm" : "right_arm";
        label.target = rng.chance(0.7) ? "torso" : "head";
        label.magnitude = 1.0;
      } else if (type == kFootSkate) {
        label.part = "feet";
        label.magnitude = rng.uniform(0.45, 0.65);
        const double angle = rng.uniform(0.0, 2.0 * std::numbers::pi);
        plan.skate.push_back(
            {start, end, label.magnitude * Vec2(std::cos(angle), std::sin(angle))});
      } else {
        label.part = "body";
        label.magnitude = rng.uniform(0.2, 0.4);
      }
      if (type != kArmThroughBody) plan.no_flight.push_back({start - 20, end + 20});
      plan.labels.push_back(std::move(label));
      break;
    }
  }
  std::sort(
      plan.labels.begin(), plan.labels.end(),
      [](const ArtifactLabel& a, const ArtifactLabel& b) { return a.start_frame < b.start_frame; });
  return plan;
}

double artifact_weight(const ArtifactLabel& label, int frame) {
  if (frame < label.start_frame || frame >= label.end_frame) return 0.0;
  const double in = double(frame - label.start_frame + 1) / (kArtifactRampFrames + 1);
  const double out = double(label.end_frame - frame) / (kArtifactRampFrames + 1);
  return smoothstep(std::min(in, out));
}

Vec3 arm_artifact_target(const PoseFk& fk, std::string_view target) {
  if (target == "head")
    return fk.position[motion::kHead] + fk.global[motion::kHead] * Vec3(0, 0, 0.09);
  const Vec3 mid = 0.5 * (fk.position[motion::kSpine2] + fk.position[motion::kSpine3]);
  return mid + fk.global[motion::kSpine3] * Vec3(0, -0.02, 0);
}

void apply_artifacts(Dance& dance, const ArtifactPlan& plan, const motion::Skeleton& skeleton) {
  for (const ArtifactLabel& label : plan.labels) {
    for (int f = label.start_frame; f < std::min(label.end_frame, dance.frames()); ++f) {
      const double w = artifact_weight(label, f);
      const auto i = static_cast<size_t>(f);
      if (label.type == kFloating) {
        dance.roots[i].z() += w * label.magnitude;
      } else if (label.type == kArmThroughBody) {
        const Side side = label.part == "left_arm" ? kLeft : kRight;
        Pose reached = dance.poses[i];
        const PoseFk fk = pose_fk(reached, dance.roots[i], skeleton);
        solve_arm(reached, side, dance.roots[i], skeleton, arm_artifact_target(fk, label.target));
        const int joints[] = {side == kLeft ? motion::kLeftShoulder : motion::kRightShoulder,
                              side == kLeft ? motion::kLeftElbow : motion::kRightElbow,
                              side == kLeft ? motion::kLeftWrist : motion::kRightWrist};
        for (const int j : joints) {
          auto& q = dance.poses[i].local[static_cast<size_t>(j)];
          q = motion::slerp(q, reached.local[static_cast<size_t>(j)], w);
        }
      }
    }
  }
}

}  // namespace dancerl::corpus
