// `dancerl actor [--domain D] [--threads N]`: the actor role (actor.hpp).

#include <csignal>
#include <cstdio>
#include <memory>

#include "actor/actor.hpp"
#include "actor/policy_actor.hpp"
#include "cli/command.hpp"
#include "cli/role_options.hpp"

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
  actor_options().declare(cmd, *o);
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
