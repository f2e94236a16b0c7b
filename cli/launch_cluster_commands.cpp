// `dancerl launch cluster --hosts FILE [--dry-run] [--stop]`: copies this binary to every
// host of a hosts file over ssh (scp) and starts the given number of actors there, pointed
// at the learner's DDS domain (`--job policy`: actors of the imitation policy's training, for a
// `dancerl policy-learner`), optionally through a Fast DDS discovery server and a QoS
// profiles file. The learner and the evaluator run where you start them (or as systemd
// units, deploy/systemd/). `--dry-run` prints every command instead of running it; the
// output is a shell script. The file format is in the README ("Deploying across machines"):
//
//   # settings: KEY = VALUE
//   domain = 42
//   run = rl-1
//   discovery-server = 10.0.0.1:11811
//   profiles = deploy/fastdds/discovery-client.xml
//   remote-dir = dancerl
//   actor-threads = 1
//   # hosts: HOST ACTORS [ssh options]
//   10.0.0.2 2
//   alice@gpu-box 4 -p 2222 -i ~/.ssh/lab_key

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "cli/shell.hpp"

extern char** environ;

namespace dancerl::cli {
namespace {

struct ClusterHost {
  std::string host;  // [user@]host
  int actors = 0;
  std::vector<std::string> ssh_options;  // as given: -p 2222 -i key -o K=V ...
  int line = 0;
};

struct Cluster {
  int domain = 0;
  std::string run;                     // empty: actors work for any run on the domain
  std::string discovery_server;        // HOST:PORT, empty: multicast discovery
  std::string profiles;                // local file copied to REMOTE_DIR/profiles.xml
  std::string remote_dir = "dancerl";  // relative paths are under the remote home
  int actor_threads = 1;
  std::string binary;  // local binary to copy (default: this one)
  std::vector<ClusterHost> hosts;
};

struct ClusterOptions {
  std::string hosts_file;
  bool dry_run = false;
  bool stop = false;
  std::string job = "finetune";  // the actors' job (`dancerl actor --job`)
};

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

std::vector<std::string> split_words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

bool parse_int(const std::string& s, int lo, int hi, int& out) {
  if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos)
    return false;
  out = std::stoi(s);
  return out >= lo && out <= hi;
}

// Host names, addresses and user@host; never something ssh would take as an option.
bool valid_host(const std::string& h) {
  if (h.empty() || h.front() == '-' || h.size() > 255) return false;
  for (char c : h)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_' ||
          c == '@' || c == ':' || c == '[' || c == ']'))
      return false;
  return h.find('@') == std::string::npos || (h.find('@') > 0 && h.find('@') + 1 < h.size());
}

// Options that mean the same to ssh and scp (scp spells -p as -P), with their arity.
const std::map<std::string, int>& ssh_option_arity() {
  static const std::map<std::string, int> options = {{"-p", 1}, {"-i", 1}, {"-o", 1},
                                                     {"-J", 1}, {"-F", 1}, {"-4", 0},
                                                     {"-6", 0}, {"-C", 0}, {"-q", 0}};
  return options;
}

Result<Cluster> parse_hosts_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) return fail_file(path, "cannot open the hosts file");
  Cluster c;
  std::set<std::string> seen_hosts, seen_keys;
  int line_no = 0;
  for (std::string raw; std::getline(in, raw);) {
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no);
    const std::string line = trim(raw.substr(0, raw.find('#')));
    if (line.empty()) continue;
    const size_t eq = line.find('=');
    const std::vector<std::string> words = split_words(line);
    // A setting is `KEY = VALUE`; in a host line an '=' can only appear in its ssh options.
    const std::string key = eq == std::string::npos ? "" : trim(line.substr(0, eq));
    if (!key.empty() && key.find_first_not_of("abcdefghijklmnopqrstuvwxyz-") == std::string::npos &&
        key[0] != '-') {
      const std::string value = trim(line.substr(eq + 1));
      if (!seen_keys.insert(key).second) return fail(where + ": '" + key + "' is set twice");
      if (value.empty()) return fail(where + ": '" + key + "' has no value");
      if (key == "domain") {
        if (!parse_int(value, 0, 232, c.domain))
          return fail(where + ": domain must be 0..232, not '" + value + "'");
      } else if (key == "run") {
        // It goes into the remote shell's command line: the same letters as a Slurm run id.
        if (value.find_first_not_of(
                "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-") !=
                std::string::npos ||
            value.front() == '-')
          return fail(where + ": the run id '" + value +
                      "' may hold letters, digits, '.', '_' and '-' only");
        c.run = value;
      } else if (key == "discovery-server") {
        const size_t colon = value.rfind(':');
        std::string host = value, port = "11811";
        if (colon != std::string::npos) {
          host = value.substr(0, colon);
          port = value.substr(colon + 1);
        }
        int p = 0;
        if (!valid_host(host) || host.find('@') != std::string::npos ||
            !parse_int(port, 1, 65535, p))
          return fail(where + ": discovery-server must be HOST[:PORT], not '" + value + "'");
        c.discovery_server = host + ":" + port;
      } else if (key == "profiles") {
        if (!std::filesystem::is_regular_file(value))
          return fail(where + ": profiles file '" + value + "' not found");
        c.profiles = value;
      } else if (key == "remote-dir") {
        if (value.find_first_of(" \t'\"\\$`;&|<>*?") != std::string::npos || value.front() == '-')
          return fail(where + ": remote-dir '" + value + "' has spaces or shell characters");
        c.remote_dir = value;
      } else if (key == "actor-threads") {
        if (!parse_int(value, 1, 256, c.actor_threads))
          return fail(where + ": actor-threads must be 1..256, not '" + value + "'");
      } else if (key == "binary") {
        if (access(value.c_str(), X_OK) != 0 || !std::filesystem::is_regular_file(value))
          return fail(where + ": binary '" + value + "' is not an executable file");
        c.binary = value;
      } else {
        return fail(where + ": unknown setting '" + key +
                    "' (known: domain, run, discovery-server, profiles, remote-dir, actor-threads, "
                    "binary)");
      }
      continue;
    }
    // HOST ACTORS [ssh options]
    if (words.size() < 2)
      return fail(where + ": expected 'HOST ACTORS [ssh options]' or 'KEY = VALUE'");
    ClusterHost h;
    h.host = words[0];
    h.line = line_no;
    if (!valid_host(h.host))
      return fail(where + ": '" + h.host + "' is not a host name or user@host");
    if (!parse_int(words[1], 0, 256, h.actors))
      return fail(where + ": the number of actors must be 0..256, not '" + words[1] + "'");
    for (size_t i = 2; i < words.size(); ++i) {
      const auto option = ssh_option_arity().find(words[i]);
      if (option == ssh_option_arity().end())
        return fail(where + ": ssh option '" + words[i] +
                    "' is not one of -p PORT, -i KEY, -o K=V, -J JUMP, -F FILE, "
                    "-4, -6, -C, -q (those mean the same to ssh and scp)");
      h.ssh_options.push_back(words[i]);
      if (option->second == 1) {
        if (i + 1 >= words.size())
          return fail(where + ": ssh option " + words[i] + " needs a value");
        h.ssh_options.push_back(words[++i]);
      }
    }
    if (!seen_hosts.insert(h.host).second)
      return fail(where + ": host '" + h.host + "' is listed twice");
    c.hosts.push_back(std::move(h));
  }
  if (c.hosts.empty()) return fail_file(path, "no hosts (lines 'HOST ACTORS [ssh options]')");
  return c;
}

struct Command {
  std::string host;
  std::vector<std::string> argv;
};

std::vector<std::string> ssh_base(const ClusterHost& h) {
  // BatchMode: never wait for a password; ConnectTimeout: a dead host fails in 10 s.
  std::vector<std::string> a = {"ssh", "-o", "BatchMode=yes", "-o", "ConnectTimeout=10"};
  a.insert(a.end(), h.ssh_options.begin(), h.ssh_options.end());
  a.push_back(h.host);
  return a;
}

std::vector<std::string> scp_base(const ClusterHost& h) {
  std::vector<std::string> a = {"scp", "-q", "-o", "BatchMode=yes", "-o", "ConnectTimeout=10"};
  for (const std::string& o : h.ssh_options) a.push_back(o == "-p" ? "-P" : o);
  return a;
}

// The remote shell lines that stop the actors a previous launch started (by their pid
// files, and only if that pid is still a dancerl actor).
std::string remote_stop(const Cluster& c) {
  return "cd " + shell_quote(c.remote_dir) +
         " 2>/dev/null || exit 0; for f in actor-*.pid; do [ -f \"$f\" ] || continue; p=$(cat "
         "\"$f\"); "
         "if tr '\\0' ' ' < /proc/$p/cmdline 2>/dev/null | grep -q 'dancerl actor'; then kill "
         "\"$p\"; fi; "
         "rm -f \"$f\"; done";
}

std::vector<Command> plan(const Cluster& c, bool stop_only, const std::string& job) {
  std::vector<Command> out;
  const std::string dir = c.remote_dir;
  const std::string host_binary = dir + "/dancerl";
  for (const ClusterHost& h : c.hosts) {
    auto ssh = [&](const std::string& remote) {
      std::vector<std::string> a = ssh_base(h);
      a.push_back(remote);
      out.push_back({h.host, a});
    };
    auto scp = [&](const std::string& local, const std::string& remote) {
      std::vector<std::string> a = scp_base(h);
      a.push_back(local);
      a.push_back(h.host + ":" + remote);
      out.push_back({h.host, a});
    };
    ssh(remote_stop(c));
    if (stop_only) continue;
    ssh("mkdir -p " + shell_quote(dir));
    // Copied beside, then renamed: a running binary is never overwritten in place.
    scp(c.binary, host_binary + ".new");
    ssh("chmod 755 " + shell_quote(host_binary + ".new") + " && mv -f " +
        shell_quote(host_binary + ".new") + " " + shell_quote(host_binary) + " && " +
        shell_quote(host_binary) + " --version >/dev/null");
    if (!c.profiles.empty()) scp(c.profiles, dir + "/profiles.xml");
    std::string env;
    if (!c.profiles.empty()) env += "DANCERL_PROFILES=\"$PWD/profiles.xml\" ";
    if (!c.discovery_server.empty()) env += "ROS_DISCOVERY_SERVER=" + c.discovery_server + " ";
    for (int i = 0; i < h.actors; ++i) {
      const std::string n = std::to_string(i);
      std::string args = "actor" + (job == "finetune" ? "" : " --job " + job) + " --domain " +
                         std::to_string(c.domain) + " --threads " + std::to_string(c.actor_threads);
      if (!c.run.empty()) args += " --run " + c.run;
      // A simple command in the background, so that $! is the actor's own pid (nohup execs it).
      ssh("cd " + shell_quote(dir) + " || exit 1; " + env + "nohup ./dancerl " + args +
          " > actor-" + n + ".log 2>&1 < /dev/null & echo $! > actor-" + n + ".pid");
    }
  }
  return out;
}

std::string render(const std::vector<std::string>& argv) {
  std::string s;
  for (const std::string& a : argv) s += (s.empty() ? "" : " ") + shell_quote(a);
  return s;
}

// Runs argv (found on PATH) and returns its exit code (-1: it could not run or was killed).
int run_command(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  std::vector<std::string> copy = argv;
  for (std::string& a : copy) args.push_back(a.data());
  args.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawnp(&pid, args[0], nullptr, nullptr, args.data(), environ) != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int run_cluster(const ClusterOptions& o) {
  auto cluster = parse_hosts_file(o.hosts_file);
  if (!cluster) return report(cluster.error());
  if (cluster->binary.empty()) {
    std::error_code ec;
    cluster->binary = std::filesystem::read_symlink("/proc/self/exe", ec).string();
    if (ec)
      return report(
          Error{"launch cluster: cannot find this binary (/proc/self/exe): " + ec.message()});
  }
  int actors = 0;
  for (const ClusterHost& h : cluster->hosts) actors += h.actors;
  std::printf(
      "# dancerl launch cluster: %zu hosts, %d actors, domain %d, run %s, discovery %s, profiles "
      "%s\n",
      cluster->hosts.size(), actors, cluster->domain,
      cluster->run.empty() ? "(any)" : cluster->run.c_str(),
      cluster->discovery_server.empty() ? "multicast"
                                        : ("server " + cluster->discovery_server).c_str(),
      cluster->profiles.empty() ? "built-in" : cluster->profiles.c_str());
  const std::vector<Command> commands = plan(*cluster, o.stop, o.job);
  std::set<std::string> failed_hosts;
  std::string current;
  for (const Command& cmd : commands) {
    if (cmd.host != current) {
      current = cmd.host;
      for (const ClusterHost& h : cluster->hosts)
        if (h.host == current)
          std::printf(
              "# %s: %s\n", h.host.c_str(),
              o.stop ? "stop its actors"
                     : (std::to_string(h.actors) + (h.actors == 1 ? " actor" : " actors")).c_str());
    }
    std::printf("%s\n", render(cmd.argv).c_str());
    std::fflush(stdout);
    if (o.dry_run || failed_hosts.count(cmd.host)) continue;
    if (const int code = run_command(cmd.argv); code != 0) {
      std::fprintf(stderr,
                   "dancerl: error: launch cluster: %s: `%s` %s; skipping the rest of this host\n",
                   cmd.host.c_str(), cmd.argv[0].c_str(),
                   code < 0 ? "could not run" : ("exited with " + std::to_string(code)).c_str());
      failed_hosts.insert(cmd.host);
    }
  }
  if (!o.dry_run)
    std::printf("# %zu of %zu hosts done%s\n", cluster->hosts.size() - failed_hosts.size(),
                cluster->hosts.size(), o.stop ? "" : "; actors log to REMOTE_DIR/actor-N.log");
  return failed_hosts.empty() ? 0 : 1;
}

}  // namespace

// Called by add_launch_commands (launch_commands.cpp).
void add_launch_cluster_command(CLI::App* launch) {
  auto o = std::make_shared<ClusterOptions>();
  CLI::App* cluster = launch->add_subcommand(
      "cluster",
      "Copy this binary to every host of a hosts file over ssh and start its actors there "
      "(the file format: README, 'Deploying across machines')");
  cluster
      ->add_option("--hosts", o->hosts_file,
                   "Hosts file: KEY = VALUE settings and HOST ACTORS [ssh options] lines")
      ->required();
  cluster->add_flag("--dry-run", o->dry_run, "Print every command (a shell script) and run none");
  cluster->add_flag("--stop", o->stop, "Stop the actors a previous launch started on every host");
  cluster
      ->add_option("--job", o->job,
                   "The actors' job: finetune (the diffusion model) or policy (the imitation "
                   "policy's rollouts)")
      ->check(CLI::IsMember({"finetune", "policy"}))
      ->capture_default_str();
  on_run(cluster, [o] { return run_cluster(*o); });
}

}  // namespace dancerl::cli
