#include "tests/cluster/netns.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <thread>
#include <utility>

#include "tests/support/run_command.hpp"

extern char** environ;

namespace dancerl::testing {

int sh(const std::string& command, std::string* out) {
  CommandResult r = run_shell(command + " 2>&1");
  if (out != nullptr) *out = std::move(r.output);
  return r.exit_code;
}

std::string cluster_skip_reason() {
  if (geteuid() != 0)
    return "the cluster tests need root (network namespaces, nftables); uid is " +
           std::to_string(geteuid());
  std::string out;
  const std::string probe = "dcl-probe-" + std::to_string(getpid());
  if (sh("ip netns add " + probe, &out) != 0) return "`ip netns add` fails here: " + out;
  sh("ip netns del " + probe);
  if (sh("command -v nft", &out) != 0) return "nft (nftables) is not installed";
  return "";
}

Hosts::Hosts(const std::string& tag, int count) : tag_(tag), count_(count) {
  const std::string br = "dcl-" + tag_ + "-br";
  std::string out;
  auto run = [&](const std::string& cmd) {
    if (!error_.empty()) return;
    if (sh(cmd, &out) != 0) error_ = "`" + cmd + "` failed: " + out;
  };
  sh("ip netns del " + br + " 2>/dev/null");  // a leftover of a killed earlier run
  for (int i = 0; i < count_; ++i) sh("ip netns del " + ns(i) + " 2>/dev/null");
  run("ip netns add " + br);
  if (error_.empty()) made_.push_back(br);
  run("ip -n " + br + " link set lo up");
  run("ip -n " + br + " link add br0 type bridge mcast_snooping 0");
  run("ip -n " + br + " link set br0 up");
  for (int i = 0; i < count_ && error_.empty(); ++i) {
    run("ip netns add " + ns(i));
    if (error_.empty()) made_.push_back(ns(i));
    const std::string port = "v" + std::to_string(i);
    run("ip -n " + br + " link add " + port + " type veth peer name eth0 netns " + ns(i));
    run("ip -n " + br + " link set " + port + " master br0 up");
    run("ip -n " + ns(i) + " link set lo up");
    run("ip -n " + ns(i) + " addr add " + address(i) + "/24 dev eth0");
    run("ip -n " + ns(i) + " link set eth0 up");
    // Multicast leaves by eth0 (there is no default route in the namespace).
    run("ip -n " + ns(i) + " route add 224.0.0.0/4 dev eth0");
  }
}

Hosts::~Hosts() {
  for (auto& [pid, status] : children_)
    if (status < 0) {
      kill(pid, SIGKILL);
      int s = 0;
      waitpid(pid, &s, 0);
      status = s;
    }
  for (int host : nft_hosts_)
    sh("ip netns exec " + ns(host) + " nft delete table inet dcl_nomcast");
  // The veth pairs go with their namespaces.
  for (auto it = made_.rbegin(); it != made_.rend(); ++it) sh("ip netns del " + *it);
}

pid_t Hosts::start(int host, const std::vector<std::string>& argv, const std::string& log,
                   const std::vector<std::string>& env) {
  std::vector<std::string> all = {"ip", "netns", "exec", ns(host), "env"};
  all.insert(all.end(), env.begin(), env.end());
  all.insert(all.end(), argv.begin(), argv.end());
  std::vector<char*> args;
  for (std::string& a : all) args.push_back(a.data());
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = -1;
  // `ip netns exec` and `env` both exec, so the pid is the program's own.
  const int rc = posix_spawnp(&pid, "ip", &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  children_[pid] = -1;
  return pid;
}

bool Hosts::running(pid_t pid) {
  auto it = children_.find(pid);
  if (it == children_.end() || it->second >= 0) return false;
  int s = 0;
  if (waitpid(pid, &s, WNOHANG) == pid) {
    it->second = s;
    return false;
  }
  return true;
}

int Hosts::status(pid_t pid) {
  running(pid);
  auto it = children_.find(pid);
  return it == children_.end() ? -1 : it->second;
}

bool Hosts::wait_exit(pid_t pid, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (running(pid)) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return true;
}

void Hosts::stop(pid_t pid, int sig, std::chrono::milliseconds wait) {
  if (!running(pid)) return;
  kill(pid, sig);
  if (sig == SIGKILL) wait = std::chrono::seconds(5);
  if (!wait_exit(pid, wait)) {
    kill(pid, SIGKILL);
    wait_exit(pid, std::chrono::seconds(5));
  }
}

bool Hosts::block_multicast(int host) {
  const std::string nft = "ip netns exec " + ns(host) + " nft ";
  if (sh(nft + "add table inet dcl_nomcast") != 0) return false;
  nft_hosts_.push_back(host);
  return sh(nft +
            "'add chain inet dcl_nomcast out { type filter hook output priority 0; policy accept; "
            "}'") == 0 &&
         sh(nft + "add rule inet dcl_nomcast out ip daddr 224.0.0.0/4 counter drop") == 0 &&
         sh(nft +
            "'add chain inet dcl_nomcast in { type filter hook input priority 0; policy accept; "
            "}'") == 0 &&
         sh(nft + "add rule inet dcl_nomcast in ip daddr 224.0.0.0/4 counter drop") == 0;
}

bool Hosts::multicast_reaches(int from, int to) {
  const std::string receiver =
      "import socket, struct, sys\n"
      "s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)\n"
      "s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)\n"
      "s.bind(('', 7399))\n"
      "s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,\n"
      "             struct.pack('4s4s', socket.inet_aton('239.255.0.99'), "
      "socket.inet_aton(sys.argv[1])))\n"
      "s.settimeout(2.5)\n"
      "try:\n    s.recv(16)\n    print('multicast received')\nexcept OSError:\n    print('nothing "
      "received')\n";
  const std::string sender =
      "import socket, sys, time\n"
      "s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)\n"
      "s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(sys.argv[1]))\n"
      "for i in range(10):\n"
      "    try:\n        s.sendto(b'dancerl', ('239.255.0.99', 7399))\n    except OSError:\n       "
      " pass\n"
      "    time.sleep(0.2)\n";
  const std::string log = "/tmp/dcl-" + tag_ + "-mcast-" + std::to_string(getpid()) + ".log";
  std::remove(log.c_str());
  const pid_t rx = start(to, {"python3", "-c", receiver, address(to)}, log);
  if (rx < 0) return false;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const pid_t tx = start(from, {"python3", "-c", sender, address(from)}, "/dev/null");
  wait_exit(tx, std::chrono::seconds(5));
  wait_exit(rx, std::chrono::seconds(5));
  std::string out;
  sh("cat " + log, &out);
  std::remove(log.c_str());
  return out.find("multicast received") != std::string::npos;
}

long Hosts::multicast_dropped(int host) {
  std::string out;
  if (sh("ip netns exec " + ns(host) + " nft list table inet dcl_nomcast", &out) != 0) return -1;
  long total = 0;
  for (size_t at = out.find("packets "); at != std::string::npos; at = out.find("packets ", at + 8))
    total += std::atol(out.c_str() + at + 8);
  return total;
}

bool Hosts::set_link(int host, bool up) {
  return sh("ip -n dcl-" + tag_ + "-br link set v" + std::to_string(host) +
            (up ? " up" : " down")) == 0;
}

}  // namespace dancerl::testing
