#include "cli/launch_children.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <thread>

#include "cli/command.hpp"

extern char** environ;

namespace dancerl::cli {

namespace {

// "v3 v4" of a list of versions.
std::string versions_text(const std::vector<int64_t>& versions) {
  std::string out;
  for (size_t i = 0; i < versions.size() && i < 8; ++i)
    out += (i ? " v" : "v") + std::to_string(versions[i]);
  if (versions.size() > 8) out += " ...";
  return out;
}

}  // namespace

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
  for (size_t i = all.size() > static_cast<size_t>(lines) ? all.size() - lines : 0; i < all.size();
       ++i)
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

std::string missing_from_archive(const metrics_store::MetricsStore& store, const std::string& run,
                                 const std::map<uint32_t, uint32_t>& learned,
                                 const std::set<int64_t>& evaluations,
                                 const std::set<int64_t>& made) {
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
  std::vector<int64_t> unheard;  // made, but no record heard: nothing to check them against
  for (const int64_t v : made)
    if (v < 0 || !learned.count(static_cast<uint32_t>(v))) unheard.push_back(v);
  std::string out;
  auto add = [&](const std::string& part) { out += (out.empty() ? "" : ", ") + part; };
  if (!unheard.empty())
    add("no iteration record heard of " + std::to_string(unheard.size()) + " of the " +
        std::to_string(made.size()) + " iterations the learner made (" + versions_text(unheard) +
        ")");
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

bool RoleStarter::start(const std::string& role, std::vector<std::string> args) {
  if (!secure_dir.empty()) args.insert(args.end(), {"--secure", secure_dir});
  auto c = spawn(role, args, dir + "/" + role + ".log", append);
  if (!c) {
    report(c.error());
    return false;
  }
  children.push_back(*c);
  return true;
}

std::vector<std::string> evaluator_args(const std::string& db, const std::string& domain,
                                        const std::string& run, const std::string& corpus,
                                        int eval_every, int last, int windows) {
  return {"evaluator",
          "--db",
          db,
          "--domain",
          domain,
          "--run",
          run,
          "--corpus",
          corpus,
          "--eval-every",
          std::to_string(eval_every),
          "--exit-after-version",
          std::to_string(last),
          "--windows-per-track",
          std::to_string(windows)};
}

std::string stamped_run_id(const std::string& prefix) {
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
  return prefix + "-" + stamp;
}

bool supervise_children(std::vector<Child>& children, bool stopping) {
  bool any_failed = false;
  // The evaluator keeps no state of its own (what it missed comes back with the learner's
  // records): one that dies is said at once and started again.
  Child& evaluator = children.front();
  if (evaluator.running && reap(evaluator, false) && !stopping &&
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
    if (reap(c, false) && c.role != "learner" && c.role != "evaluator" && !stopping &&
        !(WIFEXITED(c.status) && WEXITSTATUS(c.status) == 0)) {
      std::fprintf(stderr, "dancerl launch: %s %s; its log ends:\n%s", c.role.c_str(),
                   describe_exit(c).c_str(), tail(c.log, 5).c_str());
      any_failed = true;
    }
  return any_failed;
}

int watch_run(std::vector<Child>& children, bus::Reader<msg::IterationPubSubType>& iterations,
              const std::string& run, std::map<uint32_t, uint32_t>& learned,
              const std::atomic<bool>& stop,
              const std::function<void(const msg::Iteration&)>& show) {
  Child& learner = children[1];
  while (!stop.load()) {
    iterations.wait(std::chrono::milliseconds(200));
    std::vector<msg::Iteration> its;
    iterations.take(its);
    for (const msg::Iteration& it : its) {
      if (it.run_id() != run) continue;
      learned[it.version()] = it.samples();
      show(it);
    }
    if (supervise_children(children, stop.load())) return 1;
    if (!learner.running) break;
  }
  if (!learner.running && !(WIFEXITED(learner.status) && WEXITSTATUS(learner.status) == 0)) {
    std::fprintf(stderr, "dancerl launch: the %s %s; its log ends:\n%s", learner.args[0].c_str(),
                 describe_exit(learner).c_str(), tail(learner.log, 8).c_str());
    return 1;
  }
  return 0;
}

int finish_children(std::vector<Child>& children, int code, const std::atomic<bool>& stop) {
  // The actors go now; the evaluator finishes the last evaluation (it exits by itself).
  for (Child& c : children)
    if (c.role.rfind("actor", 0) == 0 && c.running) kill(c.pid, SIGTERM);
  if (code != 0 || stop.load())
    for (Child& c : children)
      if (c.running) kill(c.pid, SIGTERM);
  Child& evaluator = children.front();
  for (int i = 0; i < 6000 && !reap(evaluator, false); ++i) {
    if (stop.load()) kill(evaluator.pid, SIGTERM);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (evaluator.running) kill(evaluator.pid, SIGTERM);
  // Every process gets 10 s to stop after SIGTERM; one that hangs is killed, so the
  // launcher itself never hangs.
  for (Child& c : children) {
    for (int i = 0; i < 100 && !reap(c, false); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (c.running) {
      std::fprintf(stderr, "dancerl launch: the %s did not stop; killing it\n", c.role.c_str());
      kill(c.pid, SIGKILL);
      reap(c, true);
    }
  }
  if (!(WIFEXITED(evaluator.status) && WEXITSTATUS(evaluator.status) == 0) && !stop.load()) {
    std::fprintf(stderr, "dancerl launch: the evaluator %s; its log ends:\n%s",
                 describe_exit(evaluator).c_str(), tail(evaluator.log, 5).c_str());
    if (code == 0) code = 1;
  }
  return code;
}

bool archive_matches(const std::string& db, const std::string& run,
                     const std::map<uint32_t, uint32_t>& learned,
                     const std::set<int64_t>& scheduled, const std::set<int64_t>& made) {
  bool incomplete = false;
  auto store = metrics_store::MetricsStore::open(db, {.read_only = true});
  if (!store) {
    if (!learned.empty() || !made.empty())
      std::fprintf(stderr,
                   "dancerl: error: %s: the archive does not match the learner's records: cannot "
                   "read it: %s\n",
                   db.c_str(), store.error().message.c_str());
    incomplete = !learned.empty() || !made.empty();
  } else {
    print_table(*store, run);
    if (const std::string missing = missing_from_archive(*store, run, learned, scheduled, made);
        !missing.empty()) {
      std::fprintf(stderr,
                   "dancerl: error: %s: the archive does not match the learner's records: %s\n",
                   db.c_str(), missing.c_str());
      incomplete = true;
    }
  }
  return !incomplete;
}

bool wait_for_learner(const bus::Reader<msg::IterationPubSubType>& iterations, double seconds,
                      const std::atomic<bool>& stop) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (iterations.matched() < 1 && !stop.load() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (iterations.matched() >= 1) return true;
  if (!stop.load())
    std::fprintf(stderr,
                 "dancerl launch: this launch does not hear the learner after %g s; starting the "
                 "actors anyway (its progress lines may be missing)\n",
                 seconds);
  return false;
}

}  // namespace dancerl::cli
