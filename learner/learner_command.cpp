// `dancerl learner --base FILE --run NAME [...]`: the learner role (learner.hpp).

#include <csignal>
#include <cstdio>
#include <memory>

#include "cli/command.hpp"
#include "cli/security_options.hpp"
#include "learner/learner.hpp"

namespace dancerl::cli {
namespace {

std::atomic<bool> g_learner_stop{false};
extern "C" void on_learner_signal(int) { g_learner_stop.store(true); }

int run(const learner::LearnerOptions& o) {
  std::signal(SIGINT, on_learner_signal);
  std::signal(SIGTERM, on_learner_signal);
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
  cmd->add_option("--base", o->base, "Base model checkpoint (dancerl pretrain)");
  cmd->add_option("--run", o->run, "Run id")->required();
  cmd->add_option("--corpus", o->corpus_dir, "Corpus folder (the music catalog)")->capture_default_str();
  cmd->add_option("--state", o->state, "Learner state file (default runs/RUN/learner.state)");
  cmd->add_flag("--resume", o->resume, "Continue the run from its state file");
  cmd->add_option("--samples-per-iter", o->samples_per_iter, "Trajectories per update (B)")->capture_default_str();
  cmd->add_option("--samples-per-track", o->samples_per_track, "Samples of each track in an iteration")->capture_default_str();
  cmd->add_option("--lr", o->learning_rate, "Adam learning rate")->capture_default_str();
  cmd->add_option("--alpha", o->alpha, "Weight of the imitation advantage")->capture_default_str();
  cmd->add_option("--beta", o->beta, "Weight of the anti-freezing advantage")->capture_default_str();
  cmd->add_option("--contact-weight", o->contact_weight,
                  "Weight of a third advantage beyond the paper, from minus the simulation's self-contact force "
                  "(0: the paper's method)")
      ->capture_default_str();
  cmd->add_option("--magnitude-weight", o->magnitude_weight,
                  "Weight of a further anti-freezing advantage beyond the paper, from the magnitude of motion "
                  "(beside --anti-freezing's; 0: the paper's method)")
      ->capture_default_str();
  cmd->add_option("--fgd-weight", o->fgd_weight,
                  "Weight gamma of the FGD advantage (minus the foot-ground deviation, per-track "
                  "normalized; "
                  "0: the paper's eq. 4)")
      ->capture_default_str();
  cmd->add_option("--anti-freezing", o->anti_freezing,
                  "What the anti-freezing advantage is made of: r_anti (eq. 6), or for experiments "
                  "r_anti_velocity (eq. 6 without acceleration) or magnitude (mean absolute change)")
      ->check(CLI::IsMember(learner::anti_freezing_sources()))
      ->capture_default_str();
  cmd->add_option("--imitation", o->imitation,
                  "What the imitation advantage is made of: r_imit (eq. 5), or for a control experiment "
                  "penetration (minus the penetration_rate metric) or self_contact (minus the simulation's self-contact force)")
      ->check(CLI::IsMember(learner::imitation_sources()))
      ->capture_default_str();
  cmd->add_flag("--shuffle-advantages", o->shuffle_advantages,
                "Diagnostic null run: permute the advantages among each track's samples before the step");
  cmd->add_flag("--rank-advantages", o->rank_advantages,
                "Beyond the paper: normalize the ranks of each track's rewards instead of the rewards "
                "(no single outlier carries the step)");
  cmd->add_option("--skip-final-steps", o->skip_final_steps,
                  "Beyond the paper: the gradient leaves out each chain's last K denoising steps, whose "
                  "tiny sigma makes their terms mostly noise (0: every step, the paper's method)")
      ->capture_default_str();
  cmd->add_option("--max-grad-norm", o->max_grad_norm, "Gradient clipping (0: off)")->capture_default_str();
  cmd->add_option("--ddim-steps", o->ddim_steps, "DDIM steps the actors sample with")->capture_default_str();
  cmd->add_option("--eta", o->eta, "DDIM eta (> 0)")->capture_default_str();
  cmd->add_option("--guidance", o->guidance, "Classifier-free guidance w")->capture_default_str();
  cmd->add_option("--iterations", o->iterations, "Stop after this many updates (0: until stopped)")->capture_default_str();
  cmd->add_option("--until-version", o->until_version,
                  "Stop once this version is published, the saved versions of --resume "
                  "counted (instead of --iterations)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--checkpoint-every", o->checkpoint_every, "Iterations between state saves")->capture_default_str();
  cmd->add_option("--wait-for-evaluator", o->wait_for_evaluator_s,
                  "Seconds to hold the first version published until an evaluator of the run reports it has taken it (0: do not wait)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--threads", o->threads, "Threads of the gradient computation")->check(CLI::Range(1, cli::kMaxThreads))->capture_default_str();
  cmd->add_option("--domain", o->domain, "DDS domain")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the tasks")->capture_default_str();
  cmd->add_option("--preset", o->preset, "Refuse a base model of another preset");
  add_security_options(cmd, o->security, "learner");
  on_run(cmd, [o] {
    if (!o->resume && o->base.empty()) return report(Error{"learner: --base is required for a new run"});
    return run(*o);
  });
}

}  // namespace dancerl::cli
