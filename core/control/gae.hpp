#pragma once
// Generalized advantage estimation (Schulman et al. 2016, eq. 16) over a buffer of one
// actor's steps in time order, several episodes concatenated:
//   delta_t = r_t + gamma V_next(t) - V(s_t)
//   A_t     = delta_t + gamma lambda (1 - end_t) A_{t+1},   R_t = A_t + V(s_t)
// where the episode ends at t (end_t) when terminal_t (a fall: V_next = 0, no bootstrap) or
// truncated_t (a time limit or the end of the clip: V_next = bootstrap_t, the value of the
// state the episode was cut before). The last step of the buffer always ends the sum; if it
// is neither terminal nor truncated (a rollout cut mid-episode) it is bootstrapped from
// bootstrap_t too. Elsewhere V_next(t) = V(s_{t+1}) and bootstrap_t is not read.

#include <cstdint>
#include <span>
#include <vector>

namespace dancerl::control {

struct GaeConfig {
  double gamma = 0.99;
  double lambda = 0.95;
};

struct GaeResult {
  std::vector<double> advantages;
  std::vector<double> returns;  // advantages + values: the value function's targets
};

// All spans have one element per step. Computed in double.
template <class T>
GaeResult gae(const GaeConfig& config, std::span<const T> rewards, std::span<const T> values,
              std::span<const uint8_t> terminal, std::span<const uint8_t> truncated,
              std::span<const T> bootstrap);

}  // namespace dancerl::control
