#pragma once
// `dancerl launch slurm` (cli/launch_slurm_commands.cpp): its options, the job they plan, and
// the batch script written from it (cli/launch_slurm_script.cpp), for either job: the
// fine-tuning of the dance model (`dancerl learner`) or the imitation policy's training
// (`--job policy`: `dancerl policy-learner`, the actors with `--job policy`).

#include <cstdint>
#include <string>

#include "cli/launch_policy.hpp"

namespace dancerl::cli {

struct SlurmOptions {
  std::string job = "finetune";  // or "policy"
  int nodes = 1;
  // -1: as many as the CPUs of a node of the partition (sinfo) hold, --actor-threads each.
  int actors_per_node = -1;
  std::string time = "4:00:00";
  std::string partition;  // "": the cluster's default partition
  std::string account;
  bool dry_run = false;
  std::string run;      // default slurm-<date>-<time>
  std::string workdir;  // on the shared file system; RUN_DIR is WORKDIR/runs/RUN (default: here)
  std::string base = "models/base-small.ckpt";
  std::string corpus = "corpus";
  std::string db;      // default RUN_DIR/metrics.db
  std::string binary;  // default: this one (it must be where every node finds it)
  int iterations = 20;
  int domain = -1;  // -1: from the run id
  int discovery_port = 0;
  std::string discovery_address;
  int warning_s = 120;
  double iteration_s = 0;  // 0: measured from the run's database, else kDefaultIterationS
  int samples_per_iter = 16;
  int samples_per_track = 4;
  int ddim_steps = 50;
  double lr = 1e-5;
  double style_weight = 0;  // the learner's --style-weight (0: no dance prior)
  std::string style_prior;  // the learner's --style-prior (a dance prior file to start from)
  uint64_t seed = 1;
  int learner_threads = 2;
  int actor_threads = 1;
  int eval_every = 5;
  int eval_windows = 4;
  std::string secure;
  // --job policy: the policy learner's flags (--rollouts, --steps, ...; launch_policy.hpp).
  PolicyLaunchOptions policy;
  bool is_policy() const { return job == "policy"; }
  // The learner's state in RUN_DIR, from which every start but the first resumes.
  std::string state_file() const { return is_policy() ? "policy.state" : "learner.state"; }
};

struct Job {
  SlurmOptions o;  // completed: absolute paths, the run id, the domain, the actors
  std::string run_dir;
  bool resume = false;
  long time_s = 0;
};

// The whole batch script of `job`: #SBATCH lines, each with what it is for, the settings,
// the body (launch_slurm_script.hpp).
std::string script(const Job& job);

}  // namespace dancerl::cli
