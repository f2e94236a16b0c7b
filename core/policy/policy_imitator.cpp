#include "core/policy/policy_imitator.hpp"

#include <mutex>
#include <string>
#include <vector>

#include "core/common/checksum.hpp"
#include "core/control/rng.hpp"
#include "core/physics/humanoid.hpp"
#include "core/physics/tracking_env.hpp"
#include "core/policy/rollout.hpp"

namespace dancerl::policy {

struct PolicyImitator::State {
  explicit State(control::PolicyModel model) : policy(std::move(model)) {}
  ActingPolicy policy;
  std::mutex pool_mutex;
  std::vector<std::unique_ptr<physics::TrackingEnv>> pool;  // one environment per caller
};

PolicyImitator::PolicyImitator(std::shared_ptr<const physics::Humanoid> humanoid,
                               control::PolicyModel model, const physics::TrackingEnvConfig& config,
                               const PolicyActing& acting)
    : humanoid_(std::move(humanoid)),
      config_(config),
      sample_(acting.sample),
      seed_(acting.seed),
      state_(std::make_unique<State>(std::move(model))) {}

PolicyImitator::~PolicyImitator() = default;

const control::PolicyModel& PolicyImitator::model() const {
  return state_->policy.model;
}

Result<std::unique_ptr<PolicyImitator>> PolicyImitator::create(
    control::PolicyModel model, const motion::Skeleton& skeleton,
    const physics::TrackingEnvConfig& config, const std::string& source,
    const PolicyActing& acting) {
  auto humanoid = physics::make_env_humanoid(skeleton, config);
  if (!humanoid) return std::unexpected(humanoid.error());
  auto env = physics::TrackingEnv::create(*humanoid, config);
  if (!env) return std::unexpected(env.error());
  const std::string layout = env->observation_layout();
  const uint64_t hash = crc32(std::as_bytes(std::span(layout)));
  if (auto s = control::check_observation_layout(model, layout, hash, source); !s)
    return std::unexpected(s.error());
  if (!acting.adjust)
    return std::unique_ptr<PolicyImitator>(
        new PolicyImitator(*humanoid, std::move(model), config, acting));
  physics::TrackingEnvConfig changed = config;
  acting.adjust(changed);
  auto other = physics::make_env_humanoid(skeleton, changed);
  if (!other) return std::unexpected(other.error());
  if (auto check = physics::TrackingEnv::create(*other, changed); !check)
    return std::unexpected(check.error());
  return std::unique_ptr<PolicyImitator>(
      new PolicyImitator(*other, std::move(model), changed, acting));
}

Result<std::unique_ptr<PolicyImitator>> PolicyImitator::load(const std::string& path,
                                                             const motion::Skeleton& skeleton,
                                                             const physics::TrackingEnvConfig& base,
                                                             const PolicyActing& acting) {
  auto model = control::load_policy_model(path);
  if (!model) return std::unexpected(model.error());
  auto config = physics::env_config_from_layout(model->observation_layout, base);
  if (!config) return fail_file(path, config.error().message);
  return create(std::move(*model), skeleton, *config, path, acting);
}

Result<physics::Imitation> PolicyImitator::imitate(const motion::Motion& reference) const {
  if (auto s = physics::check_motion(reference, "reference"); !s) return std::unexpected(s.error());
  if (reference.frames() < 2) return fail("reference: the policy needs at least 2 frames");
  std::unique_ptr<physics::TrackingEnv> env;
  {
    std::lock_guard lock(state_->pool_mutex);
    if (!state_->pool.empty()) {
      env = std::move(state_->pool.back());
      state_->pool.pop_back();
    }
  }
  if (!env) {
    auto made = physics::TrackingEnv::create(humanoid_, config_);
    if (!made) return std::unexpected(made.error());
    env = std::make_unique<physics::TrackingEnv>(std::move(*made));
  }
  auto result = [&]() -> Result<physics::Imitation> {
    if (auto s = env->reset(reference, 0); !s) return std::unexpected(s.error());
    const Index o = env->observation_size(), a = env->action_size();
    const ActingPolicy& policy = state_->policy;
    const std::span<const float> params(policy.model.params);
    typename control::GaussianPolicy<float>::Workspace ws;
    control::Rng rng{seed_, 0};
    Matrix<float> raw(1, o), chosen(1, a);  // chosen: the mean action, or a draw around it
    std::vector<double> action(static_cast<size_t>(a));
    for (;;) {
      const auto& obs = env->observation();
      for (Index j = 0; j < o; ++j) raw(0, j) = static_cast<float>(obs[j]);
      const Matrix<float> normalized = policy.model.obs_normalizer.normalize(raw);
      chosen = policy.mean_of_one(normalized, ws);
      if (sample_) chosen = policy.network.sample_around(params, chosen, rng);
      for (Index j = 0; j < a; ++j) action[j] = chosen(0, j);
      auto step = env->step(action);
      if (!step) return std::unexpected(step.error());
      if (step->truncated) break;
    }
    return env->imitation();
  }();
  std::lock_guard lock(state_->pool_mutex);
  state_->pool.push_back(std::move(env));
  return result;
}

}  // namespace dancerl::policy
