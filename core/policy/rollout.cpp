#include "core/policy/rollout.hpp"

#include <chrono>
#include <cmath>

#include "core/control/rng.hpp"

namespace dancerl::policy {

namespace {

bool all_finite(const Matrix<float>& m) {
  return m.allFinite();
}

bool all_finite(const std::vector<float>& v) {
  for (float x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

// Picks (clip, start frame) uniformly over every frame that has a next one.
std::pair<int, int> draw_start(const PreparedReferences& references, control::Rng& rng) {
  int64_t total = 0;
  for (const auto& clip : references.clips) total += std::max(0, clip->frames() - 1);
  int64_t pick = static_cast<int64_t>(rng.next_below(static_cast<uint64_t>(total)));
  for (size_t c = 0; c < references.clips.size(); ++c) {
    const int starts = std::max(0, references.clips[c]->frames() - 1);
    if (pick < starts) return {static_cast<int>(c), static_cast<int>(pick)};
    pick -= starts;
  }
  return {0, 0};  // not reached: pick < total
}

}  // namespace

Result<PreparedReferences> prepare_references(const physics::Humanoid& humanoid,
                                              const ReferenceSet& references) {
  PreparedReferences out;
  for (size_t c = 0; c < references.size(); ++c) {
    auto prepared = physics::prepare_env_reference(humanoid, references.clips[c]);
    if (!prepared) return fail(references.ids[c] + ": " + prepared.error().message);
    out.ids.push_back(references.ids[c]);
    out.clips.push_back(std::move(*prepared));
  }
  return out;
}

Status Rollout::validate(Index observation_size, Index action_size, Index feature_size) const {
  const Index t = steps();
  if (t <= 0) return fail("rollout has no step");
  if (observations.cols() != observation_size)
    return fail("rollout observations have " + std::to_string(observations.cols()) +
                " columns, the policy " + std::to_string(observation_size));
  if (actions.rows() != t || actions.cols() != action_size)
    return fail("rollout actions are not (" + std::to_string(t) + " x " +
                std::to_string(action_size) + ")");
  if (features.rows() != t || features.cols() != 2 * feature_size)
    return fail("rollout features are not (" + std::to_string(t) + " x " +
                std::to_string(2 * feature_size) + ")");
  if (static_cast<Index>(log_probs.size()) != t || static_cast<Index>(rewards.size()) != t ||
      static_cast<Index>(flags.size()) != t)
    return fail("rollout log-probabilities, rewards or flags do not have one value per step");
  Index truncated = 0;
  for (uint8_t f : flags) {
    if (f > (kTerminal | kTruncated) || f == (kTerminal | kTruncated))
      return fail("rollout has a step flagged " + std::to_string(f));
    if (f & kTruncated) ++truncated;
  }
  if (flags.back() == 0) return fail("rollout's last step does not end an episode");
  if (final_observations.rows() != truncated ||
      (truncated > 0 && final_observations.cols() != observation_size))
    return fail("rollout has " + std::to_string(final_observations.rows()) +
                " final observations for " + std::to_string(truncated) + " truncated steps");
  if (!all_finite(observations) || !all_finite(actions) || !all_finite(features) ||
      !all_finite(final_observations) || !all_finite(log_probs) || !all_finite(rewards))
    return fail("rollout holds a value that is not finite");
  return {};
}

Result<Rollout> collect_rollout(physics::TrackingEnv& env, const ActingPolicy& policy,
                                const PreparedReferences& references, const RolloutConfig& config,
                                uint64_t seed) {
  const auto t0 = std::chrono::steady_clock::now();
  if (references.size() == 0) return fail("no reference clip to track");
  if (config.steps <= 0 || config.max_episode_steps <= 0)
    return fail("rollout steps and episode steps must be positive");
  const Index o = env.observation_size(), a = env.action_size(), f = env.amp_feature_size();
  if (policy.model.config.observations != o || policy.model.config.actions != a)
    return fail("the policy's sizes (" + std::to_string(policy.model.config.observations) + ", " +
                std::to_string(policy.model.config.actions) + ") do not fit the environment's (" +
                std::to_string(o) + ", " + std::to_string(a) + ")");
  const Index steps = config.steps;
  Rollout r;
  r.seed = seed;
  r.observations.resize(steps, o);
  r.actions.resize(steps, a);
  r.features.resize(steps, 2 * f);
  r.log_probs.resize(static_cast<size_t>(steps));
  r.rewards.resize(static_cast<size_t>(steps));
  r.flags.assign(static_cast<size_t>(steps), 0);
  std::vector<std::vector<float>> finals;

  control::Rng rng{seed, 0};
  typename control::GaussianPolicy<float>::Workspace ws;
  const std::span<const float> params(policy.model.params);
  Matrix<float> raw(1, o), action(1, a);
  std::vector<double> action_d(static_cast<size_t>(a));
  bool need_reset = true;
  int episode_steps = 0;
  double episode_return = 0;
  for (Index t = 0; t < steps; ++t) {
    if (need_reset) {
      const auto [clip, start] = draw_start(references, rng);
      if (auto s = env.reset(references.clips[clip], start); !s)
        return fail(references.ids[clip] + ": " + s.error().message);
      need_reset = false;
      episode_steps = 0;
      episode_return = 0;
    }
    const auto& obs = env.observation();
    for (Index j = 0; j < o; ++j) raw(0, j) = static_cast<float>(obs[j]);
    r.observations.row(t) = raw.row(0);
    const Matrix<float> normalized = policy.model.obs_normalizer.normalize(raw);
    // One forward pass gives the mean, the action and its log-probability.
    const Matrix<float> mean = policy.mean_of_one(normalized, ws);
    action = config.deterministic ? mean : policy.network.sample_around(params, mean, rng);
    r.log_probs[t] = policy.network.log_prob_around(params, mean, action)(0);
    r.actions.row(t) = action.row(0);
    const auto& before = env.amp_features();
    for (Index j = 0; j < f; ++j) r.features(t, j) = static_cast<float>(before[j]);
    for (Index j = 0; j < a; ++j) action_d[j] = action(0, j);
    auto step = env.step(action_d);
    if (!step) return fail("environment step: " + step.error().message);
    for (Index j = 0; j < f; ++j) r.features(t, f + j) = static_cast<float>(step->amp[j]);
    r.rewards[t] = static_cast<float>(step->reward);
    episode_return += step->reward;
    ++episode_steps;
    uint8_t flag = 0;
    if (step->terminal)
      flag = kTerminal;
    else if (step->truncated || episode_steps >= config.max_episode_steps || t + 1 == steps)
      flag = kTruncated;
    r.flags[t] = flag;
    if (flag == kTruncated) {
      const auto& next = env.observation();
      finals.emplace_back(next.begin(), next.end());
    }
    if (flag != 0) {
      ++r.episodes;
      r.falls += flag == kTerminal ? 1 : 0;
      r.goal_return_sum += episode_return;
      need_reset = true;
    }
  }
  r.final_observations.resize(static_cast<Index>(finals.size()), o);
  for (size_t i = 0; i < finals.size(); ++i)
    for (Index j = 0; j < o; ++j)
      r.final_observations(static_cast<Index>(i), j) = static_cast<float>(finals[i][j]);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace dancerl::policy
