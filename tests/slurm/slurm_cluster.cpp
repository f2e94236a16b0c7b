#include "tests/slurm/slurm_cluster.hpp"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include "tests/support/run_command.hpp"
#include "tests/support/text_file.hpp"

extern char** environ;

namespace dancerl::testing {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

constexpr const char* kPrograms[] = {"/usr/sbin/slurmctld", "/usr/sbin/slurmd",
                                     "/usr/sbin/munged",    "/usr/bin/sbatch",
                                     "/usr/bin/scontrol",   "/usr/bin/fast-discovery-server"};

// A TCP port nobody listens on now (the kernel's pick for port 0).
int free_port() {
  const int s = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  int port = -1;
  if (bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) == 0)
    port = ntohs(a.sin_port);
  close(s);
  return port;
}

// A daemon in the foreground, its output to `log`.
int spawn(const std::vector<std::string>& argv, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> copy = argv;
  std::vector<char*> args;
  for (std::string& a : copy) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

bool exited(int pid) {
  int status = 0;
  return pid <= 0 || waitpid(pid, &status, WNOHANG) == pid;
}

void stop(int& pid) {
  if (pid <= 0) return;
  kill(pid, SIGTERM);
  for (int i = 0; i < 100 && !exited(pid); ++i) std::this_thread::sleep_for(100ms);
  if (!exited(pid)) {
    kill(pid, SIGKILL);
    waitpid(pid, nullptr, 0);
  }
  pid = -1;
}

}  // namespace

bool poll_until(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(200ms);
  }
  return true;
}

std::string SlurmCluster::skip_reason() {
  if (geteuid() != 0) return "needs root (slurmd and slurmctld run as root here)";
  for (const char* p : kPrograms)
    if (access(p, X_OK) != 0)
      return std::string(p) +
             " is missing (Debian's slurm-wlm, munge, fastdds-tools: deploy/install-deps.sh)";
  return "";
}

SlurmCluster& SlurmCluster::get() {
  static SlurmCluster cluster;
  return cluster;
}

SlurmCluster::SlurmCluster() {
  dir_ = fs::temp_directory_path() / ("dancerl_slurm_" + std::to_string(getpid()));
  fs::remove_all(dir_);
  error_ = start();
}

std::string SlurmCluster::start() {
  for (const char* sub : {"state", "spool", "munge", "log"}) fs::create_directories(dir_ / sub);
  // munge: a random key of this cluster, read by munged alone (0600).
  const fs::path key = dir_ / "munge" / "munge.key";
  {
    std::random_device rd;
    std::ofstream out(key, std::ios::binary);
    for (int i = 0; i < 1024; ++i) out.put(static_cast<char>(rd()));
  }
  fs::permissions(key, fs::perms::owner_read | fs::perms::owner_write);
  const std::string socket = (dir_ / "munge" / "munge.socket").string();
  munged_ =
      spawn({"/usr/sbin/munged", "-F", "-f", "--socket=" + socket, "--key-file=" + key.string(),
             "--pid-file=" + (dir_ / "munge" / "munged.pid").string(),
             "--seed-file=" + (dir_ / "munge" / "munged.seed").string(),
             "--log-file=" + (dir_ / "log" / "munged.log").string()},
            dir_ / "log" / "munged.out");
  if (!poll_until([&] { return fs::exists(socket); }, 10s)) return "munged did not start";

  char host[256] = {};
  gethostname(host, sizeof host - 1);
  std::string node(host);
  node = node.substr(0, node.find('.'));
  const int ctld_port = free_port(), slurmd_port = free_port();
  const fs::path conf = dir_ / "slurm.conf";
  std::ofstream(conf)
      << "ClusterName=dancerltest\n"
      << "SlurmctldHost=" << node << "(127.0.0.1)\n"
      << "SlurmctldPort=" << ctld_port << "\nSlurmdPort=" << slurmd_port << "\n"
      << "SlurmUser=root\nSlurmdUser=root\n"
      // munge through this cluster's own socket; a requeued job may start 6 s later
      // (cred_expire + 1; Slurm's default holds it 121 s).
      << "AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket=" << socket
      << ",cred_expire=5\n"
      << "StateSaveLocation=" << (dir_ / "state").string() << "\n"
      << "SlurmdSpoolDir=" << (dir_ / "spool").string() << "\n"
      << "SlurmctldPidFile=" << (dir_ / "slurmctld.pid").string() << "\n"
      << "SlurmdPidFile=" << (dir_ / "slurmd.pid").string() << "\n"
      << "SlurmctldLogFile=" << (dir_ / "log" / "slurmctld.log").string() << "\n"
      << "SlurmdLogFile=" << (dir_ / "log" / "slurmd.log").string()
      << "\n"
      // No cgroups (a container may not delegate them): processes tracked by their parents.
      << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n"
      << "SelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n"
      // No slurmdbd: sacct has nothing to read, so the tests ask `scontrol show job`, which
      // keeps a finished job for MinJobAge seconds.
      << "JobAcctGatherType=jobacct_gather/none\nAccountingStorageType=accounting_storage/none\n"
      << "JobCompType=jobcomp/"
         "none\nMpiDefault=none\nMinJobAge=600\nKillWait=30\nReturnToService=2\n"
      << "SlurmdParameters=config_overrides\n"
      << "NodeName=" << node << " NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN\n"
      << "PartitionName=" << partition_ << " Nodes=" << node
      << " Default=YES MaxTime=30:00 State=UP\n";
  setenv("SLURM_CONF", conf.c_str(), 1);
  slurmctld_ =
      spawn({"/usr/sbin/slurmctld", "-D", "-f", conf.string()}, dir_ / "log" / "slurmctld.out");
  slurmd_ = spawn({"/usr/sbin/slurmd", "-D", "-f", conf.string(), "-N", node},
                  dir_ / "log" / "slurmd.out");
  if (slurmctld_ < 0 || slurmd_ < 0) return "cannot start slurmctld or slurmd";
  const bool idle = poll_until(
      [&] {
        const CommandResult r = run_shell("sinfo -h -o %T -p " + partition_ + " 2>/dev/null");
        return r.exit_code == 0 && r.output.rfind("idle", 0) == 0;
      },
      30s);
  if (!idle) return "the node did not come up idle in 30 s:\n" + logs();
  return "";
}

SlurmCluster::~SlurmCluster() {
  if (slurmctld_ > 0) {
    run_shell("scancel -p " + partition_ + " >/dev/null 2>&1");
    poll_until([&] { return queued_jobs() == 0; }, 40s);
  }
  stop(slurmd_);
  stop(slurmctld_);
  stop(munged_);
  // Logs stay when a test failed.
  if (!::testing::UnitTest::GetInstance()->Failed()) {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
}

std::map<std::string, std::string> SlurmCluster::job(const std::string& id) const {
  std::map<std::string, std::string> out;
  const CommandResult r = run_shell("scontrol -o show job " + id + " 2>/dev/null");
  if (r.exit_code != 0) return out;
  std::istringstream in(r.output);
  for (std::string word; in >> word;)
    if (const size_t eq = word.find('='); eq != std::string::npos)
      out[word.substr(0, eq)] = word.substr(eq + 1);
  return out;
}

bool SlurmCluster::wait_state(const std::string& id, const std::string& state,
                              std::chrono::seconds timeout) const {
  return poll_until([&] { return job(id)["JobState"] == state; }, timeout);
}

int SlurmCluster::queued_jobs() const {
  const CommandResult r = run_shell("squeue -h -o %i 2>/dev/null");
  int n = 0;
  std::istringstream in(r.output);
  for (std::string line; std::getline(in, line);) n += line.empty() ? 0 : 1;
  return n;
}

std::string SlurmCluster::logs() const {
  std::string out;
  for (const char* name :
       {"slurmctld.log", "slurmd.log", "slurmctld.out", "slurmd.out", "munged.out"})
    out += std::string("--- ") + name + " (end) ---\n" + [&] {
      const std::string all = read_text(dir_ / "log" / name);
      return all.size() > 3000 ? all.substr(all.size() - 3000) : all;
    }() + "\n";
  return out;
}

}  // namespace dancerl::testing
