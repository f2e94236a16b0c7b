#include "cli/role_options.hpp"

#include "cli/command.hpp"

namespace dancerl::cli {

const OptionTable<actor::ActorOptions>& actor_options() {
  using O = actor::ActorOptions;
  static const OptionTable<O> table = [] {
    OptionTable<O> t;
    t.option("--domain", &O::domain, "DDS domain");
    t.option("--threads", &O::threads, "Sampler threads", ShowDefault::kYes,
             [](CLI::Option* o) { o->check(cli::range(1, kMaxThreads)); });
    t.option("--run", &O::run, "Work only for this run id", ShowDefault::kNo);
    t.option("--max-samples", &O::max_samples, "Exit after publishing this many (0: never)",
             ShowDefault::kYes, [](CLI::Option* o) { o->check(at_least(0)); });
    t.option("--exit-idle", &O::exit_idle_s,
             "Exit after this many seconds without new weights (0: never)", ShowDefault::kYes,
             [](CLI::Option* o) { o->check(at_least(0)); });
    t.flag("-v,--verbose", &O::verbose, "One line per sample");
    t.option("--job", &O::job,
             "finetune: sample and score dances; policy: rollouts for the imitation policy",
             ShowDefault::kYes, [](CLI::Option* o) {
               o->check(CLI::IsMember({"finetune", "policy"}));
             });
    t.option("--imitator", &O::imitator,
             "A policy file (dancerl policy train) scores the samples instead of the PD tracker",
             ShowDefault::kNo);
    t.option("--fgd-guidance", &O::foot_guidance, &diffusion::FootGuidanceConfig::weight,
             "Foot-ground guidance weight of every sample's chain (0: off)");
    t.flag("--hold-contacts", &O::hold_contacts,
           "Hold feet still while their predicted contact lasts");
    t.security(&O::security, "actor");
    return t;
  }();
  return table;
}

const OptionTable<learner::LearnerOptions>& learner_options() {
  using O = learner::LearnerOptions;
  static const OptionTable<O> table = [] {
    OptionTable<O> t;
    t.option("--base", &O::base, "Base model checkpoint (dancerl pretrain)", ShowDefault::kNo);
    t.option("--run", &O::run, "Run id", ShowDefault::kNo, [](CLI::Option* o) { o->required(); });
    t.option("--corpus", &O::corpus_dir, "Corpus folder (the music catalog)");
    t.option("--state", &O::state, "Learner state file (default runs/RUN/learner.state)",
             ShowDefault::kNo);
    t.flag("--resume", &O::resume, "Continue the run from its state file");
    t.option("--samples-per-iter", &O::samples_per_iter, "Trajectories per update (B)");
    t.option("--samples-per-track", &O::samples_per_track, "Samples of each track in an iteration");
    t.option("--lr", &O::learning_rate, "Adam learning rate");
    t.option("--alpha", &O::alpha, "Weight of the imitation advantage");
    t.option("--beta", &O::beta, "Weight of the anti-freezing advantage");
    t.option("--contact-weight", &O::contact_weight,
             "Weight of a third advantage beyond the paper, from minus the simulation's "
             "self-contact force "
             "(0: the paper's method)");
    t.option("--magnitude-weight", &O::magnitude_weight,
             "Weight of a further anti-freezing advantage beyond the paper, from the magnitude of "
             "motion "
             "(beside --anti-freezing's; 0: the paper's method)");
    t.option("--fgd-weight", &O::fgd_weight,
             "Weight gamma of the FGD advantage (minus the foot-ground deviation, per-track "
             "normalized; 0: the paper's eq. 4)");
    t.option("--style-weight", &O::style_weight,
             "Weight of the dance prior's advantage (beyond the paper): AMP's style reward of a "
             "discriminator of the corpus's clean clips against the samples, trained as they "
             "arrive (0: off; at most 10)");
    t.option("--style-prior", &O::style_prior,
             "A dance prior file (runs/RUN/style.prior) the discriminator of a new run starts "
             "from",
             ShowDefault::kNo);
    t.option("--anti-freezing", &O::anti_freezing,
             "What the anti-freezing advantage is made of: r_anti (eq. 6), or for experiments "
             "r_anti_velocity (eq. 6 without acceleration) or magnitude (mean absolute change)",
             ShowDefault::kYes,
             [](CLI::Option* o) { o->check(CLI::IsMember(learner::anti_freezing_sources())); });
    t.option("--imitation", &O::imitation,
             "What the imitation advantage is made of: r_imit (eq. 5), or for a control experiment "
             "penetration (minus the penetration_rate metric) or self_contact (minus the "
             "simulation's self-contact force)",
             ShowDefault::kYes,
             [](CLI::Option* o) { o->check(CLI::IsMember(learner::imitation_sources())); });
    t.flag(
        "--shuffle-advantages", &O::shuffle_advantages,
        "Diagnostic null run: permute the advantages among each track's samples before the step");
    t.flag("--rank-advantages", &O::rank_advantages,
           "Beyond the paper: normalize the ranks of each track's rewards instead of the rewards "
           "(no single outlier carries the step)");
    t.option("--skip-final-steps", &O::skip_final_steps,
             "Beyond the paper: the gradient leaves out each chain's last K denoising steps, whose "
             "tiny sigma makes their terms mostly noise (0: every step, the paper's method)");
    t.flag("--replay-gradients", &O::replay_gradients,
           "Recompute each chain's gradient in the learner, checking every step's log-probability "
           "against the actor's, instead of weighting the score gradient the actor sends with it "
           "(the same gradient up to float rounding, at the cost of the chain's forward passes)");
    t.option("--verify-gradients-every", &O::verify_gradients_every,
             "Versions between checks of the actors' score gradients: one sample's chain replayed "
             "and compared (0: never; on a mismatch the iteration replays every chain)",
             ShowDefault::kYes, [](CLI::Option* o) { o->check(at_least(0)); });
    t.option("--max-grad-norm", &O::max_grad_norm, "Gradient clipping (0: off)");
    t.option("--ddim-steps", &O::ddim_steps, "DDIM steps the actors sample with");
    t.option("--eta", &O::eta, "DDIM eta (> 0)");
    t.option("--guidance", &O::guidance, "Classifier-free guidance w");
    t.option("--iterations", &O::iterations, "Stop after this many updates (0: until stopped)",
             ShowDefault::kYes, [](CLI::Option* o) { o->check(at_least(0)); });
    t.option("--until-version", &O::until_version,
             "Stop once this version is published, the saved versions of --resume "
             "counted (instead of --iterations)",
             ShowDefault::kNo, [](CLI::Option* o) { o->check(at_least(0)); });
    t.option("--checkpoint-every", &O::checkpoint_every, "Iterations between state saves");
    t.option("--wait-for-evaluator", &O::wait_for_evaluator_s,
             "Seconds to hold the first version published until an evaluator of the run reports it "
             "has taken it (0: do not wait)",
             ShowDefault::kYes, [](CLI::Option* o) { o->check(at_least(0)); });
    t.option("--threads", &O::threads, "Threads of the gradient computation", ShowDefault::kYes,
             [](CLI::Option* o) { o->check(cli::range(1, kMaxThreads)); });
    t.option("--domain", &O::domain, "DDS domain");
    t.option(
        "--seed", &O::seed,
        "Seed of the tasks: which windows and sampling seeds each iteration draws (another seed "
        "repeats a run with other draws)");
    t.option("--preset", &O::preset, "Refuse a base model of another preset", ShowDefault::kNo);
    t.security(&O::security, "learner");
    return t;
  }();
  return table;
}

const std::set<std::string>& learner_training_flags() {
  static const std::set<std::string> flags = {"--samples-per-iter",
                                              "--samples-per-track",
                                              "--lr",
                                              "--alpha",
                                              "--beta",
                                              "--contact-weight",
                                              "--magnitude-weight",
                                              "--fgd-weight",
                                              "--style-weight",
                                              "--style-prior",
                                              "--anti-freezing",
                                              "--imitation",
                                              "--seed",
                                              "--shuffle-advantages",
                                              "--rank-advantages",
                                              "--skip-final-steps",
                                              "--replay-gradients",
                                              "--verify-gradients-every",
                                              "--ddim-steps"};
  return flags;
}

const OptionTable<evaluator::EvaluatorOptions>& evaluator_options() {
  using O = evaluator::EvaluatorOptions;
  static const OptionTable<O> table = [] {
    OptionTable<O> t;
    t.option("--db", &O::db, "SQLite database file (created if missing)", ShowDefault::kNo,
             [](CLI::Option* o) { o->required(); });
    t.option("--domain", &O::domain, "DDS domain");
    t.option("--run", &O::run, "Archive only this run id", ShowDefault::kNo);
    t.option("--eval-every", &O::eval_every, "Versions between evaluations (0: never)",
             ShowDefault::kYes, [](CLI::Option* o) { o->check(at_least(0)); });
    t.option("--windows-per-track", &O::windows_per_track, "Evaluation windows per test track",
             ShowDefault::kYes, [](CLI::Option* o) { o->check(at_least(1)); });
    t.option("--threads", &O::threads, "Evaluation threads", ShowDefault::kYes,
             [](CLI::Option* o) { o->check(cli::range(1, kMaxThreads)); });
    t.option("--corpus", &O::corpus_dir, "Corpus whose test clips are the ground truth of Div/FID");
    t.option("--exit-after-version", &O::exit_after_version,
             "Exit once this version is archived (and evaluated)", ShowDefault::kNo,
             [](CLI::Option* o) { o->check(at_least(0)); });
    t.option("--queue", &O::queue_capacity,
             "Records that may wait for the database (a longer lock or "
             "failure loses what does not fit, and says so)",
             ShowDefault::kYes, [](CLI::Option* o) { o->check(cli::range(1, 1 << 24)); });
    t.option("--lock-wait", &O::lock_wait_s, "At exit: seconds to wait out a lock on the database",
             ShowDefault::kYes, [](CLI::Option* o) { o->check(cli::range(0.0, 86400.0)); });
    t.flag("-v,--verbose", &O::verbose, "Log every evaluation");
    t.option("--fgd-guidance", &O::foot_guidance, &diffusion::FootGuidanceConfig::weight,
             "Foot-ground guidance weight of the evaluation's sampling, as the actors' (0: off)");
    t.flag("--hold-contacts", &O::hold_contacts,
           "Hold feet still while their predicted contact lasts");
    t.option("--imitator", &O::imitator,
             "A policy file (dancerl policy train) scores the evaluation instead of the PD tracker",
             ShowDefault::kNo);
    t.security(&O::security, "evaluator");
    return t;
  }();
  return table;
}

}  // namespace dancerl::cli
