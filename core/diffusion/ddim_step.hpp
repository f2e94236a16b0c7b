#pragma once
// One DDIM step with eta > 0, its exact log-probability and the gradient of that
// log-probability with respect to the network's x0 prediction (DDPO; docs/method.md):
//   eps_hat = (x_t - sqrt(a_t) x0_hat) / sqrt(1 - a_t)
//   sigma   = eta sqrt((1 - a_prev)/(1 - a_t) (1 - a_t/a_prev))
//   mean    = sqrt(a_prev) x0_hat + sqrt(1 - a_prev - sigma^2) eps_hat
//   x_prev  = mean + sigma z,  z ~ N(0, I)
//   log p   = mean_i [ -(x_prev_i - mean_i)^2 / (2 sigma^2) - log sigma - log(2 pi)/2 ]
// We average over dimensions (DDPO's convention), so log p and its gradient do not scale
// with the size of the motion. x_prev is data: the gradient flows through mean only.

#include <span>

namespace dancerl::diffusion {

struct DdimCoefficients {
  double a_t = 0, a_prev = 0;  // alpha_bar at t and at t_prev
  double sigma = 0;
  double c_x0 = 0;  // mean = c_x0 * x0_hat + c_xt * x_t
  double c_xt = 0;
};

DdimCoefficients ddim_coefficients(double a_t, double a_prev, double eta);

// mean = c_x0 * x0_hat + c_xt * x_t, elementwise. All spans have the same length.
void ddim_mean(const DdimCoefficients& c, std::span<const float> x0_hat, std::span<const float> x_t,
               std::span<float> mean);

// x_prev = mean + sigma * z.
void ddim_sample_prev(const DdimCoefficients& c, std::span<const float> mean,
                      std::span<const float> z, std::span<float> x_prev);

// Mean over dimensions of the Gaussian log-density of x_prev under N(mean, sigma^2 I).
double ddim_log_prob(const DdimCoefficients& c, std::span<const float> mean,
                     std::span<const float> x_prev);

// d log p / d x0_hat (elementwise) = (x_prev - mean) / sigma^2 * c_x0 / n, times `scale`
// (the advantage of the sample, say), written into grad_x0.
void ddim_log_prob_grad_x0(const DdimCoefficients& c, std::span<const float> mean,
                           std::span<const float> x_prev, double scale, std::span<float> grad_x0);

}  // namespace dancerl::diffusion
