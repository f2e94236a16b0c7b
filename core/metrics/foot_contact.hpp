#pragma once
// Physical Foot Contact score (PFC), EDGE (Tseng et al. 2023), eval/eval_pfc.py, per clip:
//   v_t = (p_root[t+1] - p_root[t]) / dt, a_t = (v_{t+1} - v_t) / dt        (frames - 2 values)
//   a_t.z = max(a_t.z, 0); a_n[t] = |a_t| / max_t |a_t|
//   d_j[t] = |horizontal (x, y) part of p_j[t+2] - p_j[t+1]|                  (per frame, m)
//   m_L[t] = min(d_L_Ankle, d_L_Foot), m_R[t] = min(d_R_Ankle, d_R_Foot)
//   PFC = 10^4 * mean_t m_L[t] * m_R[t] * a_n[t]
// The mean over clips is the caller's (EDGE reports 10^4 x the mean over clips of the mean
// over frames, which is the mean of these values). Where the root never accelerates
// (max |a| = 0) EDGE divides 0 by 0; we take a_n = 0, so PFC = 0, and do the same below
// kMinRootAcceleration, where |a| is rounding noise of a uniform drift that normalising
// would turn into a_n = 1.

#include <vector>

#include "core/common/error.hpp"
#include "core/metrics/positions.hpp"

namespace dancerl::metrics {

inline constexpr double kMinRootAcceleration = 1e-6;  // m/s^2

struct FootContactResult {
  double pfc = 0;                          // 10^4 * mean of the per-frame terms
  double max_root_acceleration = 0;        // max_t |a_t|, m/s^2: what a_n is divided by
  std::vector<double> root_acceleration;   // (frames - 2) a_n, in [0, 1]
  std::vector<double> left_displacement;   // (frames - 2) m_L, m per frame
  std::vector<double> right_displacement;  // (frames - 2) m_R, m per frame
};

// positions: (frames x 72), at least 3 frames. fps only scales a before it is normalised
// (EDGE's DT = 1/30), so it does not change the score; it is checked to be positive.
Result<FootContactResult> physical_foot_contact(const RowMatrixXd& positions, double fps = 30.0);

}  // namespace dancerl::metrics
