#pragma once
// The held-out tracking evaluation: a fixed set of reference windows (the test split's clean
// clips) imitated by any Imitator (the learned policy, the PD tracker), scored by eq. 5 of
// the paper on the whole window, with the falls (PHC's 0.25 m test) and the mean body error.

#include <span>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "core/motion/motion.hpp"
#include "core/physics/imitator.hpp"

namespace dancerl::policy {

struct TrackingEvaluation {
  int windows = 0;
  double mean_r_imit = 0;        // eq. 5 of the imitated against the reference, per window
  int falls = 0;                 // windows whose imitation failed
  double mean_body_error_cm = 0; // mean over windows and frames of the mean joint distance
  double seconds = 0;
};

// Windows of `frames` frames every `stride` frames of each clip (ids name them in errors).
std::vector<motion::Motion> evaluation_windows(std::span<const motion::Motion> clips, int frames,
                                               int stride);

// Imitates every window on `threads` threads (the Imitator is thread-safe).
Result<TrackingEvaluation> evaluate_tracking(const physics::Imitator& imitator,
                                             std::span<const motion::Motion> windows,
                                             const motion::Skeleton& skeleton, int threads = 1);

}  // namespace dancerl::policy
