#pragma once
// The noise schedule and the DDIM timestep grid.
//
// Cosine schedule (Nichol & Dhariwal 2021, as EDGE uses it): with f(t) =
// cos^2(((t/T) + s)/(1 + s) * pi/2), beta_t = min(1 - f(t+1)/f(t), 0.999) for t = 0..T-1,
// alpha_bar_t = prod_{i<=t} (1 - beta_i). s = 0.008, T = 1000 (EDGE).

#include <vector>

namespace dancerl::diffusion {

struct NoiseSchedule {
  int steps = 0;                    // T
  std::vector<double> betas;        // (T)
  std::vector<double> alpha_bar;    // (T) cumulative product of (1 - beta)

  double signal(int t) const;       // sqrt(alpha_bar_t)
  double noise(int t) const;        // sqrt(1 - alpha_bar_t)
};

NoiseSchedule cosine_schedule(int steps = 1000, double s = 0.008, double max_beta = 0.999);

// The DDIM grid: round(linspace(T - 1, 0, sampling_steps + 1)), descending, so step k goes
// from grid[k] to grid[k + 1]. The last step lands on t = 0 (alpha_bar_0 ~ 1 - 4e-5), not on
// alpha = 1, so every step keeps sigma > 0 and a defined log-probability (DDPO's choice,
// "set_alpha_to_one = False"); EDGE's own sampler returns x0_hat at its last step instead.
std::vector<int> ddim_timesteps(int train_steps, int sampling_steps);

}  // namespace dancerl::diffusion
