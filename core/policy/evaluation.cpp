#include "core/policy/evaluation.hpp"

#include <atomic>
#include <chrono>
#include <numeric>
#include <thread>

#include "core/physics/rewards.hpp"

namespace dancerl::policy {

std::vector<motion::Motion> evaluation_windows(std::span<const motion::Motion> clips, int frames,
                                               int stride) {
  std::vector<motion::Motion> out;
  if (frames < 2 || stride < 1) return out;
  for (const auto& clip : clips)
    for (int start = 0; start + frames <= clip.frames(); start += stride)
      out.push_back(motion::slice(clip, start, frames));
  return out;
}

Result<TrackingEvaluation> evaluate_tracking(const physics::Imitator& imitator,
                                             std::span<const motion::Motion> windows,
                                             const motion::Skeleton& skeleton, int threads) {
  const auto t0 = std::chrono::steady_clock::now();
  struct One {
    double r_imit = 0, error_m = 0;
    bool failed = false;
  };
  std::vector<Result<One>> results(windows.size(), fail("not evaluated"));
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i = next++; i < windows.size(); i = next++) {
      auto imitation = imitator.imitate(windows[i]);
      if (!imitation) {
        results[i] = std::unexpected(imitation.error());
        continue;
      }
      auto reward = physics::imitation_reward(windows[i], imitation->imitated, skeleton);
      if (!reward) {
        results[i] = std::unexpected(reward.error());
        continue;
      }
      const auto& d = imitation->body_distance_m;
      const double error = d.empty() ? 0 : std::accumulate(d.begin(), d.end(), 0.0) / d.size();
      results[i] = One{reward->total, error, imitation->failed};
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::max(1, threads); ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
  TrackingEvaluation e;
  for (size_t i = 0; i < results.size(); ++i) {
    if (!results[i]) return fail("window " + std::to_string(i) + ": " + results[i].error().message);
    e.mean_r_imit += results[i]->r_imit;
    e.mean_body_error_cm += 100 * results[i]->error_m;
    e.falls += results[i]->failed ? 1 : 0;
  }
  e.windows = static_cast<int>(windows.size());
  if (e.windows > 0) {
    e.mean_r_imit /= e.windows;
    e.mean_body_error_cm /= e.windows;
  }
  e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return e;
}

}  // namespace dancerl::policy
