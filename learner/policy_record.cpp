#include "learner/policy_record.hpp"

#include <algorithm>

namespace dancerl::learner {

namespace {

msg::NamedValue named(const std::string& name, double value) {
  msg::NamedValue v;
  v.name(name);
  v.value(value);
  return v;
}

}  // namespace

std::vector<msg::NamedValue> policy_iteration_metrics(const policy::IterationStats& s) {
  std::vector<msg::NamedValue> out = {
      named("episodes", static_cast<double>(s.episodes)),
      named("falls", static_cast<double>(s.falls)),
      named("mean_episode_length", s.mean_episode_length),
      named("mean_episode_return", s.mean_goal_return),
      named("mean_r_goal", s.mean_goal_reward),
      named("mean_r_style", s.mean_style_reward),
      named("mean_reward", s.mean_reward),
      named("policy_loss", s.ppo.policy_loss),
      named("value_loss", s.ppo.value_loss),
      named("entropy", s.ppo.entropy),
      named("approx_kl", s.ppo.approx_kl),
      named("clip_fraction", s.ppo.clip_fraction),
      named("grad_norm", s.ppo.grad_norm),
      named("train_s", s.train_seconds),
      named("wall_s", s.wall_seconds),
      named("samples_per_s", s.wall_seconds > 0 ? s.steps / s.wall_seconds : 0.0)};
  if (s.disc) {
    out.push_back(named("disc_loss", s.disc->loss));
    out.push_back(named("disc_gradient_penalty", s.disc->gradient_penalty));
    out.push_back(named("disc_accuracy", s.disc->accuracy));
    out.push_back(named("disc_real", s.disc->real_mean));
    out.push_back(named("disc_fake", s.disc->fake_mean));
  }
  return out;
}

msg::AcceptedSample accepted_rollout(const policy::Rollout& r, const RolloutOrigin& origin,
                                     const policy::IterationStats& stats, size_t k) {
  const double steps = static_cast<double>(r.steps());
  double goal = 0;
  for (const float g : r.rewards) goal += g;
  goal /= std::max(1.0, steps);
  const double style = k < stats.rollout_style_reward.size() ? stats.rollout_style_reward[k] : 0.0;
  const double reward = k < stats.rollout_reward.size() ? stats.rollout_reward[k] : goal;
  msg::AcceptedSample a;
  a.task_id(r.task_id);
  a.actor_id(origin.actor_id);
  a.track_id("");
  a.start_frame(0);
  a.seed(r.seed);
  a.r_imit(goal);
  a.r_anti(style);
  a.r_policy(reward);
  a.failed(r.falls > 0);
  a.metrics({named("steps", steps), named("episodes", r.episodes), named("falls", r.falls),
             named("mean_r_goal", goal), named("mean_r_style", style), named("mean_reward", reward),
             named("mean_episode_return", r.episodes > 0 ? r.goal_return_sum / r.episodes : 0.0)});
  a.sample_seconds(r.seconds);
  a.score_seconds(0);
  a.received_unix_s(origin.received_unix_s);
  return a;
}

msg::Iteration policy_iteration_record(const PolicyRecordInput& in, double time_unix_s) {
  msg::Iteration it;
  it.run_id(in.run_id);
  it.learner_id(in.learner_key);
  it.version(in.version);
  it.samples(static_cast<uint32_t>(in.rollouts.size()));
  it.skipped(false);
  it.metrics(policy_iteration_metrics(*in.stats));
  for (const auto& [kind, n] : in.dropped) {
    msg::Count c;
    c.name(kind);
    c.value(static_cast<uint64_t>(n));
    it.dropped().push_back(c);
  }
  for (const auto& [name, value] : in.params) it.params().push_back(named(name, value));
  for (size_t k = 0; k < in.rollouts.size() && k < in.origins.size(); ++k)
    it.accepted().push_back(accepted_rollout(in.rollouts[k], in.origins[k], *in.stats, k));
  it.time_unix_s(time_unix_s);
  return it;
}

}  // namespace dancerl::learner
