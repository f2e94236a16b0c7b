#include "learner/advantage.hpp"

#include <algorithm>
#include <cmath>

namespace dancerl::learner {

MeanStd mean_std(std::span<const double> values) {
  MeanStd r;
  if (values.empty()) return r;
  for (const double v : values) r.mean += v;
  r.mean /= static_cast<double>(values.size());
  double ss = 0;
  for (const double v : values) ss += (v - r.mean) * (v - r.mean);
  r.std = std::sqrt(ss / static_cast<double>(values.size()));
  return r;
}

std::vector<double> StatTracker::update(std::span<const std::string> tracks,
                                        std::span<const double> rewards, int* fallbacks) {
  for (size_t i = 0; i < tracks.size(); ++i) {
    std::deque<double>& buffer = buffers_[tracks[i]];
    buffer.push_back(rewards[i]);
    while (static_cast<int>(buffer.size()) > config_.buffer) buffer.pop_front();
  }
  const MeanStd batch = mean_std(rewards);
  std::vector<double> advantages(rewards.size());
  int fallback = 0;
  for (size_t i = 0; i < tracks.size(); ++i) {
    const std::deque<double>& buffer = buffers_[tracks[i]];
    MeanStd s = batch;
    if (static_cast<int>(buffer.size()) >= config_.min_count) {
      const std::vector<double> values(buffer.begin(), buffer.end());
      s = mean_std(values);
    } else {
      ++fallback;
    }
    const double a = (rewards[i] - s.mean) / (s.std + config_.epsilon);
    advantages[i] = std::clamp(a, -config_.clip, config_.clip);
  }
  if (fallbacks != nullptr) *fallbacks = fallback;
  return advantages;
}

}  // namespace dancerl::learner
