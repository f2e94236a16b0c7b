// `dancerl evaluator --db FILE`: the evaluator role (evaluator.hpp).

#include <csignal>
#include <cstdio>
#include <memory>

#include "cli/command.hpp"
#include "cli/role_options.hpp"
#include "evaluator/evaluator.hpp"

namespace dancerl::cli {
namespace {

std::atomic<bool> g_evaluator_stop{false};
extern "C" void on_evaluator_signal(int) { g_evaluator_stop.store(true); }

}  // namespace

void add_evaluator_commands(CLI::App& app) {
  auto o = std::make_shared<evaluator::EvaluatorOptions>();
  CLI::App* cmd = app.add_subcommand(
      "evaluator", "The evaluator role: archives samples, iterations and processes in SQLite "
                   "and evaluates held-out music every few versions");
  evaluator_options().declare(cmd, *o);
  on_run(cmd, [o] {
    std::signal(SIGINT, on_evaluator_signal);
    std::signal(SIGTERM, on_evaluator_signal);
    const auto result = evaluator::run_evaluator(*o, g_evaluator_stop);
    if (!result) return report(result.error());
    std::fprintf(stderr, "dancerl evaluator: %lld samples (%lld refused), %lld iterations, %lld evaluations archived\n",
                 static_cast<long long>(result->samples), static_cast<long long>(result->refused),
                 static_cast<long long>(result->iterations), static_cast<long long>(result->evaluations));
    if (result->conflicts > 0)
      std::fprintf(
          stderr,
          "dancerl evaluator: refused %lld messages of a second learner under the run's id\n",
          static_cast<long long>(result->conflicts));
    if (!result->complete) {
      std::fprintf(stderr,
                   "dancerl: error: %s: the archive is incomplete: %lld records not written, %lld "
                   "lost to a full "
                   "queue, %lld evaluations failed, %lld not made%s%s\n",
                   o->db.c_str(), static_cast<long long>(result->unwritten),
                   static_cast<long long>(result->lost),
                   static_cast<long long>(result->failed_evaluations),
                   static_cast<long long>(result->unmade_evaluations),
                   result->last_error.empty() ? "" : "; last error: ", result->last_error.c_str());
      return 3;
    }
    return 0;
  });
}

}  // namespace dancerl::cli
