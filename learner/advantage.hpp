#pragma once
// Per-track reward normalization (the paper's eq. 3; DDPO's PerPromptStatTracker):
//   A_i = clip((r_i - mu_i(c)) / (sigma_i(c) + 1e-6), -5, 5),  i in {imit, anti} (and FGD,
//   the method's published version: r_FGD = -fgd, gamma in its eq. 4; LearnerOptions::fgd_weight),
// with mu, sigma over a buffer of the last `buffer` rewards of track c (this batch's
// included). Until a track's buffer holds `min_count` rewards, the statistics of the whole
// current batch stand in for it. Stateful across iterations; saved with the learner.
//
// With `ranks` (an experiment beyond the paper, `--rank-advantages`) r_i is replaced by its
// mid-rank among the same reference rewards (ties share one) before the normalization, so
// A_i depends only on the order of the rewards: a heavy-tailed reward (the self-contact
// force: most samples ~0, a few large) no longer puts most of the step on its one outlier.

#include <cstdint>
#include <deque>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "core/common/error.hpp"

namespace dancerl::learner {

struct AdvantageConfig {
  int buffer = 16;
  int min_count = 16;
  double clip = 5.0;
  double epsilon = 1e-6;
  bool ranks = false;
};

// One reward term (imit or anti) of every track.
class StatTracker {
 public:
  explicit StatTracker(const AdvantageConfig& config = {}) : config_(config) {}

  // Adds the batch's rewards to the buffers, then returns their advantages (same order).
  // tracks[i] names the music of rewards[i]. `fallbacks` (optional) counts the samples
  // normalized with the batch statistics.
  std::vector<double> update(std::span<const std::string> tracks, std::span<const double> rewards,
                             int* fallbacks = nullptr);

  const std::map<std::string, std::deque<double>>& buffers() const { return buffers_; }
  void set_buffers(std::map<std::string, std::deque<double>> buffers) { buffers_ = std::move(buffers); }
  const AdvantageConfig& config() const { return config_; }

 private:
  AdvantageConfig config_;
  std::map<std::string, std::deque<double>> buffers_;
};

// mean and standard deviation (population, as numpy's default) of values.
struct MeanStd {
  double mean = 0;
  double std = 0;
};
MeanStd mean_std(std::span<const double> values);

}  // namespace dancerl::learner
