#pragma once
// `dancerl launch local --job policy` (cli/launch_policy_commands.cpp): the imitation
// policy's training on this machine. Its own options, and the ones it shares with the
// fine-tuning launch (filled in by cli/launch_commands.cpp from the common flags).

#include <cstdint>
#include <string>
#include <vector>

#include "core/common/error.hpp"
#include "idl/bus/security.hpp"

namespace CLI {
class App;
class Option;
}  // namespace CLI

namespace dancerl::cli {

struct PolicyLaunchOptions {
  // Shared with the fine-tuning launch.
  int actors = 2;
  int iterations = 20;  // in all: with --resume, the saved ones count
  bool resume = false;
  std::string corpus = "corpus";
  std::string run;  // default policy-<date>-<time>
  std::string db;   // default runs/RUN/metrics.db
  int domain = -1;  // -1: derived from the process id
  uint64_t seed = 1;
  int eval_every = 5;
  int eval_windows = 4;  // held-out windows per test clip
  bus::SecurityOptions security{.identity = "launch"};
  // The policy learner's (learner/policy_learner.hpp).
  int rollouts = 8;
  int steps = 1024;
  int episode_steps = 300;
  int checkpoint_every = 5;
  double style_weight = 0.5;
  double lr = 5e-5;
  bool tiny = false;
  bool no_amp = false;
};

// The policy job's own flags on `local` (--rollouts, --steps, --episode-steps,
// --checkpoint-every, --policy-lr, --tiny, --no-amp).
void add_policy_launch_options(CLI::App* local, PolicyLaunchOptions& options);
// A launch's --style-weight serves both jobs: the fine-tuning's dance-prior weight, or with
// --job policy, when given (`style` counted it), AMP's w_S (`weight`, within [0, 1]; the
// options keep their 0.5 otherwise). The error names `command`.
Status take_policy_style_weight(const CLI::Option& style, double weight,
                                PolicyLaunchOptions& options, const std::string& command);
// The policy learner's training flags (--rollouts ... --seed, --tiny, --no-amp), which
// `launch local` and `launch slurm` pass alike.
std::vector<std::string> policy_training_args(const PolicyLaunchOptions& options);
// The policy learner's command line of a launch.
std::vector<std::string> policy_learner_args(const PolicyLaunchOptions& options,
                                             const std::string& domain,
                                             const std::string& state_path);
int run_local_policy(PolicyLaunchOptions options);

}  // namespace dancerl::cli
