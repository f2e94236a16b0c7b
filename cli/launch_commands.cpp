// `dancerl launch local [--actors N] [--iterations I]`: the whole system on this machine —
// evaluator, learner and N actors as separate processes of this binary over DDS — with one
// progress line per iteration and, at the end, the held-out evaluation at version 0 against
// the last version. Logs go to runs/RUN/<role>.log. `--resume --run RUN` continues a run
// that stopped (Ctrl-C, a crash, or --iterations reached) from runs/RUN/learner.state up to
// --iterations versions in all.

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cli/command.hpp"
#include "cli/launch_children.hpp"
#include "cli/launch_policy.hpp"
#include "cli/role_options.hpp"
#include "core/common/number.hpp"
#include "core/diffusion/foot_guidance.hpp"
#include "core/motion/skeleton.hpp"
#include "core/physics/score.hpp"
#include "core/policy/policy_imitator.hpp"
#include "idl/bus/bus.hpp"
#include "idl/rlPubSubTypes.h"
#include "idl/wire/wire.hpp"
#include "learner/learner.hpp"
#include "learner/rl_state.hpp"
#include "learner/rl_update.hpp"
#include "learner/style_prior.hpp"
#include "storage/metrics_store/store.hpp"

extern char** environ;

namespace dancerl::cli {
namespace {

// How long the learner holds its first version (0, or the saved one on --resume) for the
// evaluator (whose start-up loads the SQLite store and the corpus's held-out windows) before
// it goes on without it.
constexpr double kEvaluatorWaitS = 30;

// What `launch local` is told: its own flags, and the roles' options it passes on to its
// children (the learner's training flags declared from the learner's table, role_options.hpp).
struct LaunchOptions {
  int actors = 2;
  int iterations = 20;  // versions in all: with --resume, the saved ones count
  bool resume = false;
  std::string base = "models/base-small.ckpt";
  std::string corpus = "corpus";
  std::string run;
  std::string db;
  int domain = -1;  // -1: derived from the process id (runs on one machine do not mix)
  // --learner-threads, --actor-threads, --eval-every and --eval-windows set these.
  learner::LearnerOptions learner;
  actor::ActorOptions actor;
  evaluator::EvaluatorOptions evaluator;
  // --secure DIR: every role gets it and uses its own identity there; this process is "launch".
  bus::SecurityOptions security{.identity = "launch"};
};

std::atomic<bool> g_launch_stop{false};
extern "C" void on_launch_signal(int) {
  g_launch_stop.store(true);
}

// The progress line of one iteration record (of `iterations` in all).
void print_iteration(const msg::Iteration& it, int iterations,
                     std::chrono::steady_clock::time_point t0) {
  std::map<std::string, double> m;
  for (const msg::NamedValue& v : it.metrics()) m[v.name()] = v.value();
  uint64_t dropped = 0;
  for (const msg::Count& c : it.dropped()) dropped += c.value();
  std::printf(
      "iteration %u/%d: %u samples, r_imit %.4f, r_anti %.4f, penetration %.3g, fgd %.3g, "
      "|g| %.3g%s, "
      "wait %.1f s, update %.1f s, %llu dropped, %.0f s elapsed\n",
      it.version() + 1, iterations, it.samples(), m["mean_r_imit"], m["mean_r_anti"],
      m["mean_penetration_rate"], m["mean_fgd"], m["grad_norm"], it.skipped() ? " SKIPPED" : "",
      m["wait_s"], m["gradient_s"], static_cast<unsigned long long>(dropped),
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  std::fflush(stdout);
}

// What each child is told: the roles' options of `o`, with the run, corpus, domain, database
// and security folder of the launch, the learner's state file and the iterations still to do
// after `saved_version`.
struct ChildOptions {
  evaluator::EvaluatorOptions evaluator;
  learner::LearnerOptions learner;
  actor::ActorOptions actor;
};
ChildOptions child_options(const LaunchOptions& o, const std::string& state_path,
                           uint32_t saved_version) {
  ChildOptions c{o.evaluator, o.learner, o.actor};
  c.evaluator.db = o.db;
  c.evaluator.domain = o.domain;
  c.evaluator.run = o.run;
  c.evaluator.corpus_dir = o.corpus;
  c.evaluator.exit_after_version = o.iterations;
  c.evaluator.security.dir = o.security.dir;
  c.learner.run = o.run;
  c.learner.corpus_dir = o.corpus;
  c.learner.domain = o.domain;
  c.learner.state = state_path;
  c.learner.iterations = o.iterations - static_cast<int>(saved_version);
  c.learner.wait_for_evaluator_s = kEvaluatorWaitS;
  c.learner.resume = o.resume;
  if (!o.resume) c.learner.base = o.base;  // a resumed learner starts from its state file
  c.learner.security.dir = o.security.dir;
  // The evaluator scores with the actors' imitator and samples with their guidance.
  c.evaluator.imitator = o.actor.imitator;
  c.evaluator.foot_guidance = o.actor.foot_guidance;
  c.evaluator.hold_contacts = o.actor.hold_contacts;
  c.actor.domain = o.domain;
  c.actor.run = o.run;
  c.actor.security.dir = o.security.dir;
  return c;
}

int run_local(LaunchOptions o) {
  if (o.actors < 1 || o.iterations < 1)
    return report(Error{"launch: --actors and --iterations must be positive"});
  if (o.resume && o.run.empty())
    return report(Error{"launch: --resume needs the --run to continue"});
  if (auto ok = learner::check_skip_final_steps(o.learner.skip_final_steps, o.learner.ddim_steps);
      !ok)
    return report(Error{"launch: " + ok.error().message});
  std::vector<std::string> needed;
  if (!o.resume) needed.push_back(o.base);  // a resumed learner starts from its state file
  needed.push_back(o.corpus);
  if (auto ok = diffusion::check_foot_guidance(o.actor.foot_guidance); !ok)
    return report(Error{"launch: " + ok.error().message});
  if (auto ok = learner::check_style_weight(o.learner.style_weight, o.learner.style_prior); !ok)
    return report(Error{"launch: " + ok.error().message});
  if (!o.learner.style_prior.empty())  // a prior that does not fit the motion layout
    if (auto ok = learner::check_style_prior_file(o.learner.style_prior); !ok)
      return report(ok.error());
  if (!o.actor.imitator.empty()) {  // a file that does not fit is refused before any process starts
    auto imitator = policy::PolicyImitator::load(
        o.actor.imitator, motion::make_skeleton(physics::ScoreConfig{}.height_m));
    if (!imitator) return report(imitator.error());
  }
  for (const std::string& path : needed)
    if (!std::filesystem::exists(path))
      return report(Error{path +
                          ": not found (the base model comes from `dancerl pretrain`, the corpus "
                          "from `dancerl corpus make --out corpus`)"});
  if (o.run.empty()) o.run = stamped_run_id("local");
  const std::filesystem::path dir = std::filesystem::path("runs") / o.run;
  const std::string state_path = (dir / "learner.state").string();
  // A resumed run goes on from the saved version to --iterations versions in all.
  uint32_t saved_version = 0;
  if (o.resume) {
    if (!std::filesystem::exists(state_path))
      return report(Error{state_path + ": not found: run '" + o.run +
                          "' has no saved learner state to resume"});
    auto state = learner::load_rl_state(state_path);
    if (!state) return report(state.error());
    saved_version = state->version;
    if (saved_version >= static_cast<uint32_t>(o.iterations))
      return report(Error{"launch: run '" + o.run + "' is at version " +
                          std::to_string(saved_version) +
                          " already: pass --iterations above it to go on"});
  }
  std::filesystem::create_directories(dir);
  if (o.db.empty()) o.db = (dir / "metrics.db").string();
  if (o.domain < 0) o.domain = 100 + static_cast<int>(getpid() % 100);
  const std::string domain = std::to_string(o.domain);
  std::signal(SIGINT, on_launch_signal);
  std::signal(SIGTERM, on_launch_signal);

  const std::string resumed = o.resume ? " from version " + std::to_string(saved_version) : "";
  std::fprintf(stderr,
               "dancerl launch: run %s, domain %s, %d actors, %d iterations%s; logs in %s\n",
               o.run.c_str(), domain.c_str(), o.actors, o.iterations, resumed.c_str(), dir.c_str());
  auto participant = bus::Participant::create(
      {.domain = o.domain, .name = "dancerl launch", .security = o.security});
  if (!participant) return report(participant.error());
  auto iterations = bus::Reader<msg::IterationPubSubType>::create(
      *participant, wire::kIterationsTopic, "iteration_reader");
  if (!iterations) return report(iterations.error());

  // Each child gets its role's options struct as arguments (role_options.hpp); the structs
  // carry the security folder, so the starter adds none.
  RoleStarter roles{.dir = dir.string(), .secure_dir = "", .append = o.resume};
  std::vector<Child>& children = roles.children;
  auto command = [](const char* role, std::vector<std::string> args) {
    args.insert(args.begin(), role);
    return args;
  };
  const ChildOptions child = child_options(o, state_path, saved_version);
  bool ok =
      roles.start("evaluator", command("evaluator", evaluator_options().argv(child.evaluator)));
  ok = ok && roles.start("learner", command("learner", learner_options().argv(child.learner)));
  if (ok) wait_for_learner(**iterations, 30, g_launch_stop);
  for (int i = 0; ok && i < o.actors; ++i)
    ok = roles.start("actor" + std::to_string(i),
                     command("actor", actor_options().argv(child.actor)));
  const auto t0 = std::chrono::steady_clock::now();
  std::map<uint32_t, uint32_t> learned;  // version -> samples, from the learner's records
  auto show = [&](const msg::Iteration& it) { print_iteration(it, o.iterations, t0); };
  int code = ok ? watch_run(children, **iterations, o.run, learned, g_launch_stop, show) : 1;
  code = finish_children(children, code, g_launch_stop);
  // The archive against what the learner reported: every iteration, each of its samples
  // once, every evaluation scheduled (version 0 or the resumed one when due, every
  // --eval-every, the last); and a record heard of every iteration made (saved .. iterations - 1),
  // so that a launch that heard none cannot pass the check with nothing to hold the archive to.
  std::set<int64_t> scheduled, made;
  if (code == 0 && !g_launch_stop.load()) {
    for (int64_t v = saved_version; v <= o.iterations; ++v)
      if ((o.evaluator.eval_every > 0 && v % o.evaluator.eval_every == 0) || v == o.iterations)
        scheduled.insert(v);
    for (int64_t v = saved_version; v < o.iterations; ++v) made.insert(v);
  }
  const bool incomplete = !archive_matches(o.db, o.run, learned, scheduled, made);
  if (incomplete && code == 0) code = 1;
  std::printf("run %s: %s, database %s, %.0f s\n", o.run.c_str(),
              code == 0    ? "done"
              : incomplete ? "ARCHIVE INCOMPLETE"
                           : "FAILED",
              o.db.c_str(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return code;
}

// `--job policy`: the shared flags of this launch, with the policy job's own.
PolicyLaunchOptions policy_launch(const LaunchOptions& o, PolicyLaunchOptions p) {
  p.actors = o.actors;
  p.iterations = o.iterations;
  p.resume = o.resume;
  p.corpus = o.corpus;
  p.run = o.run;
  p.db = o.db;
  p.domain = o.domain;
  p.seed = o.learner.seed;
  p.eval_every = o.evaluator.eval_every;
  p.eval_windows = o.evaluator.windows_per_track;
  p.security = o.security;
  return p;
}

// A flag of one job given with the other would be ignored: refused instead, in one line.
Status refuse_the_other_jobs_flags(const CLI::App& local, const std::string& job) {
  std::vector<std::string> finetune_only = {"--base", "--imitator", "--fgd-guidance",
                                            "--hold-contacts", "--actor-threads",
                                            "--learner-threads"};
  for (const std::string& flag : learner_training_flags())
    if (flag != "--style-weight" && flag != "--seed") finetune_only.push_back(flag);
  const std::vector<std::string> policy_only = {"--rollouts",   "--steps",     "--episode-steps",
                                                "--checkpoint-every", "--policy-lr", "--tiny",
                                                "--no-amp"};
  const bool policy = job == "policy";
  for (const std::string& flag : policy ? finetune_only : policy_only)
    if (local.count(flag) > 0)
      return fail("launch: " + flag + " is an option of --job " +
                  (policy ? "finetune" : "policy") + ", not of --job " + job +
                  " (it would be ignored)" +
                  (flag == "--lr" ? "; the policy's learning rate is --policy-lr" : ""));
  return {};
}

}  // namespace

void add_launch_cluster_command(CLI::App* launch);  // cli/launch_cluster_commands.cpp
void add_launch_slurm_command(CLI::App* launch);    // cli/launch_slurm_commands.cpp

void add_launch_commands(CLI::App& app) {
  CLI::App* launch = app.add_subcommand("launch", "Start the whole system");
  launch->require_subcommand(1);
  auto o = std::make_shared<LaunchOptions>();
  CLI::App* local = launch->add_subcommand(
      "local",
      "Evaluator, learner and N actors on this machine; a table of the held-out "
      "evaluation at version 0 against the last version at the end");
  local->add_option("--actors", o->actors, "Actor processes")->capture_default_str();
  local
      ->add_option("--iterations", o->iterations,
                   "Policy-gradient iterations (with --resume: in all, the saved ones included)")
      ->capture_default_str();
  local->add_flag(
      "--resume", o->resume,
      "Continue --run from runs/RUN/learner.state (give its --db and learner options again)");
  local->add_option("--base", o->base, "Base model (dancerl pretrain)")->capture_default_str();
  local->add_option("--corpus", o->corpus, "Corpus folder")->capture_default_str();
  local->add_option("--run", o->run, "Run id (default local-<date>-<time>)");
  local->add_option("--db", o->db, "Metrics database (default runs/RUN/metrics.db)");
  local->add_option("--domain", o->domain, "DDS domain (default 100 + pid % 100)");
  learner_options().declare(local, o->learner, learner_training_flags());
  // The actors' scoring and sampling, which the evaluator shares (child_options).
  actor_options().declare(local, o->actor, {"--imitator", "--fgd-guidance", "--hold-contacts"});
  local
      ->add_option("--eval-every", o->evaluator.eval_every, "Versions between held-out evaluations")
      ->check(cli::at_least(0))
      ->capture_default_str();
  local
      ->add_option("--eval-windows", o->evaluator.windows_per_track,
                   "Held-out windows per test track in an evaluation")
      ->check(cli::at_least(1))
      ->capture_default_str();
  local->add_option("--actor-threads", o->actor.threads, "Threads per actor")
      ->check(cli::range(1, cli::kMaxThreads))
      ->capture_default_str();
  local->add_option("--learner-threads", o->learner.threads, "Learner threads")
      ->check(cli::range(1, cli::kMaxThreads))
      ->capture_default_str();
  local->add_option(
      "--secure", o->security.dir,
      "DDS-Security for every role: the folder made by deploy/security/make-certs.sh");
  auto job = std::make_shared<std::string>("finetune");
  local
      ->add_option(
          "--job", *job,
          "finetune: the diffusion model's fine-tuning; policy: the imitation policy's training")
      ->check(CLI::IsMember({"finetune", "policy"}))
      ->capture_default_str();
  // One --style-weight for both jobs: the weight of AMP's style reward, the dance prior's
  // advantage of the fine-tuning (0 unless given) or the policy's w_S (0.5 unless given).
  CLI::Option* style = local->get_option("--style-weight");
  style->description(
      "Weight of AMP's style reward: of the dance prior's advantage (fine-tuning, 0: off, at "
      "most 10) or --job policy: w_S (w_G = 1 - w_S; 0.5 unless given)");
  auto policy = std::make_shared<PolicyLaunchOptions>();
  add_policy_launch_options(local, *policy);
  on_run(local, [local, o, job, policy, style] {
    if (auto ok = refuse_the_other_jobs_flags(*local, *job); !ok) return report(ok.error());
    if (*job != "policy") return run_local(*o);
    if (auto ok = take_policy_style_weight(*style, o->learner.style_weight, *policy, "launch"); !ok)
      return report(ok.error());
    return run_local_policy(policy_launch(*o, *policy));
  });
  add_launch_cluster_command(launch);
  add_launch_slurm_command(launch);
}

}  // namespace dancerl::cli
