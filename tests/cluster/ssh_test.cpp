// `dancerl launch cluster` over real ssh: an OpenSSH server of this test in one
// network namespace stands in for an actor machine. From another namespace, where the
// learner and the evaluator run, `launch cluster --hosts FILE` copies the binary there with
// scp, installs it and starts two actors with ssh; the run completes two iterations with
// their samples; `launch cluster --stop` ends them. Needs root, `ip netns` and
// /usr/sbin/sshd (openssh-server, which deploy/install-deps.sh installs); skips otherwise.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "tests/cluster/cluster_run.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/text_file.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using testing::ClusterRun;
using testing::Hosts;
using testing::sh;

constexpr const char* kSshd = "/usr/sbin/sshd";
constexpr int kPort = 2222;

using testing::read_text;

// The pids in DIR/actor-*.pid (what launch cluster wrote on the "remote" host).
std::set<pid_t> actor_pids(const fs::path& dir) {
  std::set<pid_t> pids;
  if (!fs::exists(dir)) return pids;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("actor-", 0) != 0 || e.path().extension() != ".pid") continue;
    const pid_t pid = static_cast<pid_t>(std::atol(read_text(e.path()).c_str()));
    if (pid > 0) pids.insert(pid);
  }
  return pids;
}

bool alive(pid_t pid) {
  return kill(pid, 0) == 0;
}

// Kills whatever actors the remote folder still names (they are not children of the test:
// sshd started them), whatever happened to the test.
struct ActorReaper {
  fs::path dir;
  std::set<pid_t> seen;
  ~ActorReaper() {
    for (pid_t pid : actor_pids(dir)) seen.insert(pid);
    for (pid_t pid : seen)
      if (alive(pid)) kill(pid, SIGKILL);
  }
};

TEST(ClusterSsh, LaunchClusterCopiesAndStartsActorsOverSshThenStopsThem) {
  if (const std::string why = testing::cluster_skip_reason(); !why.empty()) GTEST_SKIP() << why;
  if (!fs::exists(kSshd))
    GTEST_SKIP() << kSshd << " is missing (openssh-server; deploy/install-deps.sh installs it)";
  ASSERT_TRUE(testing::cluster_assets().error.empty()) << testing::cluster_assets().error;
  Hosts hosts("ssh", 2);
  ASSERT_TRUE(hosts.ok()) << hosts.error();
  ClusterRun run(hosts, {.tag = "sshrun", .domain = 222});

  // The "remote" machine: host 1, an sshd of our own with its own keys and configuration.
  const fs::path keys = run.dir() / "ssh";
  const fs::path remote = run.dir() / "remote";
  fs::create_directories(keys);
  ActorReaper reaper{remote, {}};
  ASSERT_EQ(sh("ssh-keygen -q -t ed25519 -N '' -f " + (keys / "host_key").string()), 0);
  ASSERT_EQ(sh("ssh-keygen -q -t ed25519 -N '' -f " + (keys / "id").string()), 0);
  fs::copy_file(keys / "id.pub", keys / "authorized_keys");
  std::ofstream(keys / "sshd_config")
      << "Port " << kPort << "\nListenAddress " << Hosts::address(1) << "\nHostKey "
      << (keys / "host_key").string() << "\nAuthorizedKeysFile "
      << (keys / "authorized_keys").string()
      << "\nPermitRootLogin prohibit-password\nPasswordAuthentication no\n"
         "KbdInteractiveAuthentication no\nUsePAM no\nStrictModes no\nPidFile none\n"
         // scp of OpenSSH 9 speaks SFTP: the subsystem of Debian's own sshd_config.
         "Subsystem sftp /usr/lib/openssh/sftp-server\n";
  ASSERT_EQ(sh("mkdir -p /run/sshd && chmod 755 /run/sshd"), 0);  // sshd's privilege separation
  const pid_t sshd = hosts.start(1, {kSshd, "-D", "-e", "-f", (keys / "sshd_config").string()},
                                 run.log_path("sshd"));
  ASSERT_GT(sshd, 0);
  ASSERT_TRUE(ClusterRun::wait_for(
      [&] {
        return sh("ip netns exec " + hosts.ns(0) + " bash -c 'exec 3<>/dev/tcp/" +
                  Hosts::address(1) + "/" + std::to_string(kPort) + "' 2>/dev/null") == 0;
      },
      std::chrono::seconds(10)))
      << "sshd does not listen on " << Hosts::address(1) << ":" << kPort << "\n"
      << run.log("sshd");

  // The learner and the evaluator on host 0, then launch cluster from host 0 as a user would.
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t learner = run.start_learner(0, 2);
  const pid_t evaluator = run.start_evaluator(0);
  ASSERT_GT(learner, 0);
  ASSERT_GT(evaluator, 0);
  const std::string hosts_file = (run.dir() / "hosts").string();
  std::ofstream(hosts_file) << "domain = 222\nrun = " << run.run_id() << "\nremote-dir = "
                            << remote.string() << "\nactor-threads = 1\n"
                            << "root@" << Hosts::address(1) << " 2 -p " << kPort << " -i "
                            << (keys / "id").string()
                            << " -o StrictHostKeyChecking=no -o UserKnownHostsFile=/dev/null\n";
  const pid_t launch = hosts.start(
      0, {testing::dancerl_exe(), "launch", "cluster", "--hosts", hosts_file}, run.log_path("launch"));
  ASSERT_TRUE(hosts.wait_exit(launch, std::chrono::seconds(60))) << run.log("launch");
  ASSERT_EQ(hosts.status(launch), 0) << run.log("launch") << "\nsshd:\n" << run.log("sshd");
  const double launch_s = testing::seconds_since(t0);
  const std::string launch_log = run.log("launch");
  EXPECT_NE(launch_log.find("1 of 1 hosts done"), std::string::npos) << launch_log;

  // What scp and ssh left on the remote host: the installed binary, two running actors.
  ASSERT_TRUE(fs::exists(remote / "dancerl")) << launch_log;
  EXPECT_EQ(fs::file_size(remote / "dancerl"), fs::file_size(testing::dancerl_exe()));
  EXPECT_FALSE(fs::exists(remote / "dancerl.new"));
  const std::set<pid_t> started = actor_pids(remote);
  reaper.seen = started;
  ASSERT_EQ(started.size(), 2u) << launch_log;
  for (pid_t pid : started) {
    EXPECT_TRUE(alive(pid)) << "actor " << pid << " is not running:\n"
                            << read_text(remote / "actor-0.log");
    // Started in host 1's namespace (sshd's), not in ours.
    std::string ns_of_actor, ns_of_sshd;
    sh("readlink /proc/" + std::to_string(pid) + "/ns/net", &ns_of_actor);
    sh("readlink /proc/" + std::to_string(sshd) + "/ns/net", &ns_of_sshd);
    EXPECT_EQ(ns_of_actor, ns_of_sshd) << "actor " << pid;
  }

  // The run completes on those actors alone.
  ASSERT_TRUE(run.archived_iterations(2, std::chrono::seconds(90)))
      << "actor-0.log:\n" << read_text(remote / "actor-0.log");
  const double run_s = testing::seconds_since(t0);
  std::set<std::string> actors;
  for (const auto& s : run.samples()) actors.insert(s.actor_id);
  EXPECT_GE(actors.size(), 1u);
  EXPECT_TRUE(hosts.wait_exit(learner, std::chrono::seconds(30))) << run.log("learner");

  // --stop ends them over ssh and removes their pid files.
  const pid_t stop = hosts.start(
      0, {testing::dancerl_exe(), "launch", "cluster", "--stop", "--hosts", hosts_file},
      run.log_path("stop"));
  ASSERT_TRUE(hosts.wait_exit(stop, std::chrono::seconds(60))) << run.log("stop");
  EXPECT_EQ(hosts.status(stop), 0) << run.log("stop");
  EXPECT_TRUE(ClusterRun::wait_for(
      [&] {
        for (pid_t pid : started)
          if (alive(pid)) return false;
        return true;
      },
      std::chrono::seconds(15)))
      << "an actor still runs after launch cluster --stop";
  EXPECT_TRUE(actor_pids(remote).empty());
  std::printf(
      "[cluster] launch cluster over ssh (sshd in %s, port %d): binary copied and 2 actors "
      "started in %.1f s; 2 iterations archived %.1f s after the start, samples from %zu "
      "actor(s); --stop ended both\n",
      hosts.ns(1).c_str(), kPort, launch_s, run_s, actors.size());
  hosts.stop(evaluator, SIGTERM);
  hosts.stop(sshd, SIGTERM);
}

}  // namespace
}  // namespace dancerl
