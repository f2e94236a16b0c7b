#pragma once
// Hosts on one machine for the cluster tests: network namespaces `dcl-<tag>-h0..h<n-1>`,
// each with one veth `eth0` (10.216.0.<i+1>/24) plugged into a bridge that lives in its own
// namespace `dcl-<tag>-br` (a switch). Processes started in them are this test's own: the
// destructor kills any still running (SIGKILL), removes the nftables tables it added and
// every namespace it made, in that order, even when the test failed.

#include <sys/types.h>

#include <chrono>
#include <map>
#include <string>
#include <vector>

namespace dancerl::testing {

// Why the cluster tests cannot run here ("" when they can): not root, or `ip netns` fails.
std::string cluster_skip_reason();

// Runs a shell command line; returns its exit code, and its output in `out` if given.
int sh(const std::string& command, std::string* out = nullptr);

class Hosts {
 public:
  Hosts(const std::string& tag, int count);
  ~Hosts();
  Hosts(const Hosts&) = delete;
  Hosts& operator=(const Hosts&) = delete;

  bool ok() const { return error_.empty(); }
  const std::string& error() const { return error_; }
  std::string ns(int host) const { return "dcl-" + tag_ + "-h" + std::to_string(host); }
  static std::string address(int host) { return "10.216.0." + std::to_string(host + 1); }

  // Starts `argv` (argv[0] found on PATH) inside host `host`'s namespace with the extra
  // environment `env` (NAME=VALUE), stdout and stderr to `log`. Returns the pid (-1: failed).
  pid_t start(int host, const std::vector<std::string>& argv, const std::string& log,
              const std::vector<std::string>& env = {});
  // True while `pid` (one of ours) runs; reaps it when it has ended.
  bool running(pid_t pid);
  // The exit status of an ended process of ours (waitpid's status), -1 while it runs.
  int status(pid_t pid);
  // Sends `sig` and, for SIGTERM, waits up to `wait` for the end (then SIGKILL).
  void stop(pid_t pid, int sig, std::chrono::milliseconds wait = std::chrono::seconds(10));
  // Waits for the end of `pid`; false if it still runs after `timeout`.
  bool wait_exit(pid_t pid, std::chrono::milliseconds timeout);

  // nftables in host `host`: drop all IPv4 multicast in and out (with counters).
  bool block_multicast(int host);
  // Whether a UDP datagram to a multicast group sent from `from` reaches a socket in `to`
  // that joined it (python3 sockets, ~2 s).
  bool multicast_reaches(int from, int to);
  // Packets the multicast rules of `host` dropped so far.
  long multicast_dropped(int host);
  // Unplugs (false) or plugs back (true) host `host`'s cable at the switch.
  bool set_link(int host, bool up);

 private:
  std::string tag_;
  int count_ = 0;
  std::string error_;
  std::vector<std::string> made_;  // namespaces, in the order made
  std::vector<int> nft_hosts_;     // hosts with our nft table
  std::map<pid_t, int> children_;  // pid -> status (-1 while running)
};

}  // namespace dancerl::testing
