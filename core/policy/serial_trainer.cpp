#include "core/policy/serial_trainer.hpp"

#include <chrono>
#include <thread>

#include "core/common/number.hpp"
#include "core/nn/random.hpp"
#include "core/physics/tracking_env_config.hpp"

namespace dancerl::policy {

namespace {

Result<physics::TrackingEnv> probe_env(const physics::TrackingEnvConfig& env_config,
                                       double height_m) {
  auto humanoid = physics::make_env_humanoid(motion::make_skeleton(height_m), env_config);
  if (!humanoid) return std::unexpected(humanoid.error());
  return physics::TrackingEnv::create(*humanoid, env_config);
}

}  // namespace

Result<control::TrainingState> new_training_state(const NetworkConfig& networks,
                                                  const physics::TrackingEnvConfig& env_config,
                                                  const ReferenceSet& references,
                                                  const Matrix<float>& real, uint64_t seed) {
  auto env = probe_env(env_config, references.height_m);
  if (!env) return std::unexpected(env.error());
  return initial_state(networks, env->observation_size(), env->action_size(),
                       env->amp_feature_size(), env->observation_layout(), real, seed);
}

Status check_state_environment(const control::TrainingState& state,
                               const physics::TrackingEnvConfig& env_config, double height_m,
                               const std::string& source) {
  auto env = probe_env(env_config, height_m);
  if (!env) return std::unexpected(env.error());
  if (state.observation_layout != env->observation_layout())
    return fail_file(source, "its observation layout '" + state.observation_layout +
                                 "' is not this environment's '" + env->observation_layout() + "'");
  return {};
}

physics::TrackingEnvConfig with_requested_dynamics(physics::TrackingEnvConfig base,
                                                   double requested_hz, double requested_force_bw) {
  if (requested_hz > 0) base.physics_hz = requested_hz;
  if (requested_force_bw > 0) base.residual_force_max_bw = requested_force_bw;
  return physics::as_recorded(base);
}

Status take_state_dynamics(const control::TrainingState& state, double requested_hz,
                           double requested_force_bw, physics::TrackingEnvConfig& env_config,
                           const std::string& source) {
  auto saved = physics::env_config_from_layout(state.observation_layout);
  if (!saved) return {};  // not a tracking layout: check_state_environment names it
  const physics::TrackingEnvConfig asked =
      with_requested_dynamics(*saved, requested_hz, requested_force_bw);
  if (asked.physics_hz != saved->physics_hz)
    return fail_file(source, "the run trains at " + shortest_number(saved->physics_hz) +
                                 " Hz physics, not " + shortest_number(requested_hz) +
                                 " (another rate is a new run: dancerl policy train --init "
                                 "from its policy.model)");
  if (asked.residual_force_max_bw != saved->residual_force_max_bw)
    return fail_file(source, "the run's residual force bound is " +
                                 shortest_number(saved->residual_force_max_bw) +
                                 " x body weight, not " + shortest_number(requested_force_bw) +
                                 " (another bound is a new run: dancerl policy train --init "
                                 "from its policy.model)");
  env_config.physics_hz = saved->physics_hz;
  env_config.residual_force_max_bw = saved->residual_force_max_bw;
  env_config.residual_torque_max_bw_h = saved->residual_torque_max_bw_h;
  return {};
}

uint64_t rollout_seed(uint64_t run_seed, int64_t iteration, uint32_t task) {
  constexpr uint64_t kStream = 0x726f6c6c6f7574ULL;  // "rollout"
  return nn::random_bits(run_seed, kStream + static_cast<uint64_t>(iteration), task);
}

Result<std::vector<Rollout>> collect_rollouts(
    const control::TrainingState& state, const std::shared_ptr<const physics::Humanoid>& humanoid,
    const physics::TrackingEnvConfig& env_config, const PreparedReferences& references,
    const RolloutConfig& config, int rollouts, int threads) {
  const ActingPolicy policy(state.policy_model());
  std::vector<Result<Rollout>> results(static_cast<size_t>(rollouts), fail("not collected"));
  auto work = [&](int worker, int workers) {
    auto env = physics::TrackingEnv::create(humanoid, env_config);
    for (int k = worker; k < rollouts; k += workers) {
      if (!env) {
        results[k] = std::unexpected(env.error());
        continue;
      }
      results[k] =
          collect_rollout(*env, policy, references, config,
                          rollout_seed(state.rng.seed, state.iteration, static_cast<uint32_t>(k)));
      if (results[k]) {
        results[k]->version = static_cast<uint32_t>(state.iteration);
        results[k]->task_id = static_cast<uint32_t>(k);
      }
    }
  };
  const int workers = std::max(1, std::min(threads, rollouts));
  std::vector<std::thread> pool;
  for (int w = 1; w < workers; ++w) pool.emplace_back(work, w, workers);
  work(0, workers);
  for (auto& t : pool) t.join();
  std::vector<Rollout> out;
  out.reserve(results.size());
  for (auto& r : results) {
    if (!r) return std::unexpected(r.error());
    out.push_back(std::move(*r));
  }
  return out;
}

Status train_serial(const SerialTrainerOptions& options, control::TrainingState& state,
                    const physics::TrackingEnvConfig& env_config, const ReferenceSet& references,
                    const Matrix<float>& real, const std::atomic<bool>& stop,
                    const IterationObserver& observe) {
  auto humanoid =
      physics::make_env_humanoid(motion::make_skeleton(references.height_m), env_config);
  if (!humanoid) return std::unexpected(humanoid.error());
  auto prepared = prepare_references(**humanoid, references);
  if (!prepared) return std::unexpected(prepared.error());
  while (state.iteration < options.iterations && !stop.load()) {
    const auto t0 = std::chrono::steady_clock::now();
    auto rollouts = collect_rollouts(state, *humanoid, env_config, *prepared, options.rollout,
                                     options.rollouts_per_iteration, options.threads);
    if (!rollouts) return std::unexpected(rollouts.error());
    auto stats = train_iteration(options.trainer, state, *rollouts, real);
    if (!stats) return std::unexpected(stats.error());
    stats->wall_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (observe)
      if (auto s = observe(*stats, state); !s) return s;
  }
  return {};
}

}  // namespace dancerl::policy
