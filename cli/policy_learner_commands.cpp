// `dancerl policy-learner --run NAME [...]`: the imitation policy's learner role
// (policy_learner.hpp).

#include <csignal>
#include <cstdio>
#include <memory>

#include "cli/command.hpp"
#include "cli/security_options.hpp"
#include "learner/policy_learner.hpp"

namespace dancerl::cli {
namespace {

std::atomic<bool> g_policy_learner_stop{false};
extern "C" void on_policy_learner_signal(int) { g_policy_learner_stop.store(true); }

}  // namespace

void add_policy_learner_commands(CLI::App& app) {
  auto o = std::make_shared<learner::PolicyLearnerOptions>();
  CLI::App* cmd = app.add_subcommand(
      "policy-learner",
      "The imitation policy's learner role: publishes the reference clips and the policy, "
      "trains PPO with AMP on the actors' rollouts (dancerl actor --job policy)");
  cmd->add_option("--run", o->run, "Run id")->required();
  cmd->add_option("--corpus", o->corpus_dir, "Corpus folder (its clean training clips)")->capture_default_str();
  cmd->add_option("--state", o->state, "Training state file (default runs/RUN/policy.state)");
  cmd->add_flag("--resume", o->resume, "Continue the run from its state file");
  cmd->add_option("--iterations", o->iterations, "Train until this many iterations in all (0: until stopped)")
      ->check(cli::range(0, 100000000))
      ->capture_default_str();
  cmd->add_option("--rollouts", o->rollouts_per_iteration, "Rollouts per iteration")
      ->check(cli::range(1, 4096))
      ->capture_default_str();
  cmd->add_option("--steps", o->steps, "Environment steps per rollout")->check(cli::range(1, 1000000))->capture_default_str();
  cmd->add_option("--episode-steps", o->episode_steps, "An episode is cut after this many steps")
      ->check(cli::range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--checkpoint-every", o->checkpoint_every, "Iterations between state saves")
      ->check(cli::range(0, 1000000))
      ->capture_default_str();
  cmd->add_option("--style-weight", o->style_weight, "AMP's w_S (w_G = 1 - w_S)")->check(cli::range(0.0, 1.0))->capture_default_str();
  cmd->add_option("--lr", o->learning_rate, "The policy's Adam learning rate")->check(cli::range(1e-8, 1e-1))->capture_default_str();
  cmd->add_flag("--no-amp", [o](int64_t) { o->amp = false; }, "PPO on the imitation reward alone (no discriminator)");
  cmd->add_flag("--no-root-pd", [o](int64_t) { o->root_pd = false; },
                "The pelvis wrench is the policy's alone (default: residual on the tracker's root PD)");
  cmd->add_option("--physics-hz", o->physics_hz,
                  "Physics rate of a new run (default 120; --resume keeps the run's)")
      ->check(cli::range(50.0, 2000.0));
  cmd->add_option("--residual-force-max", o->residual_force_max_bw,
                  "Bound of the residual force on the pelvis of a new run, a fraction of body "
                  "weight (default 0.2; --resume keeps the run's)")
      ->check(cli::range(0.01, 1.0));
  cmd->add_flag("--tiny", o->tiny, "Tiny networks (for tests)");
  cmd->add_option("--domain", o->domain, "DDS domain")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of a new run")->capture_default_str();
  cmd->add_option("--wait-for-evaluator", o->wait_for_evaluator_s,
                  "Hold the first and the last version until an evaluator of the run has taken "
                  "them, at most this many seconds (0: never wait)")
      ->check(cli::range(0.0, 3600.0))
      ->capture_default_str();
  add_security_options(cmd, o->security, "learner");
  on_run(cmd, [o] {
    std::signal(SIGINT, on_policy_learner_signal);
    std::signal(SIGTERM, on_policy_learner_signal);
    auto result = learner::run_policy_learner(*o, g_policy_learner_stop, [](const learner::PolicyIterationSummary& s) {
      std::printf("iteration %lld: %lld steps, r_G %.4f, r_S %.4f, episode length %.1f, falls %d, kl %.4f, "
                  "%lld dropped, %.1f s\n",
                  static_cast<long long>(s.stats.iteration), static_cast<long long>(s.stats.steps),
                  s.stats.mean_goal_reward, s.stats.mean_style_reward, s.stats.mean_episode_length,
                  s.stats.falls, s.stats.ppo.approx_kl, static_cast<long long>(s.dropped), s.stats.wall_seconds);
      std::fflush(stdout);
    });
    if (!result) return report(result.error());
    std::printf("dancerl policy-learner: iteration %lld, %d made, %lld rollouts accepted, %lld dropped%s\n",
                static_cast<long long>(result->iteration), result->iterations,
                static_cast<long long>(result->accepted), static_cast<long long>(result->dropped),
                result->interrupted ? " (stopped)" : "");
    return 0;
  });
}

}  // namespace dancerl::cli
