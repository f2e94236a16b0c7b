#pragma once
// Foot-ground deviation (FGD), the metric the method's published version adds beside PFC: how
// far the lowest joint of the body is from the ground, per frame, whichever way it is off
// (a body that floats and feet that sink into the floor both count):
//   h_min[t] = min_j z_j[t]                      (the lowest of the 24 joints, m)
//   d[t]     = |h_min[t] - h_ground|
//   FGD      = 100 * mean_t d[t]                 (cm)
// The split into its two signs: penetration_cm = 100 * mean_t max(0, h_ground - h_min[t]),
// floating_cm = 100 * mean_t max(0, h_min[t] - h_ground), so FGD = penetration + floating.
// Joint positions are joint centres (no foot volume): a body standing flat on the floor has
// the foot joints' height above it, as the method's ground truth has (4.9 on AIST++).

#include <vector>

#include "core/common/error.hpp"
#include "core/metrics/positions.hpp"

namespace dancerl::metrics {

struct FootGroundOptions {
  double ground_height_m = 0.0;  // the floor's z (the simulation's floor is z = 0)
};

struct FootGroundResult {
  double fgd_cm = 0;                    // 100 * mean_t |h_min - h_ground|
  double penetration_cm = 0;            // the part below the ground
  double floating_cm = 0;               // the part above it
  std::vector<double> lowest_height_m;  // (frames) h_min[t] - h_ground, signed
};

// positions: (frames x 72), at least 1 frame, finite.
Result<FootGroundResult> foot_ground_deviation(const RowMatrixXd& positions,
                                               const FootGroundOptions& options = {});

}  // namespace dancerl::metrics
