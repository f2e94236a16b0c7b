#include "core/control/gae.hpp"

#include "core/nn/tensor.hpp"

namespace dancerl::control {

template <class T>
GaeResult gae(const GaeConfig& config, std::span<const T> rewards, std::span<const T> values,
              std::span<const uint8_t> terminal, std::span<const uint8_t> truncated,
              std::span<const T> bootstrap) {
  const size_t n = rewards.size();
  DANCERL_NN_CHECK(
      values.size() == n && terminal.size() == n && truncated.size() == n && bootstrap.size() == n,
      "gae: spans of different lengths");
  GaeResult out;
  out.advantages.assign(n, 0.0);
  out.returns.assign(n, 0.0);
  double next_advantage = 0.0;
  for (size_t t = n; t-- > 0;) {
    const bool last = t + 1 == n;
    const bool end = last || terminal[t] != 0 || truncated[t] != 0;
    double next_value = 0.0;
    if (terminal[t] == 0) {
      next_value = end ? static_cast<double>(bootstrap[t]) : static_cast<double>(values[t + 1]);
    }
    const double value = static_cast<double>(values[t]);
    const double delta = static_cast<double>(rewards[t]) + config.gamma * next_value - value;
    const double carried = end ? 0.0 : config.gamma * config.lambda * next_advantage;
    out.advantages[t] = delta + carried;
    out.returns[t] = out.advantages[t] + value;
    next_advantage = out.advantages[t];
  }
  return out;
}

template GaeResult gae<float>(const GaeConfig&, std::span<const float>, std::span<const float>,
                              std::span<const uint8_t>, std::span<const uint8_t>,
                              std::span<const float>);
template GaeResult gae<double>(const GaeConfig&, std::span<const double>, std::span<const double>,
                               std::span<const uint8_t>, std::span<const uint8_t>,
                               std::span<const double>);

}  // namespace dancerl::control
