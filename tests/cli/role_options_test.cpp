// cli/role_options: each role's flags declared once. A struct turned into arguments and parsed
// back by the role's own command is the same struct (what `launch local` relies on when it
// starts its children), and the arguments are the expected ones.

#include "cli/role_options.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace dancerl::cli {
namespace {

// Parses `args` as the arguments of a command declared from `table` into a fresh struct.
template <class Options>
Options parsed(const OptionTable<Options>& table, const std::vector<std::string>& args) {
  CLI::App app("test");
  Options o;
  table.declare(&app, o);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them backwards
  app.parse(reversed);
  return o;
}

TEST(RoleOptions, LearnerRoundTripOfEveryFlag) {
  learner::LearnerOptions o;
  o.base = "models/base tiny.ckpt";  // a space survives: one argument each
  o.run = "r1";
  o.corpus_dir = "/tmp/c";
  o.state = "s.state";
  o.resume = true;
  o.samples_per_iter = 12;
  o.samples_per_track = 3;
  o.learning_rate = 1.25e-5;  // std::to_string would give 0.000013
  o.alpha = 0.7;
  o.beta = 0.1 + 0.2;  // 0.30000000000000004, to the last bit
  o.contact_weight = 0.5;
  o.magnitude_weight = 0.25;
  o.fgd_weight = 0.125;
  o.style_weight = 0.375;
  o.style_prior = "runs/old/style.prior";
  o.anti_freezing = "r_anti_velocity";
  o.imitation = "penetration";
  o.shuffle_advantages = true;
  o.rank_advantages = true;
  o.skip_final_steps = 2;
  o.replay_gradients = true;
  o.verify_gradients_every = 3;
  o.max_grad_norm = 0;
  o.ddim_steps = 8;
  o.eta = 0.5;
  o.guidance = 1.5;
  o.iterations = 3;
  o.until_version = 9;
  o.checkpoint_every = 2;
  o.wait_for_evaluator_s = 30;
  o.threads = 1;
  o.domain = 142;
  o.seed = 18446744073709551615ULL;
  o.preset = "tiny";
  o.security = {.dir = "/etc/certs", .identity = "learner2"};
  const std::vector<std::string> args = learner_options().argv(o);
  EXPECT_EQ(args.size(), learner_options().flags().size() + 1) << "every flag, --identity too";
  const learner::LearnerOptions back = parsed(learner_options(), args);
  EXPECT_EQ(back.beta, 0.1 + 0.2);
  EXPECT_EQ(back.learning_rate, 1.25e-5);
  EXPECT_EQ(back.seed, 18446744073709551615ULL);
  EXPECT_EQ(back.security.identity, "learner2");
  EXPECT_TRUE(back == o);
}

TEST(RoleOptions, OnlyWhatDiffersFromTheDefaultIsPassed) {
  learner::LearnerOptions o;
  EXPECT_TRUE(learner_options().argv(o).empty());
  o.run = "r";
  o.learning_rate = 2e-5;
  o.shuffle_advantages = true;
  o.security.dir = "certs";
  o.security.identity = "learner";  // the role's default identity: not repeated
  EXPECT_EQ(learner_options().argv(o),
            (std::vector<std::string>{"--run=r", "--lr=2e-05", "--shuffle-advantages",
                                      "--secure=certs"}));
}

TEST(RoleOptions, ActorAndEvaluatorRoundTrip) {
  actor::ActorOptions a;
  a.domain = 7;
  a.threads = 3;
  a.run = "r";
  a.max_samples = 5;
  a.exit_idle_s = 2.5;
  a.verbose = true;
  a.job = "policy";
  a.imitator = "models/policy small.model";
  a.foot_guidance.weight = 1.5;  // a nested field
  a.hold_contacts = true;
  a.security.dir = "certs";
  a.security.identity = "actor";  // the role's default, which the command sets
  EXPECT_TRUE(parsed(actor_options(), actor_options().argv(a)) == a);

  evaluator::EvaluatorOptions e;
  e.db = "m.db";
  e.domain = 9;
  e.run = "r";
  e.eval_every = 3;
  e.windows_per_track = 1;
  e.threads = 2;
  e.corpus_dir = "c";
  e.exit_after_version = 0;  // the default -1 is "never"; 0 must reach the child
  e.verbose = true;
  e.queue_capacity = 64;
  e.lock_wait_s = 0.25;
  e.imitator = "p.model";
  e.foot_guidance.weight = 0.5;
  e.hold_contacts = true;
  e.security.identity = "evaluator";
  const std::vector<std::string> args = evaluator_options().argv(e);
  EXPECT_NE(std::find(args.begin(), args.end(), "--exit-after-version=0"), args.end());
  EXPECT_TRUE(parsed(evaluator_options(), args) == e);
  // A negative value is one argument too.
  e.exit_after_version = -1;
  e.domain = -3;
  EXPECT_EQ(parsed(evaluator_options(), evaluator_options().argv(e)).domain, -3);
}

TEST(RoleOptions, TrainingFlagsAreTheLearnersOwn) {
  const std::vector<std::string> flags = learner_options().flags();
  for (const std::string& flag : learner_training_flags())
    EXPECT_NE(std::find(flags.begin(), flags.end(), flag), flags.end()) << flag;
}

}  // namespace
}  // namespace dancerl::cli
