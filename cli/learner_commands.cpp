// `dancerl learner --base FILE --run NAME [...]`: the learner role (learner.hpp).

#include <csignal>
#include <cstdio>
#include <memory>

#include "cli/command.hpp"
#include "cli/role_options.hpp"
#include "learner/iteration.hpp"
#include "learner/learner.hpp"
#include "learner/style_prior.hpp"

namespace dancerl::cli {
namespace {

std::atomic<bool> g_learner_stop{false};
extern "C" void on_learner_signal(int) { g_learner_stop.store(true); }

int run(const learner::LearnerOptions& o) {
  std::signal(SIGINT, on_learner_signal);
  std::signal(SIGTERM, on_learner_signal);
  // Bad options and a dance prior file that does not fit: one line, before anything runs.
  if (auto ok = learner::check_learner_options(o); !ok) return report(ok.error());
  if (!o.resume && o.base.empty()) return report(Error{"learner: --base is required for a new run"});
  if (!o.style_prior.empty())
    if (auto ok = learner::check_style_prior_file(o.style_prior); !ok) return report(ok.error());
  std::fprintf(stderr, "dancerl learner: run %s, %d samples per iteration (%d per track)\n",
               o.run.c_str(), o.samples_per_iter, o.samples_per_track);
  const auto result = learner::run_learner(o, g_learner_stop, [](const learner::IterationSummary& s) {
    std::fprintf(stderr,
                 "dancerl learner: v%u -> v%u: %d samples, r_imit %.4f, r_anti %.4f, objective %.4g, "
                 "|g| %.3g%s, wait %.1f s, gradient %.1f s, publish %.2f s, %lld dropped\n",
                 s.version, s.version + 1, s.samples, s.mean_r_imit, s.mean_r_anti, s.objective,
                 s.grad_norm, s.skipped ? " (SKIPPED)" : "", s.wait_s, s.gradient_s, s.publish_s,
                 static_cast<long long>(s.dropped));
  });
  if (!result) return report(result.error());
  std::printf("run %s: %d iterations, last version %u%s\n", o.run.c_str(), result->iterations,
              result->version, result->interrupted ? " (stopped; --resume continues)" : "");
  return 0;
}

}  // namespace

void add_learner_commands(CLI::App& app) {
  auto o = std::make_shared<learner::LearnerOptions>();
  CLI::App* cmd = app.add_subcommand(
      "learner", "The learner role: publishes catalog and weights, collects trajectories, "
                 "takes the policy-gradient step");
  learner_options().declare(cmd, *o);
  on_run(cmd, [o] { return run(*o); });
}

}  // namespace dancerl::cli
