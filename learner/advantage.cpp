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

// One reference set's normalization, its statistics computed once: z-scores of the values,
// or (AdvantageConfig::ranks) z-scores of their mid-ranks (0-based; ties share the mean of
// their ranks; a value not among them ranks half-way between its neighbours).
class Reference {
 public:
  Reference(std::span<const double> values, const AdvantageConfig& config)
      : config_(config) {
    if (!config.ranks) {
      stats_ = mean_std(values);
      return;
    }
    sorted_.assign(values.begin(), values.end());
    std::sort(sorted_.begin(), sorted_.end());
    std::vector<double> ranks;
    ranks.reserve(values.size());
    for (const double v : values) ranks.push_back(mid_rank(v));
    stats_ = mean_std(ranks);
  }

  double normalize(double value) const {
    const double x = config_.ranks ? mid_rank(value) : value;
    return (x - stats_.mean) / (stats_.std + config_.epsilon);
  }

 private:
  double mid_rank(double value) const {
    const auto below = std::lower_bound(sorted_.begin(), sorted_.end(), value);
    const auto above = std::upper_bound(below, sorted_.end(), value);
    return static_cast<double>(below - sorted_.begin()) + (static_cast<double>(above - below) - 1) / 2;
  }

  std::vector<double> sorted_;  // the values, sorted (ranks only)
  AdvantageConfig config_;
  MeanStd stats_;
};

}  // namespace

std::vector<double> StatTracker::update(std::span<const std::string> tracks,
                                        std::span<const double> rewards, int* fallbacks) {
  for (size_t i = 0; i < tracks.size(); ++i) {
    std::deque<double>& buffer = buffers_[tracks[i]];
    buffer.push_back(rewards[i]);
    while (static_cast<int>(buffer.size()) > config_.buffer) buffer.pop_front();
  }
  std::vector<double> advantages(rewards.size());
  const Reference batch(rewards, config_);
  std::map<std::string, Reference> by_track;  // each track's buffer, normalized once
  int fallback = 0;
  for (size_t i = 0; i < tracks.size(); ++i) {
    const std::deque<double>& buffer = buffers_[tracks[i]];
    const Reference* reference = &batch;
    if (static_cast<int>(buffer.size()) >= config_.min_count) {
      auto found = by_track.find(tracks[i]);
      if (found == by_track.end())
        found = by_track.emplace(tracks[i], Reference(std::vector<double>(buffer.begin(), buffer.end()), config_)).first;
      reference = &found->second;
    } else {
      ++fallback;
    }
    advantages[i] = std::clamp(reference->normalize(rewards[i]), -config_.clip, config_.clip);
  }
  if (fallbacks != nullptr) *fallbacks = fallback;
  return advantages;
}

}  // namespace dancerl::learner
