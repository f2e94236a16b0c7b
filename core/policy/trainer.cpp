#include "core/policy/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <functional>

#include "core/common/binary_io.hpp"
#include "core/common/checksum.hpp"
#include "core/nn/gemm.hpp"
#include "core/physics/amp_features.hpp"
#include "core/physics/tracking_env_config.hpp"

namespace dancerl::policy {

namespace {

using control::Vector;

// Rows `rows` of m, in that order.
Matrix<float> gather(const Matrix<float>& m, std::span<const Index> rows) {
  Matrix<float> out(static_cast<Index>(rows.size()), m.cols());
  for (size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Index>(i)) = m.row(rows[i]);
  return out;
}

// V(s) of every row, in blocks so the hidden activations stay small.
std::vector<float> values_of(const control::ValueFunction<float>& value,
                             std::span<const float> params, const Matrix<float>& obs) {
  constexpr Index kBlock = 4096;
  std::vector<float> out(static_cast<size_t>(obs.rows()));
  typename control::ValueFunction<float>::Workspace ws;
  for (Index begin = 0; begin < obs.rows(); begin += kBlock) {
    const Index n = std::min(kBlock, obs.rows() - begin);
    const Matrix<float> block = obs.middleRows(begin, n);
    const Matrix<float>& v = value.forward(params, block, ws);
    for (Index i = 0; i < n; ++i) out[static_cast<size_t>(begin + i)] = v(i, 0);
  }
  return out;
}

}  // namespace

NetworkConfig tiny_networks() {
  return NetworkConfig{.policy_hidden = {32}, .value_hidden = {32}, .disc_hidden = {16}};
}

void use_tiny_batches(TrainerConfig& config) {
  config.ppo.minibatch_size = 256;
  config.disc_minibatch = 64;
}

Result<control::TrainingState> initial_state(const NetworkConfig& networks, Index observation_size,
                                             Index action_size, Index feature_size,
                                             const std::string& observation_layout,
                                             const Matrix<float>& real, uint64_t seed) {
  control::TrainingState s;
  s.policy_config = control::PolicyConfig{.observations = observation_size,
                                          .actions = action_size,
                                          .hidden = networks.policy_hidden,
                                          .output_init_scale = networks.output_init_scale,
                                          .log_std_init = networks.log_std,
                                          .learn_log_std = networks.learn_log_std};
  if (auto v = s.policy_config.validate(); !v) return std::unexpected(v.error());
  s.value_config =
      control::MlpConfig{.in = observation_size, .out = 1, .hidden = networks.value_hidden};
  if (auto v = s.value_config.validate(); !v) return std::unexpected(v.error());
  const control::GaussianPolicy<float> policy(s.policy_config);
  const control::ValueFunction<float> value(s.value_config);
  s.policy.params = policy.initial_params(seed);
  s.policy.adam = nn::AdamState<float>::zeros(policy.layout().size());
  s.value.params = value.initial_params(seed + 1);
  s.value.adam = nn::AdamState<float>::zeros(value.layout().size());
  s.obs_normalizer = control::RunningNormalizer(observation_size);
  if (!networks.disc_hidden.empty()) {
    if (real.rows() < 2 || real.cols() != 2 * feature_size)
      return fail("the discriminator needs reference transitions of width " +
                  std::to_string(2 * feature_size));
    s.discriminator_config =
        control::MlpConfig{.in = 2 * feature_size, .out = 1, .hidden = networks.disc_hidden};
    if (auto v = s.discriminator_config->validate(); !v) return std::unexpected(v.error());
    const control::Discriminator<float> disc(*s.discriminator_config);
    s.discriminator.params = disc.initial_params(seed + 2);
    s.discriminator.adam = nn::AdamState<float>::zeros(disc.layout().size());
    s.disc_normalizer = control::RunningNormalizer(2 * feature_size);
    s.disc_normalizer.update(real);
  }
  s.observation_layout = observation_layout;
  s.observation_layout_hash = crc32(std::as_bytes(std::span(observation_layout)));
  s.rng = control::Rng{seed + 3, 0};
  return s;
}

Status start_from_model(control::TrainingState& state, const control::PolicyModel& model,
                        const std::string& source) {
  // A policy of another physics rate or residual bound sees the same observation and has the
  // same action: it starts the run (its new dynamics are what the run trains it on).
  if (!physics::layouts_differ_in_dynamics_only(model.observation_layout,
                                                state.observation_layout))
    if (auto s = control::check_observation_layout(model, state.observation_layout,
                                                   state.observation_layout_hash, source);
        !s)
      return s;
  if (!(model.config == state.policy_config))
    return fail_file(source, "its policy network is not this run's (another size or activation)");
  state.policy.params = model.params;
  state.obs_normalizer = model.obs_normalizer;
  state.obs_normalizer.set_frozen(false);
  return {};
}

std::vector<std::byte> run_info_to_bytes(const RunInfo& info) {
  ByteWriter w;
  w.put_string(info.run_id);
  w.put_string(info.learner_id);
  w.put<int64_t>(info.steps);
  w.put<double>(info.wall_s);
  return w.bytes();
}

RunInfo run_info_from_bytes(std::span<const std::byte> bytes) {
  ByteReader r(bytes);
  RunInfo info;
  info.run_id = r.get_string();
  info.learner_id = r.get_string();
  info.steps = r.get<int64_t>();
  info.wall_s = r.get<double>();
  return r.ok() ? info : RunInfo{};
}

Result<Matrix<float>> reference_transitions(const ReferenceSet& references) {
  const motion::Skeleton skeleton = motion::make_skeleton(references.height_m);
  std::vector<motion::RowMatrixXd> per_clip;
  Index rows = 0;
  for (size_t c = 0; c < references.size(); ++c) {
    auto f = physics::amp_features(references.clips[c], skeleton);
    if (!f) return fail(references.ids[c] + ": " + f.error().message);
    rows += f->rows() - 1;
    per_clip.push_back(std::move(*f));
  }
  const Index width = physics::kAmpFeatureSize;
  Matrix<float> out(rows, 2 * width);
  Index r = 0;
  for (const auto& f : per_clip)
    for (Index t = 0; t + 1 < f.rows(); ++t, ++r) {
      out.row(r).head(width) = f.row(t).cast<float>();
      out.row(r).tail(width) = f.row(t + 1).cast<float>();
    }
  return out;
}

namespace {

// Each rollout's mean r_S (0 without AMP: `style` empty) and mean r over its steps, in the
// batch's order.
void add_rollout_means(std::span<const Rollout> rollouts, const std::vector<double>& style,
                       const std::vector<float>& reward, IterationStats& stats) {
  Index row = 0;
  for (const Rollout& r : rollouts) {
    double style_sum = 0, reward_sum = 0;
    for (Index i = row; i < row + r.steps(); ++i) {
      if (!style.empty()) style_sum += style[static_cast<size_t>(i)];
      reward_sum += reward[static_cast<size_t>(i)];
    }
    const double t = static_cast<double>(std::max<Index>(1, r.steps()));
    stats.rollout_style_reward.push_back(style_sum / t);
    stats.rollout_reward.push_back(reward_sum / t);
    row += r.steps();
  }
}

}  // namespace

Result<IterationStats> train_iteration(const TrainerConfig& config, control::TrainingState& state,
                                       std::span<const Rollout> rollouts,
                                       const Matrix<float>& real) {
  const auto t0 = std::chrono::steady_clock::now();
  const nn::ScopedBlasThreads blas(config.update_threads);
  const Index o = state.policy_config.observations, a = state.policy_config.actions;
  const bool amp = state.discriminator_config.has_value();
  const Index f = amp ? state.discriminator_config->in / 2 : physics::kAmpFeatureSize;
  if (rollouts.empty()) return fail("no rollout to train on");
  IterationStats stats;
  stats.iteration = state.iteration;
  Index n = 0, finals = 0;
  for (const Rollout& r : rollouts) {
    if (auto v = r.validate(o, a, f); !v) return std::unexpected(v.error());
    n += r.steps();
    finals += r.final_observations.rows();
  }
  if (amp && (real.rows() == 0 || real.cols() != 2 * f))
    return fail("reference transitions do not fit the discriminator");

  // The batch, rollouts in order.
  Matrix<float> raw_obs(n, o), raw_final(finals, o), fake(n, 2 * f);
  control::PpoBatch<float> batch;
  batch.actions.resize(n, a);
  batch.old_log_prob.resize(n);
  std::vector<float> goal(static_cast<size_t>(n));
  std::vector<uint8_t> terminal(static_cast<size_t>(n)), truncated(static_cast<size_t>(n));
  {
    Index row = 0, frow = 0;
    for (const Rollout& r : rollouts) {
      const Index t = r.steps();
      raw_obs.middleRows(row, t) = r.observations;
      batch.actions.middleRows(row, t) = r.actions;
      fake.middleRows(row, t) = r.features;
      raw_final.middleRows(frow, r.final_observations.rows()) = r.final_observations;
      for (Index i = 0; i < t; ++i) {
        batch.old_log_prob(row + i) = r.log_probs[i];
        goal[row + i] = r.rewards[i];
        terminal[row + i] = (r.flags[i] & kTerminal) ? 1 : 0;
        truncated[row + i] = (r.flags[i] & kTruncated) ? 1 : 0;
      }
      row += t;
      frow += r.final_observations.rows();
      stats.episodes += r.episodes;
      stats.falls += r.falls;
      stats.mean_goal_return += r.goal_return_sum;
      stats.collect_seconds += r.seconds;
    }
  }
  stats.rollouts = static_cast<int>(rollouts.size());
  stats.steps = n;
  stats.mean_episode_length = stats.episodes > 0 ? static_cast<double>(n) / stats.episodes : 0;
  stats.mean_goal_return = stats.episodes > 0 ? stats.mean_goal_return / stats.episodes : 0;

  batch.obs = state.obs_normalizer.normalize(raw_obs);
  const Matrix<float> final_obs = state.obs_normalizer.normalize(raw_final);
  const control::ValueFunction<float> value(state.value_config);
  const std::vector<float> values = values_of(value, state.value.params, batch.obs);
  const std::vector<float> final_values = values_of(value, state.value.params, final_obs);

  // r = w_G r_G + w_S r_S.
  std::vector<float> reward(goal);
  std::optional<control::Discriminator<float>> disc;
  Matrix<float> fake_normalized;
  std::vector<double> style;
  if (amp) {
    disc.emplace(*state.discriminator_config);
    fake_normalized = state.disc_normalizer.normalize(fake);
    style = control::style_rewards(*disc, std::span<const float>(state.discriminator.params),
                                   fake_normalized);
    for (Index i = 0; i < n; ++i) {
      reward[i] = static_cast<float>(
          control::combined_reward(goal[i], style[i], config.goal_weight, config.style_weight));
      stats.mean_style_reward += style[i];
    }
    stats.mean_style_reward /= static_cast<double>(n);
  }
  for (Index i = 0; i < n; ++i) {
    stats.mean_goal_reward += goal[i];
    stats.mean_reward += reward[i];
  }
  add_rollout_means(rollouts, style, reward, stats);
  stats.mean_goal_reward /= static_cast<double>(n);
  stats.mean_reward /= static_cast<double>(n);

  // GAE per rollout; a truncated step bootstraps from the value of its final observation.
  batch.old_values.resize(n);
  batch.advantages.resize(n);
  batch.returns.resize(n);
  {
    Index row = 0, frow = 0;
    std::vector<float> bootstrap;
    for (const Rollout& r : rollouts) {
      const Index t = r.steps();
      bootstrap.assign(static_cast<size_t>(t), 0.f);
      for (Index i = 0; i < t; ++i)
        if (truncated[row + i]) bootstrap[i] = final_values[frow++];
      const auto g =
          control::gae<float>(config.gae, std::span<const float>(reward).subspan(row, t),
                              std::span<const float>(values).subspan(row, t),
                              std::span<const uint8_t>(terminal).subspan(row, t),
                              std::span<const uint8_t>(truncated).subspan(row, t), bootstrap);
      for (Index i = 0; i < t; ++i) {
        batch.old_values(row + i) = values[row + i];
        batch.advantages(row + i) = static_cast<float>(g.advantages[i]);
        batch.returns(row + i) = static_cast<float>(g.returns[i]);
      }
      row += t;
    }
  }
  if (auto v = batch.validate(state.policy_config); !v) return std::unexpected(v.error());

  const control::GaussianPolicy<float> policy(state.policy_config);
  stats.ppo = control::ppo_update(config.ppo, policy, value, std::span<float>(state.policy.params),
                                  std::span<float>(state.value.params), state.policy.adam,
                                  state.value.adam, batch, state.rng.next_bits());

  if (amp) {
    std::vector<Index> real_rows(static_cast<size_t>(config.disc_minibatch)),
        fake_rows(static_cast<size_t>(config.disc_minibatch));
    control::DiscStats sum;
    for (int k = 0; k < config.disc_steps; ++k) {
      for (auto& r : real_rows)
        r = static_cast<Index>(state.rng.next_below(static_cast<uint64_t>(real.rows())));
      for (auto& r : fake_rows)
        r = static_cast<Index>(state.rng.next_below(static_cast<uint64_t>(n)));
      const Matrix<float> real_batch = state.disc_normalizer.normalize(gather(real, real_rows));
      const Matrix<float> fake_batch = gather(fake_normalized, fake_rows);
      const control::DiscStats d = control::discriminator_update(
          config.discriminator, *disc, std::span<float>(state.discriminator.params),
          state.discriminator.adam, real_batch, fake_batch);
      sum.loss += d.loss / config.disc_steps;
      sum.least_squares += d.least_squares / config.disc_steps;
      sum.gradient_penalty += d.gradient_penalty / config.disc_steps;
      sum.real_mean += d.real_mean / config.disc_steps;
      sum.fake_mean += d.fake_mean / config.disc_steps;
      sum.accuracy += d.accuracy / config.disc_steps;
      sum.grad_norm += d.grad_norm / config.disc_steps;
    }
    stats.disc = sum;
    state.disc_normalizer.update(fake);
  }
  state.obs_normalizer.update(raw_obs);
  ++state.iteration;
  stats.train_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

}  // namespace dancerl::policy
