#include "synthesis/smoothing.hpp"

#include <algorithm>
#include <cmath>

namespace dancerl::corpus {

double turn_angle(const Quat& a, const Quat& b) {
  return 2.0 * std::acos(std::min(1.0, std::abs(a.dot(b))));
}

int limit_turn_rates(std::vector<Pose>& poses, std::span<const int> joints,
                     double max_rad_per_frame) {
  const int n = static_cast<int>(poses.size());
  int replaced = 0;
  for (const int joint : joints) {
    const size_t j = static_cast<size_t>(joint);
    for (int f = 0; f + 1 < n; ++f) {
      if (turn_angle(poses[f].local[j], poses[f + 1].local[j]) <= max_rad_per_frame) continue;
      int a = f, b = f + 1;
      while (turn_angle(poses[a].local[j], poses[b].local[j]) > max_rad_per_frame * (b - a) &&
             (a > 0 || b < n - 1)) {
        a = std::max(0, a - 1);
        b = std::min(n - 1, b + 1);
      }
      const Quat from = poses[a].local[j], to = poses[b].local[j];
      for (int k = a + 1; k < b; ++k) {
        poses[k].local[j] = from.slerp(double(k - a) / (b - a), to);
        ++replaced;
      }
      f = b - 1;
    }
  }
  return replaced;
}

}  // namespace dancerl::corpus
