#pragma once
// Turn-rate limits for the generated dances: no joint of a clean clip may turn faster than a
// human joint can.

#include <span>
#include <vector>

#include "synthesis/pose.hpp"

namespace dancerl::corpus {

// Wherever joint j's local rotation turns by more than `max_rad_per_frame` between two
// frames (an arm frame flipping at a singular direction, a move change that snaps), the
// frames around it are replaced by a constant-rate slerp between the last and the first
// frame kept, the span widened on both sides until the rate holds (or the clip ends).
// Returns the number of (frame, joint) rotations replaced.
int limit_turn_rates(std::vector<Pose>& poses, std::span<const int> joints,
                     double max_rad_per_frame);

// The angle (rad) of the rotation from a to b, in [0, pi].
double turn_angle(const Quat& a, const Quat& b);

}  // namespace dancerl::corpus
