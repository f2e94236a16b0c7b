#pragma once
// Physically imperfect clips, like the flaws of captured dance data, each labelled:
// - arm_through_body: a shoulder and elbow turned so the hand goes inside the chest (or the
//   head) for about a second;
// - foot_skate: the weight-bearing feet glide over the floor (0.45-0.65 m/s) for ~1 s;
// - floating: the whole body 0.2-0.4 m up in the air for ~1 s while not jumping.
// A label's frames [start, end) cover the whole event, including its ramps in and out.

#include <span>
#include <string_view>
#include <vector>

#include "core/motion/skeleton.hpp"
#include "synthesis/choreography.hpp"
#include "storage/corpus/manifest.hpp"
#include "synthesis/rng.hpp"

namespace dancerl::corpus {

inline constexpr int kArtifactRampFrames = 6;

struct ArtifactPlan {
  std::vector<ArtifactLabel> labels;
  std::vector<SkateWindow> skate;     // given to the grounding
  std::vector<FrameRange> no_flight;  // no jump near a floating or skating event
};

// Places one event per entry of `types` in a clip of `frames` frames, apart from each
// other and from the clip's first and last 1.5 s.
ArtifactPlan plan_artifacts(std::span<const std::string_view> types, int frames, double fps,
                            Rng& rng);

// 0 outside the label, rising over kArtifactRampFrames at its start, 1 in its middle,
// falling over its last frames.
double artifact_weight(const ArtifactLabel& label, int frame);

// Applies the floating and arm events to a grounded dance (skating happened during
// grounding).
void apply_artifacts(Dance& dance, const ArtifactPlan& plan, const motion::Skeleton& skeleton);

// Where the arm artifact puts the hand: inside the chest (half-way between Spine2 and
// Spine3, 2 cm in front of the spine) or the head (9 cm above the Head joint).
Vec3 arm_artifact_target(const PoseFk& fk, std::string_view target);

}  // namespace dancerl::corpus
