// `dancerl launch local --job policy`: the imitation policy's training (PPO with AMP's motion
// prior, learner/policy_learner.hpp) on this machine — evaluator, policy learner and N actors
// (`dancerl actor --job policy`) as processes of this binary over DDS — with one progress line
// per iteration, the fine-tuning launch's supervision (cli/launch_children.hpp), and at the
// end the held-out tracking evaluation of the first version against the last and the check
// that the archive holds every iteration, each rollout the learner accepted once, and every
// evaluation scheduled. Logs go to runs/RUN/<role>.log, the state to runs/RUN/policy.state;
// `--resume --run RUN` continues it up to --iterations in all.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <map>
#include <set>
#include <thread>

#include "cli/command.hpp"
#include "cli/launch_children.hpp"
#include "cli/launch_policy.hpp"
#include "core/common/number.hpp"
#include "core/control/training_state.hpp"
#include "idl/bus/bus.hpp"
#include "idl/rlPubSubTypes.h"
#include "idl/statusPubSubTypes.h"
#include "idl/wire/wire.hpp"

namespace dancerl::cli {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_policy_launch_stop{false};
extern "C" void on_policy_launch_signal(int) {
  g_policy_launch_stop.store(true);
}

// The versions the evaluator evaluates from `first` on (policy_archive.hpp): 0, every
// `every`, and the last.
std::set<int64_t> scheduled_evaluations(int64_t first, int64_t last, int every) {
  std::set<int64_t> out;
  for (int64_t v = first; v <= last; ++v)
    if (v == 0 || (every > 0 && v % every == 0) || v == last) out.insert(v);
  return out;
}

// Waits up to `seconds` for the evaluator of `run` on the status topic: version 0 is on the
// weights topic only while it is collected, so the evaluator must be up to take it.
bool wait_for_evaluator(bus::Reader<msg::StatusPubSubType>& status, const std::string& run,
                        double seconds) {
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end && !g_policy_launch_stop.load()) {
    status.wait(std::chrono::milliseconds(200));
    std::vector<msg::Status> seen;
    status.take(seen);
    for (const msg::Status& s : seen)
      if (s.role() == "evaluator" && s.run_id() == run) return true;
  }
  return false;
}

// One line per iteration: the PPO and AMP curves the learner reports.
void print_progress(const msg::Iteration& it, int iterations, double elapsed_s) {
  std::map<std::string, double> m;
  for (const msg::NamedValue& v : it.metrics()) m[v.name()] = v.value();
  uint64_t dropped = 0;
  for (const msg::Count& c : it.dropped()) dropped += c.value();
  std::printf(
      "iteration %u/%d: %u rollouts, r_G %.4f, r_S %.4f, return %.2f, episode %.0f steps, "
      "%.0f falls, kl %.4f, clip %.2f, D acc %.2f, %.0f steps/s, %llu dropped, %.0f s elapsed\n",
      it.version() + 1, iterations, it.samples(), m["mean_r_goal"], m["mean_r_style"],
      m["mean_episode_return"], m["mean_episode_length"], m["falls"], m["approx_kl"],
      m["clip_fraction"], m["disc_accuracy"], m["samples_per_s"],
      static_cast<unsigned long long>(dropped), elapsed_s);
  std::fflush(stdout);
}

}  // namespace

std::vector<std::string> policy_training_args(const PolicyLaunchOptions& o) {
  std::vector<std::string> args = {"--rollouts",
                                   std::to_string(o.rollouts),
                                   "--steps",
                                   std::to_string(o.steps),
                                   "--episode-steps",
                                   std::to_string(o.episode_steps),
                                   "--checkpoint-every",
                                   std::to_string(o.checkpoint_every),
                                   "--style-weight",
                                   shortest_number(o.style_weight),
                                   "--lr",
                                   shortest_number(o.lr),
                                   "--seed",
                                   std::to_string(o.seed)};
  if (o.tiny) args.push_back("--tiny");
  if (o.no_amp) args.push_back("--no-amp");
  return args;
}

std::vector<std::string> policy_learner_args(const PolicyLaunchOptions& o,
                                             const std::string& domain,
                                             const std::string& state_path) {
  std::vector<std::string> args = {"policy-learner",
                                   "--run",
                                   o.run,
                                   "--corpus",
                                   o.corpus,
                                   "--domain",
                                   domain,
                                   "--state",
                                   state_path,
                                   "--iterations",
                                   std::to_string(o.iterations)};
  const std::vector<std::string> training = policy_training_args(o);
  args.insert(args.end(), training.begin(), training.end());
  args.insert(args.end(), {"--wait-for-evaluator", "30"});
  if (o.resume) args.push_back("--resume");
  return args;
}

void add_policy_launch_options(CLI::App* local, PolicyLaunchOptions& o) {
  local->add_option("--rollouts", o.rollouts, "--job policy: rollouts per iteration")
      ->check(cli::range(1, 4096))
      ->capture_default_str();
  local->add_option("--steps", o.steps, "--job policy: environment steps per rollout")
      ->check(cli::range(1, 1000000))
      ->capture_default_str();
  local
      ->add_option("--episode-steps", o.episode_steps,
                   "--job policy: an episode is cut after this many steps")
      ->check(cli::range(1, 1000000))
      ->capture_default_str();
  local
      ->add_option("--checkpoint-every", o.checkpoint_every,
                   "--job policy: iterations between state saves")
      ->check(cli::range(0, 1000000))
      ->capture_default_str();
  local->add_option("--policy-lr", o.lr, "--job policy: the policy's Adam learning rate")
      ->check(cli::range(1e-8, 1e-1))
      ->capture_default_str();
  local->add_flag("--tiny", o.tiny, "--job policy: tiny networks (for tests)");
  local->add_flag("--no-amp", o.no_amp, "--job policy: PPO on the imitation reward alone");
}

Status take_policy_style_weight(const CLI::Option& style, double weight, PolicyLaunchOptions& o,
                                const std::string& command) {
  if (style.count() == 0) return {};
  if (!(weight >= 0 && weight <= 1))
    return fail(command + ": --job policy: --style-weight (AMP's w_S) must be within [0, 1]");
  o.style_weight = weight;
  return {};
}

int run_local_policy(PolicyLaunchOptions o) {
  if (o.actors < 1 || o.iterations < 1)
    return report(Error{"launch: --actors and --iterations must be positive"});
  if (o.resume && o.run.empty())
    return report(Error{"launch: --resume needs the --run to continue"});
  if (!fs::exists(o.corpus))
    return report(
        Error{o.corpus + ": not found (the corpus comes from `dancerl corpus make --out corpus`)"});
  if (o.run.empty()) o.run = stamped_run_id("policy");
  const fs::path dir = fs::path("runs") / o.run;
  const std::string state_path = (dir / "policy.state").string();
  int64_t saved = 0;
  if (o.resume) {
    auto state = control::load_training_state(state_path);
    if (!state) return report(state.error());
    saved = state->iteration;
    if (saved >= o.iterations)
      return report(Error{"launch: run '" + o.run + "' is at iteration " + std::to_string(saved) +
                          " already: pass --iterations above it to go on"});
  } else if (fs::exists(state_path)) {
    return report(Error{state_path + ": exists: pass --resume to continue run '" + o.run +
                        "', or choose another --run"});
  }
  fs::create_directories(dir);
  if (o.db.empty()) o.db = (dir / "metrics.db").string();
  if (o.domain < 0) o.domain = 100 + static_cast<int>(getpid() % 100);
  const std::string domain = std::to_string(o.domain);
  std::signal(SIGINT, on_policy_launch_signal);
  std::signal(SIGTERM, on_policy_launch_signal);
  std::fprintf(stderr,
               "dancerl launch: policy job, run %s, domain %s, %d actors, %d iterations%s; logs in "
               "%s\n",
               o.run.c_str(), domain.c_str(), o.actors, o.iterations,
               o.resume ? (" from iteration " + std::to_string(saved)).c_str() : "", dir.c_str());
  auto participant = bus::Participant::create(
      {.domain = o.domain, .name = "dancerl launch", .security = o.security});
  if (!participant) return report(participant.error());
  auto iterations = bus::Reader<msg::IterationPubSubType>::create(
      *participant, wire::kIterationsTopic, "iteration_reader");
  if (!iterations) return report(iterations.error());
  auto status =
      bus::Reader<msg::StatusPubSubType>::create(*participant, wire::kStatusTopic, "status_reader");
  if (!status) return report(status.error());

  RoleStarter roles{.dir = dir.string(),
                    .secure_dir = o.security.enabled() ? o.security.dir : "",
                    .append = o.resume};
  std::vector<Child>& children = roles.children;
  auto start = [&](const std::string& role, std::vector<std::string> args) {
    return roles.start(role, std::move(args));
  };
  bool ok = start("evaluator", evaluator_args(o.db, domain, o.run, o.corpus, o.eval_every,
                                              o.iterations, o.eval_windows));
  if (ok && !wait_for_evaluator(**status, o.run, 30))
    std::fprintf(stderr,
                 "dancerl launch: the evaluator is not up after 30 s; going on without it\n");
  ok = ok && start("learner", policy_learner_args(o, domain, state_path));
  if (ok) wait_for_learner(**iterations, 30, g_policy_launch_stop);
  for (int i = 0; ok && i < o.actors; ++i)
    ok = start("actor" + std::to_string(i),
               {"actor", "--job", "policy", "--domain", domain, "--run", o.run});
  const auto t0 = Clock::now();
  std::map<uint32_t, uint32_t> learned;  // version -> rollouts, from the learner's records
  auto show = [&](const msg::Iteration& it) {
    print_progress(it, o.iterations, std::chrono::duration<double>(Clock::now() - t0).count());
  };
  int code = ok ? watch_run(children, **iterations, o.run, learned, g_policy_launch_stop, show) : 1;
  code = finish_children(children, code, g_policy_launch_stop);
  // A run that ended as planned made versions saved .. iterations - 1: this launch must have
  // heard the record of each, or the archive's check would have nothing to hold it to.
  std::set<int64_t> scheduled, made;
  if (code == 0 && !g_policy_launch_stop.load()) {
    scheduled = scheduled_evaluations(saved, o.iterations, o.eval_every);
    for (int64_t v = saved; v < o.iterations; ++v) made.insert(v);
  }
  const bool incomplete = !archive_matches(o.db, o.run, learned, scheduled, made);
  if (incomplete && code == 0) code = 1;
  std::printf("run %s: %s, database %s, state %s, %.0f s\n", o.run.c_str(),
              code == 0    ? "done"
              : incomplete ? "ARCHIVE INCOMPLETE"
                           : "FAILED",
              o.db.c_str(), state_path.c_str(),
              std::chrono::duration<double>(Clock::now() - t0).count());
  return code;
}

}  // namespace dancerl::cli
