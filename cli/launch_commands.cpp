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
#include "storage/metrics/store.hpp"

extern char** environ;

namespace dancerl::cli {
namespace {

// How long the learner holds its first version (0, or the saved one on --resume) for the
// evaluator (whose start-up loads the SQLite store and the corpus's held-out windows) before
// it goes on without it.
constexpr const char* kEvaluatorWaitS = "30";

struct LaunchOptions {
  int actors = 2;
  int iterations = 20;  // versions in all: with --resume, the saved ones count
  bool resume = false;
  std::string base = "models/base-small.ckpt";
  std::string corpus = "corpus";
  std::string run;
  std::string db;
  int domain = -1;  // -1: derived from the process id (runs on one machine do not mix)
  int samples_per_iter = 16;
  int samples_per_track = 4;
  double lr = 1e-5;
  double alpha = 1, beta = 1;  // weights of the imitation and anti-freezing advantages
  double contact_weight = 0;   // learner::LearnerOptions::contact_weight
  double magnitude_weight = 0; // learner::LearnerOptions::magnitude_weight
  double fgd_weight = 0;       // learner::LearnerOptions::fgd_weight
  std::string anti_freezing = "r_anti";  // learner::LearnerOptions::anti_freezing
  std::string imitation = "r_imit";      // learner::LearnerOptions::imitation
  bool shuffle_advantages = false;       // learner::LearnerOptions::shuffle_advantages
  bool rank_advantages = false;          // learner::LearnerOptions::rank_advantages
  int skip_final_steps = 0;              // learner::LearnerOptions::skip_final_steps
  uint64_t seed = 1;                     // learner::LearnerOptions::seed (tasks, windows, sampling seeds)
  int eval_every = 5;
  int eval_windows = 4;  // held-out windows per test track in each evaluation
  int actor_threads = 1;
  int learner_threads = 2;
  int ddim_steps = 50;
  // --imitator FILE: the evaluator and every actor score with this policy file instead of
  // the PD tracker (empty: the PD tracker).
  std::string imitator;
  // --fgd-guidance W, --hold-contacts: the actors and the evaluator sample with them.
  double fgd_guidance = 0;
  bool hold_contacts = false;
  // --secure DIR: every role gets it and uses its own identity there; this process is "launch".
  bus::SecurityOptions security{.identity = "launch"};
};

std::atomic<bool> g_launch_stop{false};
extern "C" void on_launch_signal(int) { g_launch_stop.store(true); }

struct Child {
  std::string role;
  pid_t pid = -1;
  std::string log;
  int status = 0;
  bool running = false;
  std::vector<std::string> args;  // to start it again
  int restarts = 0;
};

// `append`: the log goes on after what an earlier run of the role wrote (--resume).
Result<Child> spawn(const std::string& role, const std::vector<std::string>& args,
                    const std::string& log, bool append) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(),
                                   O_WRONLY | O_CREAT | (append ? O_APPEND : O_TRUNC), 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<std::string> all = {"dancerl"};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, "/proc/self/exe", &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return fail("launch: cannot start the " + role + ": " + std::strerror(rc));
  return Child{role, pid, log, 0, true, args, 0};
}

bool reap(Child& c, bool block) {
  if (!c.running) return true;
  int status = 0;
  const pid_t r = waitpid(c.pid, &status, block ? 0 : WNOHANG);
  if (r == c.pid) {
    c.running = false;
    c.status = status;
    return true;
  }
  return false;
}

std::string tail(const std::string& path, int lines) {
  std::ifstream in(path);
  std::vector<std::string> all;
  for (std::string line; std::getline(in, line);) all.push_back(line);
  std::string out;
  for (size_t i = all.size() > static_cast<size_t>(lines) ? all.size() - lines : 0; i < all.size(); ++i)
    out += "  " + all[i] + "\n";
  return out;
}

std::string describe_exit(const Child& c) {
  if (WIFEXITED(c.status)) return "exited with " + std::to_string(WEXITSTATUS(c.status));
  if (WIFSIGNALED(c.status)) return std::string("killed by ") + strsignal(WTERMSIG(c.status));
  return "ended";
}

void print_table(const metrics_store::MetricsStore& store, const std::string& run) {
  const auto evals = store.evaluations(run);
  if (!evals || evals->empty()) {
    std::printf("no evaluation was archived\n");
    return;
  }
  const metrics_store::EvaluationRecord& first = evals->front();
  const metrics_store::EvaluationRecord& last = evals->back();
  std::printf("\nheld-out evaluation (%lld samples): version %lld vs version %lld\n",
              static_cast<long long>(last.samples), static_cast<long long>(first.version),
              static_cast<long long>(last.version));
  std::printf("%-22s %12s %12s %9s\n", "metric", ("v" + std::to_string(first.version)).c_str(),
              ("v" + std::to_string(last.version)).c_str(), "change");
  for (const auto& [name, v0] : first.metrics) {
    double v1 = std::nan("");
    for (const auto& [n, v] : last.metrics)
      if (n == name) v1 = v;
    const double change = v0 != 0 ? 100.0 * (v1 - v0) / std::abs(v0) : std::nan("");
    std::printf("%-22s %12.5g %12.5g %8.1f%%\n", name.c_str(), v0, v1, change);
  }
}

// "v3 v4" of a list of versions.
std::string versions_text(const std::vector<int64_t>& versions) {
  std::string out;
  for (size_t i = 0; i < versions.size() && i < 8; ++i)
    out += (i ? " v" : "v") + std::to_string(versions[i]);
  if (versions.size() > 8) out += " ...";
  return out;
}

// What the archive lacks of what the learner reported (its iteration records: version ->
// samples used) and of the evaluations scheduled; "" when it holds all of it, once.
std::string missing_from_archive(const metrics_store::MetricsStore& store, const std::string& run,
                                 const std::map<uint32_t, uint32_t>& learned,
                                 const std::set<int64_t>& evaluations) {
  const auto iterations = store.iterations(run);
  const auto samples = store.samples(run);
  const auto evals = store.evaluations(run);
  if (!iterations || !samples || !evals)
    return "cannot read it: " + (!iterations ? iterations.error()
                                 : !samples  ? samples.error()
                                             : evals.error())
                                    .message;
  std::set<int64_t> have_iterations, have_evals;
  for (const auto& it : *iterations) have_iterations.insert(it.version);
  for (const auto& ev : *evals) have_evals.insert(ev.version);
  std::map<int64_t, std::set<int64_t>> tasks;  // version -> tasks archived
  for (const auto& sample : *samples) tasks[sample.version].insert(sample.task_id);
  std::vector<int64_t> lost_iterations, lost_evals;
  int64_t expected = 0, lacking = 0, archived = 0;
  for (const auto& [version, n] : learned) {
    if (!have_iterations.count(version)) lost_iterations.push_back(version);
    expected += n;
    const int64_t got = tasks.count(version) ? static_cast<int64_t>(tasks.at(version).size()) : 0;
    lacking += std::max<int64_t>(0, n - got);
    archived += got;
  }
  for (const int64_t v : evaluations)
    if (!have_evals.count(v)) lost_evals.push_back(v);
  int64_t extra = 0;  // rows beyond one per task of the versions the learner reported
  for (const auto& sample : *samples)
    if (learned.count(static_cast<uint32_t>(sample.version))) ++extra;
  extra -= archived;
  std::string out;
  auto add = [&](const std::string& part) { out += (out.empty() ? "" : ", ") + part; };
  if (!lost_iterations.empty())
    add("missing " + std::to_string(lost_iterations.size()) + " of " +
        std::to_string(learned.size()) + " iterations (" + versions_text(lost_iterations) + ")");
  if (lacking > 0)
    add("missing " + std::to_string(lacking) + " of " + std::to_string(expected) + " samples");
  if (!lost_evals.empty())
    add("missing " + std::to_string(lost_evals.size()) + " of " +
        std::to_string(evaluations.size()) + " evaluations (" + versions_text(lost_evals) + ")");
  if (extra > 0) add(std::to_string(extra) + " sample rows beyond one per task");
  return out;
}

int run_local(LaunchOptions o) {
  if (o.actors < 1 || o.iterations < 1) return report(Error{"launch: --actors and --iterations must be positive"});
  if (o.resume && o.run.empty()) return report(Error{"launch: --resume needs the --run to continue"});
  if (auto ok = learner::check_skip_final_steps(o.skip_final_steps, o.ddim_steps); !ok)
    return report(Error{"launch: " + ok.error().message});
  std::vector<std::string> needed;
  if (!o.resume) needed.push_back(o.base);  // a resumed learner starts from its state file
  needed.push_back(o.corpus);
  if (auto ok = diffusion::check_foot_guidance({.weight = o.fgd_guidance}); !ok)
    return report(Error{"launch: " + ok.error().message});
  if (!o.imitator.empty()) {  // a file that does not fit is refused before any process starts
    auto imitator = policy::PolicyImitator::load(
        o.imitator, motion::make_skeleton(physics::ScoreConfig{}.height_m));
    if (!imitator) return report(imitator.error());
  }
  for (const std::string& path : needed)
    if (!std::filesystem::exists(path))
      return report(Error{path + ": not found (the base model comes from `dancerl pretrain`, the corpus "
                                 "from `dancerl corpus make --out corpus`)"});
  if (o.run.empty()) {
    char stamp[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
    o.run = std::string("local-") + stamp;
  }
  const std::filesystem::path dir = std::filesystem::path("runs") / o.run;
  const std::string state_path = (dir / "learner.state").string();
  // A resumed run goes on from the saved version to --iterations versions in all.
  uint32_t saved_version = 0;
  if (o.resume) {
    if (!std::filesystem::exists(state_path))
      return report(Error{state_path + ": not found: run '" + o.run + "' has no saved learner state to resume"});
    auto state = learner::load_rl_state(state_path);
    if (!state) return report(state.error());
    saved_version = state->version;
    if (saved_version >= static_cast<uint32_t>(o.iterations))
      return report(Error{"launch: run '" + o.run + "' is at version " + std::to_string(saved_version) +
                          " already: pass --iterations above it to go on"});
  }
  std::filesystem::create_directories(dir);
  if (o.db.empty()) o.db = (dir / "metrics.db").string();
  if (o.domain < 0) o.domain = 100 + static_cast<int>(getpid() % 100);
  const std::string domain = std::to_string(o.domain);
  std::signal(SIGINT, on_launch_signal);
  std::signal(SIGTERM, on_launch_signal);

  const std::string resumed = o.resume ? " from version " + std::to_string(saved_version) : "";
  std::fprintf(stderr, "dancerl launch: run %s, domain %s, %d actors, %d iterations%s; logs in %s\n",
               o.run.c_str(), domain.c_str(), o.actors, o.iterations, resumed.c_str(), dir.c_str());
  auto participant = bus::Participant::create({.domain = o.domain, .name = "dancerl launch", .security = o.security});
  if (!participant) return report(participant.error());
  auto iterations = bus::Reader<msg::IterationPubSubType>::create(*participant, wire::kIterationsTopic, "iteration_reader");
  if (!iterations) return report(iterations.error());

  std::vector<Child> children;
  auto start = [&](const std::string& role, std::vector<std::string> args) -> bool {
    if (o.security.enabled()) args.insert(args.end(), {"--secure", o.security.dir});
    auto c = spawn(role, args, (dir / (role + ".log")).string(), o.resume);
    if (!c) {
      report(c.error());
      return false;
    }
    children.push_back(*c);
    return true;
  };
  std::vector<std::string> evaluator_args = {"evaluator", "--db", o.db, "--domain", domain, "--run", o.run, "--corpus",
                                             o.corpus, "--eval-every", std::to_string(o.eval_every),
                                             "--exit-after-version", std::to_string(o.iterations),
                                             "--windows-per-track", std::to_string(o.eval_windows)};
  // The evaluator and the actors score with the same imitator and sample with the same guidance.
  std::vector<std::string> imitator_args =
      o.imitator.empty() ? std::vector<std::string>{} : std::vector<std::string>{"--imitator", o.imitator};
  if (o.fgd_guidance != 0) imitator_args.insert(imitator_args.end(), {"--fgd-guidance", shortest_number(o.fgd_guidance)});
  if (o.hold_contacts) imitator_args.push_back("--hold-contacts");
  evaluator_args.insert(evaluator_args.end(), imitator_args.begin(), imitator_args.end());
  bool ok = start("evaluator", evaluator_args);
  std::vector<std::string> learner_args = {"learner", "--run", o.run, "--corpus", o.corpus,
                                           "--domain", domain, "--state", state_path,
                                           "--samples-per-iter", std::to_string(o.samples_per_iter),
                                           "--samples-per-track", std::to_string(o.samples_per_track),
                                           "--lr", shortest_number(o.lr), "--alpha", shortest_number(o.alpha),
                                           "--beta", shortest_number(o.beta), "--contact-weight", shortest_number(o.contact_weight),
                                           "--magnitude-weight", shortest_number(o.magnitude_weight),
                                           "--fgd-weight", shortest_number(o.fgd_weight),
                                           "--anti-freezing", o.anti_freezing,
                                           "--imitation", o.imitation, "--seed", std::to_string(o.seed),
                                           "--iterations", std::to_string(o.iterations - static_cast<int>(saved_version)),
                                           "--threads", std::to_string(o.learner_threads),
                                           "--ddim-steps", std::to_string(o.ddim_steps),
                                           "--skip-final-steps", std::to_string(o.skip_final_steps),
                                           "--wait-for-evaluator", kEvaluatorWaitS};
  if (o.resume)
    learner_args.push_back("--resume");
  else
    learner_args.insert(learner_args.end(), {"--base", o.base});
  if (o.shuffle_advantages) learner_args.push_back("--shuffle-advantages");
  if (o.rank_advantages) learner_args.push_back("--rank-advantages");
  ok = ok && start("learner", learner_args);
  for (int i = 0; ok && i < o.actors; ++i) {
    std::vector<std::string> actor_args = {
        "actor", "--domain", domain, "--run", o.run, "--threads", std::to_string(o.actor_threads)};
    actor_args.insert(actor_args.end(), imitator_args.begin(), imitator_args.end());
    ok = start("actor" + std::to_string(i), actor_args);
  }
  auto stop_all = [&](int sig) {
    for (Child& c : children)
      if (c.running) kill(c.pid, sig);
  };
  int code = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::map<uint32_t, uint32_t> learned;  // version -> samples, from the learner's records
  if (ok) {
    Child* learner = &children[1];
    while (!g_launch_stop.load()) {
      (*iterations)->wait(std::chrono::milliseconds(200));
      std::vector<msg::Iteration> its;
      (*iterations)->take(its);
      for (const msg::Iteration& it : its) {
        if (it.run_id() != o.run) continue;
        learned[it.version()] = it.samples();
        std::map<std::string, double> m;
        for (const msg::NamedValue& v : it.metrics()) m[v.name()] = v.value();
        uint64_t dropped = 0;
        for (const msg::Count& c : it.dropped()) dropped += c.value();
        std::printf("iteration %u/%d: %u samples, r_imit %.4f, r_anti %.4f, penetration %.3g, fgd %.3g, |g| %.3g%s, "
                    "wait %.1f s, update %.1f s, %llu dropped, %.0f s elapsed\n",
                    it.version() + 1, o.iterations, it.samples(), m["mean_r_imit"], m["mean_r_anti"],
                    m["mean_penetration_rate"], m["mean_fgd"], m["grad_norm"], it.skipped() ? " SKIPPED" : "",
                    m["wait_s"], m["gradient_s"], static_cast<unsigned long long>(dropped),
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        std::fflush(stdout);
      }
      bool any_failed = false;
      // The evaluator keeps no state of its own (what it missed comes back with the learner's
      // records): one that dies is said at once and started again.
      Child& evaluator = children.front();
      if (evaluator.running && reap(evaluator, false) && !g_launch_stop.load() &&
          !(WIFEXITED(evaluator.status) && WEXITSTATUS(evaluator.status) == 0)) {
        std::fprintf(stderr, "dancerl launch: the evaluator %s; its log ends:\n%s",
                     describe_exit(evaluator).c_str(), tail(evaluator.log, 5).c_str());
        if (evaluator.restarts < 5) {
          std::fprintf(stderr, "dancerl launch: starting the evaluator again\n");
          const int restarts = evaluator.restarts + 1;
          auto again = spawn(evaluator.role, evaluator.args, evaluator.log, /*append=*/true);
          if (again) {
            evaluator = *again;
            evaluator.restarts = restarts;
          } else {
            report(again.error());
          }
        }
      }
      for (Child& c : children)
        if (reap(c, false) && c.role != "learner" && c.role != "evaluator" && !g_launch_stop.load() &&
            !(WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0)) {
          std::fprintf(stderr, "dancerl launch: %s %s; its log ends:\n%s", c.role.c_str(),
                       describe_exit(c).c_str(), tail(c.log, 5).c_str());
          any_failed = true;
        }
      if (any_failed) {
        code = 1;
        break;
      }
      if (!learner->running) break;
    }
    if (!learner->running && !(WIFEXITED(learner->status) && WEXITSTATUS(learner->status) == 0)) {
      std::fprintf(stderr, "dancerl launch: the learner %s; its log ends:\n%s", describe_exit(*learner).c_str(),
                   tail(learner->log, 8).c_str());
      code = 1;
    }
  } else {
    code = 1;
  }
  // The actors go now; the evaluator finishes the last evaluation (it exits by itself).
  for (Child& c : children)
    if (c.role.rfind("actor", 0) == 0 && c.running) kill(c.pid, SIGTERM);
  if (code != 0 || g_launch_stop.load()) stop_all(SIGTERM);
  Child& evaluator = children.front();
  for (int i = 0; i < 6000 && !reap(evaluator, false); ++i) {
    if (g_launch_stop.load()) kill(evaluator.pid, SIGTERM);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (evaluator.running) kill(evaluator.pid, SIGTERM);
  // Every process gets 10 s to stop after SIGTERM; one that hangs is killed, so the
  // launcher itself never hangs.
  for (Child& c : children) {
    for (int i = 0; i < 100 && !reap(c, false); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (c.running) {
      std::fprintf(stderr, "dancerl launch: the %s did not stop; killing it\n", c.role.c_str());
      kill(c.pid, SIGKILL);
      reap(c, true);
    }
  }
  if (!(WIFEXITED(evaluator.status) && WEXITSTATUS(evaluator.status) == 0) &&
      !g_launch_stop.load()) {
    std::fprintf(stderr, "dancerl launch: the evaluator %s; its log ends:\n%s",
                 describe_exit(evaluator).c_str(), tail(evaluator.log, 5).c_str());
    if (code == 0) code = 1;
  }
  // The archive against what the learner reported: every iteration, each of its samples
  // once, every evaluation scheduled (version 0 or the resumed one when due, every
  // --eval-every, the last).
  std::set<int64_t> scheduled;
  if (code == 0 && !g_launch_stop.load()) {
    for (int64_t v = saved_version; v <= o.iterations; ++v)
      if ((o.eval_every > 0 && v % o.eval_every == 0) || v == o.iterations) scheduled.insert(v);
  }
  bool incomplete = false;
  auto store = metrics_store::MetricsStore::open(o.db, {.read_only = true});
  if (!store) {
    if (!learned.empty())
      std::fprintf(stderr,
                   "dancerl: error: %s: the archive does not match the learner's records: cannot "
                   "read it: %s\n",
                   o.db.c_str(), store.error().message.c_str());
    incomplete = !learned.empty();
  } else {
    print_table(*store, o.run);
    if (const std::string missing = missing_from_archive(*store, o.run, learned, scheduled);
        !missing.empty()) {
      std::fprintf(stderr,
                   "dancerl: error: %s: the archive does not match the learner's records: %s\n",
                   o.db.c_str(), missing.c_str());
      incomplete = true;
    }
  }
  if (incomplete && code == 0) code = 1;
  std::printf("run %s: %s, database %s, %.0f s\n", o.run.c_str(),
              code == 0    ? "done"
              : incomplete ? "ARCHIVE INCOMPLETE"
                           : "FAILED",
              o.db.c_str(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return code;
}

}  // namespace

void add_launch_cluster_command(CLI::App* launch);  // cli/launch_cluster_commands.cpp
void add_launch_slurm_command(CLI::App* launch);    // cli/launch_slurm_commands.cpp

void add_launch_commands(CLI::App& app) {
  CLI::App* launch = app.add_subcommand("launch", "Start the whole system");
  launch->require_subcommand(1);
  auto o = std::make_shared<LaunchOptions>();
  CLI::App* local = launch->add_subcommand(
      "local", "Evaluator, learner and N actors on this machine; a table of the held-out "
               "evaluation at version 0 against the last version at the end");
  local->add_option("--actors", o->actors, "Actor processes")->capture_default_str();
  local->add_option("--iterations", o->iterations, "Policy-gradient iterations (with --resume: in all, the saved ones included)")->capture_default_str();
  local->add_flag("--resume", o->resume,
                  "Continue --run from runs/RUN/learner.state (give its --db and learner options again)");
  local->add_option("--base", o->base, "Base model (dancerl pretrain)")->capture_default_str();
  local->add_option("--corpus", o->corpus, "Corpus folder")->capture_default_str();
  local->add_option("--run", o->run, "Run id (default local-<date>-<time>)");
  local->add_option("--db", o->db, "Metrics database (default runs/RUN/metrics.db)");
  local->add_option("--domain", o->domain, "DDS domain (default 100 + pid % 100)");
  local->add_option("--samples-per-iter", o->samples_per_iter, "Trajectories per update")->capture_default_str();
  local->add_option("--samples-per-track", o->samples_per_track, "Samples of each track per iteration")->capture_default_str();
  local->add_option("--lr", o->lr, "Learner's learning rate")->capture_default_str();
  local->add_option("--alpha", o->alpha, "Weight of the imitation advantage")->capture_default_str();
  local->add_option("--beta", o->beta, "Weight of the anti-freezing advantage (0: none)")->capture_default_str();
  local->add_option("--contact-weight", o->contact_weight,
                    "The learner's weight of a third advantage beyond the paper, from minus the simulation's "
                    "self-contact force (0: the paper's method)")
      ->capture_default_str();
  local->add_option("--magnitude-weight", o->magnitude_weight,
                    "The learner's weight of a further anti-freezing advantage beyond the paper, from the "
                    "magnitude of motion (beside --anti-freezing's; 0: the paper's method)")
      ->capture_default_str();
  local->add_option("--fgd-weight", o->fgd_weight, "Weight gamma of the learner's FGD advantage (0: the paper's eq. 4)")
      ->capture_default_str();
  local->add_option("--anti-freezing", o->anti_freezing,
                    "The learner's anti-freezing reward: r_anti (eq. 6), r_anti_velocity or magnitude")
      ->check(CLI::IsMember(learner::anti_freezing_sources()))
      ->capture_default_str();
  local->add_option("--imitation", o->imitation,
                    "The learner's imitation reward: r_imit (eq. 5) or, for experiments, penetration or self_contact")
      ->check(CLI::IsMember(learner::imitation_sources()))
      ->capture_default_str();
  local->add_option("--seed", o->seed, "The learner's seed: which windows and sampling seeds each iteration draws "
                                      "(another seed repeats a run with other draws)")
      ->capture_default_str();
  local->add_flag("--shuffle-advantages", o->shuffle_advantages,
                  "The learner permutes the advantages within each track (a diagnostic null run)");
  local->add_flag("--rank-advantages", o->rank_advantages,
                  "The learner normalizes the ranks of each track's rewards instead of the rewards (beyond the paper)");
  local->add_option("--skip-final-steps", o->skip_final_steps,
                    "The learner's gradient leaves out each chain's last K denoising steps, mostly noise "
                    "(beyond the paper; 0: every step)")
      ->capture_default_str();
  local->add_option("--eval-every", o->eval_every, "Versions between held-out evaluations")->capture_default_str();
  local->add_option("--eval-windows", o->eval_windows, "Held-out windows per test track in an evaluation")->capture_default_str();
  local->add_option("--actor-threads", o->actor_threads, "Threads per actor")->check(CLI::Range(1, cli::kMaxThreads))->capture_default_str();
  local->add_option("--learner-threads", o->learner_threads, "Learner threads")->check(CLI::Range(1, cli::kMaxThreads))->capture_default_str();
  local->add_option("--ddim-steps", o->ddim_steps, "DDIM steps")->capture_default_str();
  local->add_option("--fgd-guidance", o->fgd_guidance,
                    "Foot-ground guidance weight of the actors' and the evaluator's sampling (0: off)")
      ->capture_default_str();
  local->add_flag("--hold-contacts", o->hold_contacts,
                  "The actors and the evaluator hold feet still while their predicted contact lasts");
  local->add_option("--imitator", o->imitator,
                    "A policy file (dancerl policy train): the actors and the evaluator score with it instead of the PD tracker");
  local->add_option("--secure", o->security.dir,
                    "DDS-Security for every role: the folder made by deploy/security/make-certs.sh");
  on_run(local, [o] { return run_local(*o); });
  add_launch_cluster_command(launch);
  add_launch_slurm_command(launch);
}

}  // namespace dancerl::cli
