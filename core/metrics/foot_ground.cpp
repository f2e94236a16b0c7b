#include "core/metrics/foot_ground.hpp"

#include <algorithm>
#include <cmath>

namespace dancerl::metrics {

Result<FootGroundResult> foot_ground_deviation(const RowMatrixXd& positions,
                                               const FootGroundOptions& options) {
  if (auto ok = check_positions(positions, 1, "foot-ground deviation"); !ok)
    return std::unexpected(ok.error());
  if (!std::isfinite(options.ground_height_m))
    return fail("foot-ground deviation: the ground height is not finite");
  FootGroundResult r;
  const auto frames = positions.rows();
  const auto joints = positions.cols() / 3;
  r.lowest_height_m.reserve(static_cast<size_t>(frames));
  double below = 0, above = 0;
  for (Eigen::Index t = 0; t < frames; ++t) {
    double lowest = positions(t, 2);
    for (Eigen::Index j = 1; j < joints; ++j) lowest = std::min(lowest, positions(t, 3 * j + 2));
    const double h = lowest - options.ground_height_m;
    r.lowest_height_m.push_back(h);
    below += std::max(0.0, -h);
    above += std::max(0.0, h);
  }
  const double n = static_cast<double>(frames);
  r.penetration_cm = 100.0 * below / n;
  r.floating_cm = 100.0 * above / n;
  r.fgd_cm = r.penetration_cm + r.floating_cm;
  return r;
}

}  // namespace dancerl::metrics
