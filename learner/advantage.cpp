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

namespace {

// The mid-rank of `value` among `values` (0-based; ties share the mean of their ranks; a
// value not among them ranks half-way between its neighbours).
double mid_rank(std::span<const double> values, double value) {
  double below = 0, equal = 0;
  for (const double v : values) {
    below += v < value ? 1 : 0;
    equal += v == value ? 1 : 0;
  }
  return below + (equal - 1) / 2;
}

// (value - mean) / (std + epsilon) over `values`, or the same of value's mid-rank among the
// mid-ranks of `values`.
double normalized(std::span<const double> values, double value, const AdvantageConfig& config) {
  if (!config.ranks) {
    const MeanStd s = mean_std(values);
    return (value - s.mean) / (s.std + config.epsilon);
  }
  std::vector<double> ranks;
  ranks.reserve(values.size());
  for (const double v : values) ranks.push_back(mid_rank(values, v));
  const MeanStd s = mean_std(ranks);
  return (mid_rank(values, value) - s.mean) / (s.std + config.epsilon);
}

}  // namespace

std::vector<double> StatTracker::update(std::span<const std::string> tracks,
                                        std::span<const double> rewards, int* fallbacks) {
  for (size_t i = 0; i < tracks.size(); ++i) {
    std::deque<double>& buffer = buffers_[tracks[i]];
    buffer.push_back(rewards[i]);
    while (static_cast<int>(buffer.size()) > config_.buffer) buffer.pop_front();
  }
  std::vector<double> advantages(rewards.size());
  int fallback = 0;
  for (size_t i = 0; i < tracks.size(); ++i) {
    const std::deque<double>& buffer = buffers_[tracks[i]];
    double a = 0;
    if (static_cast<int>(buffer.size()) >= config_.min_count) {
      const std::vector<double> values(buffer.begin(), buffer.end());
      a = normalized(values, rewards[i], config_);
    } else {
      ++fallback;
      a = normalized(rewards, rewards[i], config_);
    }
    advantages[i] = std::clamp(a, -config_.clip, config_.clip);
  }
  if (fallbacks != nullptr) *fallbacks = fallback;
  return advantages;
}

}  // namespace dancerl::learner
