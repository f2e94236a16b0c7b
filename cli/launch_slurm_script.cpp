// The batch script of `dancerl launch slurm` (launch_slurm.hpp): the #SBATCH lines and the
// settings from the options, then the body every job shares (launch_slurm_script.hpp). The
// two jobs differ in the settings alone: which learner, its state file and flags, the actors'
// --job.

#include "cli/launch_slurm_script.hpp"

#include <sstream>
#include <string>
#include <vector>

#include "cli/launch_slurm.hpp"
#include "cli/shell.hpp"
#include "core/common/number.hpp"

namespace dancerl::cli {

namespace {

std::string words(const std::vector<std::string>& argv) {
  std::string s;
  for (const std::string& a : argv) s += (s.empty() ? "" : " ") + shell_quote(a);
  return s;
}

// The learner's flags of the run (the ones the body does not pass itself). The fine-tuning
// learner checkpoints every version, so that a start killed after its warning loses none;
// the policy learner saves when stopped, and holds its first and last versions for the
// evaluator, which starts beside it.
std::vector<std::string> learner_options(const SlurmOptions& o) {
  if (o.is_policy()) {
    std::vector<std::string> args = policy_training_args(o.policy);
    args.insert(args.end(), {"--wait-for-evaluator", "30"});
    return args;
  }
  std::vector<std::string> args = {"--samples-per-iter",
                                   std::to_string(o.samples_per_iter),
                                   "--samples-per-track",
                                   std::to_string(o.samples_per_track),
                                   "--ddim-steps",
                                   std::to_string(o.ddim_steps),
                                   "--lr",
                                   shortest_number(o.lr),
                                   "--seed",
                                   std::to_string(o.seed),
                                   "--threads",
                                   std::to_string(o.learner_threads),
                                   "--checkpoint-every",
                                   "1"};
  if (o.style_weight != 0)
    args.insert(args.end(), {"--style-weight", shortest_number(o.style_weight)});
  if (!o.style_prior.empty()) args.insert(args.end(), {"--style-prior", o.style_prior});
  return args;
}

}  // namespace

std::string script(const Job& job) {
  const SlurmOptions& o = job.o;
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# One dancerl " << (o.is_policy() ? "imitation policy training" : "fine-tuning")
    << " run as a Slurm batch job, written by `dancerl launch slurm`\n"
    << "# (deploy/slurm/README.md). Submit it again by hand with `sbatch " << job.run_dir
    << "/job.sbatch`.\n"
    << "#\n"
    << "# Its name in squeue and sacct.\n#SBATCH --job-name=" << shell_quote("dancerl-" + o.run)
    << "\n";
  if (!o.partition.empty())
    s << "# The partition (queue) it runs in.\n#SBATCH --partition=" << shell_quote(o.partition)
      << "\n";
  if (!o.account.empty())
    s << "# The account its time is charged to.\n#SBATCH --account=" << shell_quote(o.account)
      << "\n";
  s << "# Nodes: the first runs the learner, the evaluator and the discovery server, every one "
       "actors.\n"
    << "#SBATCH --nodes=" << o.nodes << "\n"
    << "# One task per actor on every node (the srun step below starts them).\n"
    << "#SBATCH --ntasks-per-node=" << o.actors_per_node << "\n"
    << "# CPUs of each actor, one per sampler thread.\n"
    << "#SBATCH --cpus-per-task=" << o.actor_threads << "\n"
    << "# The time limit of one start; before it the job saves the run and requeues itself.\n"
    << "#SBATCH --time=" << o.time << "\n"
    << "# SIGTERM to this script " << o.warning_s
    << " s before the time limit (Slurm may send it up to 60 s earlier):\n"
    << "# the learner checkpoints, and the job is requeued.\n"
    << "#SBATCH --signal=B:TERM@" << o.warning_s << "\n"
    << "# The job may be requeued (by itself, on preemption, after a node failure); every start\n"
    << "# resumes the run from RUN_DIR/" << o.state_file() << ".\n"
    << "#SBATCH --requeue\n"
    << "# This script's own lines (one per start and stop), on the shared file system; a requeued\n"
    << "# start appends to them instead of truncating them.\n"
    << "#SBATCH --output=" << shell_quote(job.run_dir + "/slurm-%j.out") << "\n"
    << "#SBATCH --open-mode=append\n"
    << "\n"
    << "# ---- settings (`dancerl launch slurm` writes them from its options) ----\n"
    << "DANCERL=" << shell_quote(o.binary) << "  # the binary, where every node finds it\n"
    << "RUN=" << shell_quote(o.run) << "\n"
    << "RUN_DIR=" << shell_quote(job.run_dir) << "  # state and logs, on the shared file system\n"
    << "DB=" << shell_quote(o.db) << "  # the evaluator's database\n"
    << (o.is_policy() ? "" : "BASE=" + shell_quote(o.base) + "  # the base model of a new run\n")
    << "CORPUS=" << shell_quote(o.corpus) << "\n"
    << "ITERATIONS=" << o.iterations
    << "  # versions in all; a requeued start goes on to the same\n"
    << "DOMAIN=" << o.domain << "  # the DDS domain\n"
    << "DISCOVERY_PORT=" << o.discovery_port
    << "  # the discovery server's UDP port (0: 20000 + job id % 10000)\n"
    << "DISCOVERY_ADDRESS=" << shell_quote(o.discovery_address)
    << "  # its address (\"\": the first of `hostname -I`)\n"
    << "ACTOR_THREADS=" << o.actor_threads << "\n"
    << "SECURE=" << shell_quote(o.secure)
    << "  # a deploy/security/make-certs.sh folder for every role (\"\": none)\n"
    << "ACTOR_OPTIONS=(--job " << o.job << ")  # the actors' job\n"
    << "LEARNER=" << (o.is_policy() ? "policy-learner" : "learner") << "  # the learner's command\n"
    << "STATE=" << o.state_file()
    << "  # its state in RUN_DIR: a start that finds it resumes from it\n"
    << "LEARNER_UNTIL=" << (o.is_policy() ? "--iterations" : "--until-version")
    << "  # its flag for ITERATIONS\n"
    << "NEW_RUN_OPTIONS=(" << (o.is_policy() ? "" : "--base \"$BASE\"")
    << ")  # what the first start passes instead of --resume\n"
    << "LEARNER_OPTIONS=(" << words(learner_options(o)) << ")\n"
    << "EVALUATOR_OPTIONS=("
    << words({"--eval-every", std::to_string(o.eval_every), "--windows-per-track",
              std::to_string(o.eval_windows)})
    << ")\n\n"
    << kSlurmJobBody;
  return s.str();
}

}  // namespace dancerl::cli
