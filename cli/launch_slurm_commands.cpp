// `dancerl launch slurm [--job policy] [--nodes N] [--actors-per-node K] [--time T]
// [--partition P] [--dry-run] [--secure DIR] ...`: one fine-tuning run, or one run of the
// imitation policy's training (--job policy), as one Slurm batch job. Writes the job's script
// to RUN_DIR/job.sbatch (#SBATCH lines and settings from the options, then the body of
// cli/launch_slurm_script.hpp; cli/launch_slurm_script.cpp) and submits it with sbatch;
// --dry-run prints it instead. Every option is checked before anything is written or submitted, the
// partition against `scontrol show partition` and `sinfo`. deploy/slurm/README.md describes the
// job.

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "cli/launch_slurm.hpp"
#include "cli/shell.hpp"
#include "core/common/number.hpp"
#include "core/control/training_state.hpp"
#include "core/policy/trainer.hpp"
#include "idl/bus/security.hpp"
#include "learner/iteration.hpp"
#include "learner/learner.hpp"
#include "learner/rl_state.hpp"
#include "learner/style_prior.hpp"
#include "storage/metrics_store/store.hpp"

extern char** environ;

namespace dancerl::cli {

ProgramOutput run_program(const std::vector<std::string>& argv) {
  ProgramOutput result;
  int fds[2];
  if (argv.empty() || pipe(fds) != 0) return result;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 1);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> copy = argv;
  std::vector<char*> args;
  for (std::string& a : copy) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (rc == 0) {
    char buf[4096];
    for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) != 0;) {
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) break;
      result.out.append(buf, static_cast<size_t>(n));
    }
  }
  close(fds[0]);
  if (rc != 0) return result;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

namespace {

namespace fs = std::filesystem;

// What a job without a measured iteration assumes one takes (--iteration-seconds).
constexpr double kDefaultIterationS = 60;

// Seconds of a Slurm time limit: MINUTES, MINUTES:SECONDS, HOURS:MINUTES:SECONDS, DAYS-HOURS,
// DAYS-HOURS:MINUTES or DAYS-HOURS:MINUTES:SECONDS (sbatch(1), --time).
std::optional<long> slurm_seconds(const std::string& t) {
  const size_t dash = t.find('-');
  const bool has_days = dash != std::string::npos;
  if (has_days && t.find(':') < dash) return std::nullopt;  // the days come first
  std::vector<long> parts;                                  // the days first, when given
  std::string part;
  for (size_t i = 0; i <= t.size(); ++i) {
    const bool end = i == t.size();
    if (!end && t[i] >= '0' && t[i] <= '9') {
      part += t[i];
      continue;
    }
    if (part.empty() || part.size() > 9 || (!end && t[i] != ':' && t[i] != '-') ||
        (!end && t[i] == '-' && i != dash))
      return std::nullopt;
    parts.push_back(std::stol(part));
    part.clear();
  }
  if (t.find('-', has_days ? dash + 1 : 0) != std::string::npos ||
      parts.size() > (has_days ? 4u : 3u))
    return std::nullopt;
  if (has_days) {  // D-H, D-H:M, D-H:M:S
    parts.resize(4, 0);
    return ((parts[0] * 24 + parts[1]) * 60 + parts[2]) * 60 + parts[3];
  }
  if (parts.size() == 1) return parts[0] * 60;             // M
  if (parts.size() == 2) return parts[0] * 60 + parts[1];  // M:S
  return (parts[0] * 60 + parts[1]) * 60 + parts[2];       // H:M:S
}

// "KEY=VALUE KEY=VALUE ..." (scontrol -o) as a map.
std::map<std::string, std::string> key_values(const std::string& line) {
  std::map<std::string, std::string> out;
  std::istringstream in(line);
  for (std::string word; in >> word;)
    if (const size_t eq = word.find('='); eq != std::string::npos)
      out[word.substr(0, eq)] = word.substr(eq + 1);
  return out;
}

std::string first_line(const std::string& s) {
  std::string line = s.substr(0, s.find('\n'));
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
  return line;
}

struct Partition {
  std::string name;
  std::optional<long> max_time_s;  // nullopt: UNLIMITED
  int nodes = 0;
  int cpus_per_node = 0;  // the fewest of its nodes
};

// The partition `name` ("": the default one) as scontrol and sinfo describe it; nullopt with
// `unreachable` set when there is no Slurm to ask (no scontrol, or no controller answers).
Result<std::optional<Partition>> query_partition(const std::string& name,
                                                 std::string& unreachable) {
  std::vector<std::string> argv = {"scontrol", "-o", "show", "partition"};
  if (!name.empty()) argv.push_back(name);
  const ProgramOutput shown = run_program(argv);
  if (shown.exit_code < 0) {
    unreachable = "cannot run scontrol (is this a Slurm login node?)";
    return std::nullopt;
  }
  if (shown.exit_code != 0 && shown.out.find(" not found") == std::string::npos) {
    unreachable = first_line(shown.out);
    return std::nullopt;
  }
  if (shown.exit_code != 0 || shown.out.find("PartitionName=") == std::string::npos) {
    const ProgramOutput all = run_program({"sinfo", "-h", "-o", "%R"});
    std::string known;
    std::istringstream lines(all.out);
    for (std::string p; std::getline(lines, p);)
      if (!p.empty()) known += (known.empty() ? "" : ", ") + p;
    return fail(
        "launch slurm: no partition '" + name + "' on this cluster (" +
        (all.exit_code == 0 && !known.empty() ? "partitions: " + known : first_line(shown.out)) +
        ")");
  }
  std::istringstream lines(shown.out);
  std::map<std::string, std::string> kv;
  for (std::string line; std::getline(lines, line);) {
    auto this_one = key_values(line);
    if (!name.empty() || this_one["Default"] == "YES") {
      kv = std::move(this_one);
      break;
    }
  }
  if (kv.empty())
    return fail("launch slurm: the cluster has no default partition: pass --partition");
  Partition p;
  p.name = kv["PartitionName"];
  if (kv["MaxTime"] != "UNLIMITED") p.max_time_s = slurm_seconds(kv["MaxTime"]);
  p.nodes = std::atoi(kv["TotalNodes"].c_str());
  // %c: CPUs per node, "2" or "2+" when the nodes differ (then the fewest).
  const ProgramOutput cpus = run_program({"sinfo", "-h", "-p", p.name, "-o", "%c"});
  p.cpus_per_node = cpus.exit_code == 0 ? std::atoi(cpus.out.c_str()) : 0;
  return std::optional<Partition>(p);
}

// The mean seconds of the run's archived iterations (waiting for samples, the gradient step,
// publishing; a policy iteration's wall time), or nullopt when it has none.
std::optional<double> measured_iteration_s(const std::string& db, const std::string& run) {
  if (!fs::exists(db)) return std::nullopt;
  auto store = metrics_store::MetricsStore::open(db, {.read_only = true});
  if (!store) return std::nullopt;
  auto rows = store->iterations(run);
  if (!rows || rows->empty()) return std::nullopt;
  double sum = 0;
  for (const auto& it : *rows)
    for (const auto& [name, value] : it.metrics)
      if ((name == "wait_s" || name == "gradient_s" || name == "publish_s" || name == "wall_s") &&
          std::isfinite(value))
        sum += value;
  return sum / static_cast<double>(rows->size());
}

// A domain of the run's own (0..232) from its id: runs do not share one by chance.
int domain_of(const std::string& run) {
  uint64_t h = 1469598103934665603ULL;  // FNV-1a
  for (unsigned char c : run) h = (h ^ c) * 1099511628211ULL;
  return static_cast<int>(h % 233);
}

std::string absolute(const std::string& path) {
  return fs::absolute(path).lexically_normal().string();
}

// The run id and version of a saved learner state (`policy`: the policy learner's).
struct SavedRun {
  std::string run_id;
  int64_t version = 0;
};
Result<SavedRun> saved_run(const std::string& path, bool policy) {
  if (policy) {
    auto state = control::load_training_state(path);
    if (!state) return std::unexpected(state.error());
    return SavedRun{policy::run_info_from_bytes(state->extra).run_id, state->iteration};
  }
  auto state = learner::load_rl_state(path);
  if (!state) return std::unexpected(state.error());
  return SavedRun{state->run_id, static_cast<int64_t>(state->version)};
}

// Checks every option and fills in the defaults; the first problem as one line.
Result<Job> plan_job(SlurmOptions o) {
  if (o.nodes < 1)
    return fail("launch slurm: --nodes must be at least 1, not " + std::to_string(o.nodes));
  if (o.actors_per_node == 0 || o.actors_per_node < -1)
    return fail(
        "launch slurm: --actors-per-node must be at least 1 (a job without actors "
        "makes no samples)");
  if (o.iterations < 1 || o.samples_per_iter < 1 || o.samples_per_track < 1 || o.ddim_steps < 1 ||
      o.learner_threads < 1 || o.actor_threads < 1 || o.eval_windows < 1 || o.eval_every < 0)
    return fail(
        "launch slurm: --iterations, --samples-per-iter, --samples-per-track, --ddim-steps, "
        "the threads and --eval-windows must be positive (--eval-every not negative)");
  if (!o.is_policy()) {
    // What the learner would refuse on the node, refused here before anything is submitted.
    learner::LearnerOptions l;
    l.run = "planned";  // the run id is checked below
    l.samples_per_iter = o.samples_per_iter;
    l.samples_per_track = o.samples_per_track;
    l.ddim_steps = o.ddim_steps;
    l.learning_rate = o.lr;
    l.style_weight = o.style_weight;
    l.style_prior = o.style_prior;
    l.threads = o.learner_threads;
    if (auto ok = learner::check_learner_options(l); !ok)
      return fail("launch slurm: " + ok.error().message);
  }
  if (o.warning_s < 1 || o.warning_s > 65535)
    return fail("launch slurm: --warning must be 1..65535 seconds (sbatch --signal), not " +
                std::to_string(o.warning_s));
  if (o.discovery_port < 0 || o.discovery_port > 65535)
    return fail("launch slurm: --discovery-port must be 1..65535 (0: from the job id)");
  if (o.domain < -1 || o.domain > 232) return fail("launch slurm: --domain must be 0..232");
  const auto time_s = slurm_seconds(o.time);
  if (!time_s || *time_s <= 0)
    return fail("launch slurm: --time '" + o.time +
                "' is not a Slurm time limit (MINUTES, MINUTES:SECONDS, HOURS:MINUTES:SECONDS, "
                "DAYS-HOURS[:MINUTES[:SECONDS]])");
  if (o.run.empty()) {
    char stamp[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
    o.run = std::string("slurm-") + stamp;
  }
  if (o.run.find_first_not_of(
          "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-") !=
          std::string::npos ||
      o.run.front() == '-' || o.run.front() == '.')
    return fail("launch slurm: the run id '" + o.run +
                "' may hold letters, digits, '.', '_' and '-' only");
  Job job;
  job.run_dir = absolute((fs::path(o.workdir.empty() ? "." : o.workdir) / "runs" / o.run).string());
  const std::string state = job.run_dir + "/" + o.state_file();
  job.resume = fs::exists(state);
  if (o.db.empty()) o.db = job.run_dir + "/metrics.db";
  o.db = absolute(o.db);
  if (o.binary.empty()) {
    std::error_code ec;
    o.binary = fs::read_symlink("/proc/self/exe", ec).string();
    if (ec) return fail("launch slurm: cannot find this binary (/proc/self/exe): " + ec.message());
  }
  o.binary = absolute(o.binary);
  if (access(o.binary.c_str(), X_OK) != 0)
    return fail_file(o.binary, "is not an executable file (--binary)");
  o.corpus = absolute(o.corpus);
  if (!fs::is_directory(o.corpus))
    return fail_file(o.corpus, "no corpus folder here (dancerl corpus make --out DIR)");
  o.base = absolute(o.base);
  o.policy.seed = o.seed;
  if (job.resume) {
    auto saved = saved_run(state, o.is_policy());
    if (!saved) return std::unexpected(saved.error());
    if (saved->run_id != o.run)
      return fail_file(state, "belongs to run '" + saved->run_id + "', not '" + o.run + "'");
    if (saved->version >= o.iterations)
      return fail("launch slurm: run '" + o.run + "' is at version " +
                  std::to_string(saved->version) + " already: pass --iterations above it to go on");
  } else if (!o.is_policy() && !fs::is_regular_file(o.base)) {
    return fail_file(o.base, "not found (the base model comes from `dancerl pretrain`)");
  }
  if (!o.is_policy()) {  // the dance prior's weight and file, before anything is submitted
    if (auto ok = learner::check_style_weight(o.style_weight, o.style_prior); !ok)
      return fail("launch slurm: " + ok.error().message);
    if (!o.style_prior.empty()) {
      o.style_prior = absolute(o.style_prior);
      if (auto ok = learner::check_style_prior_file(o.style_prior); !ok)
        return fail("launch slurm: " + ok.error().message);
    }
  }
  if (!o.secure.empty()) {
    o.secure = absolute(o.secure);
    for (const char* identity : {"learner", "evaluator", "actor"})
      if (auto ok = bus::security_properties({.dir = o.secure, .identity = identity}); !ok)
        return std::unexpected(ok.error());
  }
  if (o.domain < 0) o.domain = domain_of(o.run);

  // The partition: asked of Slurm, which a dry run may do without.
  std::string unreachable;
  auto queried = query_partition(o.partition, unreachable);
  if (!queried) return std::unexpected(queried.error());
  const std::optional<Partition> partition = *queried;
  if (!partition && !o.dry_run) return fail("launch slurm: " + unreachable);
  if (!partition)
    std::fprintf(stderr, "dancerl launch slurm: %s; the partition is not checked\n",
                 unreachable.c_str());
  if (partition) {
    if (o.nodes > partition->nodes)
      return fail("launch slurm: --nodes " + std::to_string(o.nodes) + ": partition '" +
                  partition->name + "' has " + std::to_string(partition->nodes) + " nodes");
    if (partition->max_time_s && *time_s > *partition->max_time_s)
      return fail("launch slurm: --time " + o.time + " is above partition '" + partition->name +
                  "''s limit of " + std::to_string(*partition->max_time_s) + " s");
    const int fit = partition->cpus_per_node / o.actor_threads;
    if (o.actors_per_node < 0) o.actors_per_node = fit;
    if (o.actors_per_node > fit || fit < 1)
      return fail("launch slurm: " + std::to_string(o.actors_per_node) + " actors of " +
                  std::to_string(o.actor_threads) + " threads need more than the " +
                  std::to_string(partition->cpus_per_node) + " CPUs of a node of partition '" +
                  partition->name + "'");
  } else if (o.actors_per_node < 0) {
    return fail(
        "launch slurm: pass --actors-per-node (without Slurm here, the CPUs of a node are not "
        "known)");
  }
  // The job must make an update before the warning signal, or every start is requeued
  // before it makes progress.
  const std::optional<double> measured = measured_iteration_s(o.db, o.run);
  const double iteration_s =
      o.iteration_s > 0 ? o.iteration_s : measured.value_or(kDefaultIterationS);
  if (static_cast<double>(*time_s) < iteration_s + o.warning_s)
    return fail("launch slurm: --time " + o.time + " (" + std::to_string(*time_s) +
                " s) is shorter than one iteration (~" + shortest_number(std::round(iteration_s)) +
                " s, " +
                (o.iteration_s > 0 ? "--iteration-seconds"
                 : measured        ? "measured on this run"
                                   : "--iteration-seconds' default") +
                ") plus the " + std::to_string(o.warning_s) + " s of --warning before the limit");
  job.o = std::move(o);
  job.time_s = *time_s;
  return job;
}

int run_slurm(const SlurmOptions& options) {
  auto job = plan_job(options);
  if (!job) return report(job.error());
  const std::string text = script(*job);
  if (job->o.dry_run) {
    std::fputs(text.c_str(), stdout);
    return 0;
  }
  std::error_code ec;
  fs::create_directories(job->run_dir, ec);
  if (ec) return report(Error{job->run_dir + ": cannot make the run folder: " + ec.message()});
  const std::string path = job->run_dir + "/job.sbatch";
  {
    std::ofstream out(path, std::ios::trunc);
    out << text;
    if (!out.flush()) return report(Error{path + ": cannot write the job script"});
  }
  const ProgramOutput submitted = run_program({"sbatch", "--parsable", path});
  if (submitted.exit_code != 0)
    return report(
        Error{"launch slurm: sbatch " + path + ": " +
              (submitted.exit_code < 0 ? "cannot run sbatch" : first_line(submitted.out))});
  // --parsable: "JOBID" or "JOBID;CLUSTER".
  const std::string id = first_line(submitted.out).substr(0, first_line(submitted.out).find(';'));
  const SlurmOptions& o = job->o;
  std::printf("submitted job %s: run %s, %d node%s x %d actor%s, %d iterations, domain %d%s\n",
              id.c_str(), o.run.c_str(), o.nodes, o.nodes == 1 ? "" : "s", o.actors_per_node,
              o.actors_per_node == 1 ? "" : "s", o.iterations, o.domain,
              job->resume ? ", resuming its saved state" : "");
  std::printf("  script %s; logs in %s (slurm-%s.out, learner.log, evaluator.log, actor-N.log)\n",
              path.c_str(), job->run_dir.c_str(), id.c_str());
  if (o.secure.empty())
    std::printf(
        "  watch it: ROS_DISCOVERY_SERVER=$(cat %s/discovery-server) %s monitor --domain %d\n",
        job->run_dir.c_str(), o.binary.c_str(), o.domain);
  else  // secured roles discover by multicast (no secure discovery server in Fast DDS 2.9)
    std::printf(
        "  watch it where multicast reaches the nodes: %s monitor --domain %d --secure %s\n",
        o.binary.c_str(), o.domain, o.secure.c_str());
  return 0;
}

}  // namespace

// Called by add_launch_commands (launch_commands.cpp).
void add_launch_slurm_command(CLI::App* launch) {
  auto o = std::make_shared<SlurmOptions>();
  CLI::App* cmd = launch->add_subcommand("slurm",
                                         "Submit one fine-tuning run (or with --job policy "
                                         "one of the imitation policy's training) as a Slurm "
                                         "batch job: "
                                         "learner, evaluator and a discovery server on "
                                         "the first node, actors on every node; requeued and "
                                         "resumed when preempted (deploy/slurm/README.md)");
  cmd->add_option("--job", o->job,
                  "finetune: the diffusion model's fine-tuning; policy: the imitation policy's "
                  "training")
      ->check(CLI::IsMember({"finetune", "policy"}))
      ->capture_default_str();
  cmd->add_option("--nodes", o->nodes, "Nodes of the job")->capture_default_str();
  cmd->add_option(
      "--actors-per-node", o->actors_per_node,
      "Actors on every node (default: as many as a node of the partition has CPUs for)");
  cmd->add_option("--time", o->time, "Time limit of one start (sbatch --time)")
      ->capture_default_str();
  cmd->add_option("--partition", o->partition, "Slurm partition (default: the cluster's default)");
  cmd->add_option("--account", o->account, "Slurm account to charge");
  cmd->add_flag("--dry-run", o->dry_run,
                "Print the job script instead of writing and submitting it");
  cmd->add_option("--run", o->run, "Run id (default slurm-<date>-<time>); an existing run resumes");
  cmd->add_option(
      "--workdir", o->workdir,
      "Folder on the shared file system; the run's files go to WORKDIR/runs/RUN (default: here)");
  cmd->add_option("--base", o->base, "Base model of a new run (dancerl pretrain)")
      ->capture_default_str();
  cmd->add_option("--corpus", o->corpus, "Corpus folder")->capture_default_str();
  cmd->add_option("--db", o->db, "Metrics database (default RUN_DIR/metrics.db)");
  cmd->add_option("--binary", o->binary, "The dancerl binary the nodes run (default: this one)");
  cmd->add_option("--iterations", o->iterations,
                  "Versions in all (a resumed run's saved ones counted)")
      ->capture_default_str();
  cmd->add_option("--domain", o->domain, "DDS domain (default: from the run id)");
  cmd->add_option("--discovery-port", o->discovery_port,
                  "UDP port of the discovery server (0: 20000 + job id % 10000)")
      ->capture_default_str();
  cmd->add_option(
      "--discovery-address", o->discovery_address,
      "Address of the first node the others reach it at (default: the first of its `hostname -I`)");
  cmd->add_option("--warning", o->warning_s,
                  "Seconds before the time limit when the job checkpoints and requeues itself "
                  "(sbatch --signal)")
      ->capture_default_str();
  cmd->add_option("--iteration-seconds", o->iteration_s,
                  "Expected seconds of one iteration, to refuse a --time too short for one "
                  "(default: measured on "
                  "the run's database, else 60)")
      ->check(at_least(0));
  cmd->add_option("--samples-per-iter", o->samples_per_iter, "Trajectories per update")
      ->capture_default_str();
  cmd->add_option("--samples-per-track", o->samples_per_track,
                  "Samples of each track per iteration")
      ->capture_default_str();
  cmd->add_option("--ddim-steps", o->ddim_steps, "DDIM steps")->capture_default_str();
  cmd->add_option("--lr", o->lr, "Learner's learning rate")->capture_default_str();
  // One --style-weight for both jobs, as in `launch local`: the dance prior's weight of the
  // fine-tuning (0 unless given) or the policy job's w_S (0.5 unless given).
  CLI::Option* style =
      cmd->add_option(
             "--style-weight", o->style_weight,
             "Weight of AMP's style reward: the learner's dance-prior weight (fine-tuning, "
             "0: off) or --job policy: w_S (w_G = 1 - w_S; 0.5 unless given)")
          ->check(cli::range(0.0, learner::kMaxStyleWeight));
  cmd->add_option("--style-prior", o->style_prior,
                  "A dance prior file (runs/RUN/style.prior) the learner starts from, with "
                  "--style-weight (fine-tuning)");
  cmd->add_option("--seed", o->seed, "Learner's seed")->capture_default_str();
  cmd->add_option("--learner-threads", o->learner_threads, "Learner threads")
      ->capture_default_str();
  cmd->add_option("--actor-threads", o->actor_threads, "Threads (and CPUs) of each actor")
      ->capture_default_str();
  cmd->add_option("--eval-every", o->eval_every,
                  "Versions between held-out evaluations (0: the last only)")
      ->capture_default_str();
  cmd->add_option("--eval-windows", o->eval_windows,
                  "Held-out windows per test track in an evaluation")
      ->capture_default_str();
  cmd->add_option("--secure", o->secure,
                  "DDS-Security for every role: the folder made by deploy/security/make-certs.sh, "
                  "on the shared "
                  "file system");
  add_policy_launch_options(cmd, o->policy);
  on_run(cmd, [o, style] {
    if (o->is_policy()) {
      if (auto ok = take_policy_style_weight(*style, o->style_weight, o->policy, "launch slurm");
          !ok)
        return report(ok.error());
      o->style_weight = 0;  // not the fine-tuning learner's dance prior
    }
    return run_slurm(*o);
  });
}

}  // namespace dancerl::cli
