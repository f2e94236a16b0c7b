// `dancerl evaluator --db FILE`: the evaluator role (evaluator.hpp).

#include <csignal>
#include <cstdio>
#include <memory>

#include "cli/command.hpp"
#include "cli/security_options.hpp"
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
  cmd->add_option("--db", o->db, "SQLite database file (created if missing)")->required();
  cmd->add_option("--domain", o->domain, "DDS domain")->capture_default_str();
  cmd->add_option("--run", o->run, "Archive only this run id");
  cmd->add_option("--eval-every", o->eval_every, "Versions between evaluations (0: never)")->capture_default_str();
  cmd->add_option("--windows-per-track", o->windows_per_track, "Evaluation windows per test track")->capture_default_str();
  cmd->add_option("--threads", o->threads, "Evaluation threads")->check(CLI::Range(1, cli::kMaxThreads))->capture_default_str();
  cmd->add_option("--corpus", o->corpus_dir, "Corpus whose test clips are the ground truth of Div/FID")->capture_default_str();
  cmd->add_option("--exit-after-version", o->exit_after_version, "Exit once this version is archived (and evaluated)");
  cmd->add_option("--queue", o->queue_capacity,
                  "Records that may wait for the database (a longer lock or "
                  "failure loses what does not fit, and says so)")
      ->check(CLI::Range(1, 1 << 24))
      ->capture_default_str();
  cmd->add_option("--lock-wait", o->lock_wait_s,
                  "At exit: seconds to wait out a lock on the database")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  cmd->add_flag("-v,--verbose", o->verbose, "Log every evaluation");
  cmd->add_option(
         "--fgd-guidance", o->foot_guidance.weight,
         "Foot-ground guidance weight of the evaluation's sampling, as the actors' (0: off)")
      ->capture_default_str();
  cmd->add_flag("--hold-contacts", o->hold_contacts,
                "Hold feet still while their predicted contact lasts");
  cmd->add_option(
      "--imitator", o->imitator,
      "A policy file (dancerl policy train) scores the evaluation instead of the PD tracker");
  add_security_options(cmd, o->security, "evaluator");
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
                   "queue, %lld evaluations failed%s%s\n",
                   o->db.c_str(), static_cast<long long>(result->unwritten),
                   static_cast<long long>(result->lost),
                   static_cast<long long>(result->failed_evaluations),
                   result->last_error.empty() ? "" : "; last error: ", result->last_error.c_str());
      return 3;
    }
    return 0;
  });
}

}  // namespace dancerl::cli
