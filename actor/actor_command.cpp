// `dancerl actor [--domain D] [--threads N]`: the actor role (actor.hpp).

#include <csignal>
#include <cstdio>
#include <memory>

#include "actor/actor.hpp"
#include "actor/policy_actor.hpp"
#include "cli/command.hpp"
#include "cli/security_options.hpp"

namespace dancerl::cli {
namespace {

std::atomic<bool> g_actor_stop{false};
extern "C" void on_actor_signal(int) { g_actor_stop.store(true); }

}  // namespace

void add_actor_commands(CLI::App& app) {
  auto o = std::make_shared<actor::ActorOptions>();
  CLI::App* cmd = app.add_subcommand(
      "actor", "The actor role: samples dances from the newest weights, scores them in MuJoCo, "
               "publishes trajectories (needs nothing but this binary)");
  cmd->add_option("--domain", o->domain, "DDS domain")->capture_default_str();
  cmd->add_option("--threads", o->threads, "Sampler threads")->check(CLI::Range(1, cli::kMaxThreads))->capture_default_str();
  cmd->add_option("--run", o->run, "Work only for this run id");
  cmd->add_option("--max-samples", o->max_samples, "Exit after publishing this many (0: never)")->capture_default_str();
  cmd->add_option("--exit-idle", o->exit_idle_s, "Exit after this many seconds without new weights (0: never)")->capture_default_str();
  cmd->add_flag("-v,--verbose", o->verbose, "One line per sample");
  cmd->add_option("--job", o->job, "finetune: sample and score dances; policy: rollouts for the imitation policy")
      ->check(CLI::IsMember({"finetune", "policy"}))
      ->capture_default_str();
  cmd->add_option(
      "--imitator", o->imitator,
      "A policy file (dancerl policy train) scores the samples instead of the PD tracker");
  cmd->add_option("--fgd-guidance", o->foot_guidance.weight,
                  "Foot-ground guidance weight of every sample's chain (0: off)")
      ->capture_default_str();
  cmd->add_flag("--hold-contacts", o->hold_contacts,
                "Hold feet still while their predicted contact lasts");
  add_security_options(cmd, o->security, "actor");
  on_run(cmd, [o] {
    std::signal(SIGINT, on_actor_signal);
    std::signal(SIGTERM, on_actor_signal);
    const auto result =
        o->job == "policy" ? actor::run_policy_actor(*o, g_actor_stop) : actor::run_actor(*o, g_actor_stop);
    if (!result) return report(result.error());
    std::fprintf(stderr,
                 "dancerl actor: %lld published, %lld stale, %lld failed writes; sampling %.1f s, "
                 "scoring %.1f s, publishing %.2f s, idle %.1f s\n",
                 static_cast<long long>(result->published), static_cast<long long>(result->stale),
                 static_cast<long long>(result->failed_writes), result->sample_s, result->score_s,
                 result->publish_s, result->idle_s);
    return 0;
  });
}

}  // namespace dancerl::cli
