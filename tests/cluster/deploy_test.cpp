// Deploying, no root needed: the Fast DDS profiles of deploy/fastdds/ load in
// Fast DDS and carry the same QoS as the built-in file; `dancerl launch cluster --dry-run`
// prints every command, and bad hosts files are refused with the line and the reason; the
// systemd units of deploy/systemd/ only use options the binary has and variables the
// environment file defines; the shared-memory cleanup removes what dead processes left and
// nothing else.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "idl/bus/shm_cleanup.hpp"
#include "tests/support/run_command.hpp"
#include "tests/support/text_file.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;
using testing::run_dancerl;

const fs::path kSource = DANCERL_SOURCE_DIR;

using testing::read_text;

class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(fs::temp_directory_path() / ("dancerl_" + name + "_" + std::to_string(getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name) << text;
    return (path_ / name).string();
  }

 private:
  fs::path path_;
};

// The QoS part of a profiles file: everything from the first data_writer on.
std::string qos_part(const std::string& xml) {
  const size_t at = xml.find("    <!-- dancerl/status");
  return at == std::string::npos ? "" : xml.substr(at);
}

const char* const kProfiles[] = {"lan-multicast.xml", "discovery-client.xml", "large-data.xml"};

TEST(DeployProfiles, EachHasTheBuiltInQosOfEveryTopic) {
  const std::string built_in = qos_part(read_text(kSource / "deploy/fastdds/profiles.xml"));
  ASSERT_FALSE(built_in.empty());
  for (const char* name : kProfiles) {
    const std::string xml = read_text(kSource / "deploy/fastdds" / name);
    EXPECT_EQ(qos_part(xml), built_in)
        << name
        << ": its reader and writer profiles differ from profiles.xml; "
           "copy them from there (only the participant differs)";
    EXPECT_NE(xml.find("profile_name=\"dancerl_participant\""), std::string::npos) << name;
  }
}

// `dancerl ARGS` with one more environment variable (NAME=VALUE), stdout and stderr together.
testing::CommandResult run_dancerl_env(const std::string& env, const std::string& args) {
  return testing::run_shell("env " + env + " " + testing::dancerl_exe() + " " + args + " 2>&1");
}

// An actor creates its participant, readers and writers from the file, waits 1 s for
// weights nobody sends and exits: 0 only if Fast DDS took every profile it needs.
TEST(DeployProfiles, EachLoadsInFastDdsAndARoleStartsWithIt) {
  for (const char* name : kProfiles) {
    const std::string file = (kSource / "deploy/fastdds" / name).string();
    const auto with = run_dancerl_env("DANCERL_PROFILES=" + file,
                                      "actor --domain 222 --exit-idle 1 --run deploy-test");
    EXPECT_EQ(with.exit_code, 0) << name << ":\n" << with.output;
    EXPECT_EQ(with.output.find("error"), std::string::npos) << name << ":\n" << with.output;
    std::printf(
        "[deploy] %s: an actor created its participant, 3 readers and 2 writers with it and exited "
        "0\n",
        name);
  }
  // The same check fails on a file Fast DDS cannot take.
  TempDir dir("profiles");
  std::string broken = read_text(kSource / "deploy/fastdds/lan-multicast.xml");
  broken = broken.substr(0, broken.size() / 2);
  const auto bad = run_dancerl_env("DANCERL_PROFILES=" + dir.write("broken.xml", broken),
                                   "actor --domain 222 --exit-idle 1");
  EXPECT_NE(bad.exit_code, 0) << bad.output;
  EXPECT_NE(bad.output.find("broken.xml"), std::string::npos) << bad.output;
}

const char* const kHosts =
    "# a lab: learner on 10.216.0.1, which also runs the discovery server\n"
    "domain = 42\n"
    "run = rl-1\n"
    "discovery-server = 10.216.0.1\n"
    "actor-threads = 2\n"
    "remote-dir = /opt/dancerl\n"
    "\n"
    "10.216.0.2 2            # two actors\n"
    "alice@gpu-box 3 -p 2222 -i /home/alice/.ssh/lab -o StrictHostKeyChecking=accept-new\n";

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(LaunchCluster, DryRunPrintsEveryCommand) {
  TempDir dir("hosts");
  const std::string hosts = dir.write("hosts", kHosts);
  const auto r = run_dancerl("launch cluster --dry-run --hosts " + hosts, false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::printf("[deploy] launch cluster --dry-run printed:\n%s", r.output.c_str());
  EXPECT_NE(
      r.output.find("2 hosts, 5 actors, domain 42, run rl-1, discovery server 10.216.0.1:11811"),
      std::string::npos);
  const std::string exe = fs::canonical(testing::dancerl_exe()).string();
  // Per host: stop the old actors, mkdir, scp the binary, install it, one line per actor.
  EXPECT_NE(r.output.find("scp -q -o BatchMode=yes -o ConnectTimeout=10 " + exe +
                          " 10.216.0.2:/opt/dancerl/dancerl.new"),
            std::string::npos);
  // ssh takes -p, scp -P for the same port.
  EXPECT_NE(
      r.output.find("ssh -o BatchMode=yes -o ConnectTimeout=10 -p 2222 -i /home/alice/.ssh/lab -o "
                    "StrictHostKeyChecking=accept-new alice@gpu-box 'mkdir -p /opt/dancerl'"),
      std::string::npos);
  EXPECT_NE(
      r.output.find("scp -q -o BatchMode=yes -o ConnectTimeout=10 -P 2222 -i /home/alice/.ssh/lab"),
      std::string::npos);
  EXPECT_EQ(count(r.output, "nohup ./dancerl actor --domain 42 --threads 2 --run rl-1"), 5);
  EXPECT_EQ(count(r.output, "ROS_DISCOVERY_SERVER=10.216.0.1:11811 nohup"), 5);
  EXPECT_EQ(count(r.output, "10.216.0.2 'cd /opt/dancerl || exit 1;"), 2);
  EXPECT_EQ(count(r.output, "alice@gpu-box 'cd /opt/dancerl || exit 1;"), 3);
  EXPECT_NE(r.output.find("> actor-2.log 2>&1 < /dev/null & echo $! > actor-2.pid"),
            std::string::npos);
  EXPECT_EQ(count(r.output, "dancerl.new /opt/dancerl/dancerl && /opt/dancerl/dancerl --version"),
            2);
  EXPECT_EQ(r.output.find("DANCERL_PROFILES"), std::string::npos)
      << "no profiles setting, no profiles copied";

  // With a profiles file it is copied beside the binary and given to every actor.
  const std::string with_profiles =
      dir.write("hosts2", "profiles = " + (kSource / "deploy/fastdds/lan-multicast.xml").string() +
                              "\nbox 1\n");
  const auto p = run_dancerl("launch cluster --dry-run --hosts " + with_profiles, false);
  ASSERT_EQ(p.exit_code, 0) << p.output;
  EXPECT_NE(p.output.find("lan-multicast.xml box:dancerl/profiles.xml"), std::string::npos)
      << p.output;
  EXPECT_NE(
      p.output.find(
          "DANCERL_PROFILES=\"$PWD/profiles.xml\" nohup ./dancerl actor --domain 0 --threads 1"),
      std::string::npos)
      << p.output;

  const auto stop = run_dancerl("launch cluster --dry-run --stop --hosts " + hosts, false);
  ASSERT_EQ(stop.exit_code, 0);
  EXPECT_EQ(count(stop.output, "ssh "), 2) << stop.output;
  EXPECT_EQ(count(stop.output, "nohup"), 0) << stop.output;
}

// --job policy: the same commands, every actor started for the imitation policy's job.
TEST(LaunchCluster, PolicyJobStartsPolicyActors) {
  TempDir dir("hosts");
  const std::string hosts = dir.write("hosts", kHosts);
  const auto r = run_dancerl("launch cluster --dry-run --job policy --hosts " + hosts, false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(
      count(r.output, "nohup ./dancerl actor --job policy --domain 42 --threads 2 --run rl-1"), 5)
      << r.output;
  EXPECT_EQ(count(r.output, "nohup ./dancerl actor --domain"), 0) << r.output;
  const auto bad = run_dancerl("launch cluster --dry-run --job dance --hosts " + hosts, true);
  EXPECT_NE(bad.exit_code, 0);
}

TEST(LaunchCluster, AnUnreachableHostFailsNamingIt) {
  TempDir dir("hosts_bad_host");
  const std::string hosts = dir.write("hosts", "no-such-host.invalid 1 -o ConnectTimeout=2\n");
  const auto r = run_dancerl("launch cluster --hosts " + hosts);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("dancerl: error: launch cluster: no-such-host.invalid: `ssh`"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("0 of 1 hosts done"), std::string::npos) << r.output;
}

TEST(LaunchCluster, BadHostsFilesAreRefusedWithTheLineAndTheReason) {
  TempDir dir("hosts_bad");
  const struct {
    const char* text;
    const char* error;
  } cases[] = {
      {"", ": no hosts"},
      {"# only a comment\n", ": no hosts"},
      {"box\n", ":1: expected 'HOST ACTORS [ssh options]' or 'KEY = VALUE'"},
      {"box two\n", ":1: the number of actors must be 0..256, not 'two'"},
      {"box 1000\n", ":1: the number of actors must be 0..256, not '1000'"},
      {"box 1 -l bob\n", ":1: ssh option '-l' is not one of"},
      {"box 1 -p\n", ":1: ssh option -p needs a value"},
      {"-oProxyCommand=evil 1\n", ":1: '-oProxyCommand=evil' is not a host name"},
      {"box 1\nother 1\nbox 2\n", ":3: host 'box' is listed twice"},
      {"domain = 300\nbox 1\n", ":1: domain must be 0..232, not '300'"},
      {"domain = 1\ndomain = 2\nbox 1\n", ":2: 'domain' is set twice"},
      {"colour = red\nbox 1\n", ":1: unknown setting 'colour'"},
      {"run =\nbox 1\n", ":1: 'run' has no value"},
      {"discovery-server = ds:99999\nbox 1\n",
       ":1: discovery-server must be HOST[:PORT], not 'ds:99999'"},
      {"profiles = /no/such/profiles.xml\nbox 1\n",
       ":1: profiles file '/no/such/profiles.xml' not found"},
      {"remote-dir = a;rm -rf b\nbox 1\n",
       ":1: remote-dir 'a;rm -rf b' has spaces or shell characters"},
      {"actor-threads = 0\nbox 1\n", ":1: actor-threads must be 1..256, not '0'"},
  };
  int n = 0;
  for (const auto& c : cases) {
    const std::string file = dir.write("hosts" + std::to_string(n++), c.text);
    const auto r = run_dancerl("launch cluster --dry-run --hosts " + file);
    EXPECT_EQ(r.exit_code, 1) << c.text;
    EXPECT_NE(r.output.find("dancerl: error: " + file + c.error), std::string::npos)
        << "hosts file:\n"
        << c.text << "\noutput:\n"
        << r.output;
    EXPECT_EQ(r.output.find("ssh -o"), std::string::npos)
        << "a command was printed for a bad file:\n"
        << r.output;
  }
  const auto missing =
      run_dancerl("launch cluster --dry-run --hosts " + (dir.path() / "missing").string());
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("missing: cannot open the hosts file"), std::string::npos)
      << missing.output;
  std::printf(
      "[deploy] %d bad hosts files (and a missing one) refused with their line and reason\n", n);
}

// Every --option of a unit's `dancerl ROLE` command line is one `dancerl ROLE --help` lists;
// every ${VAR} of a unit is set in dancerl.env.
TEST(DeploySystemd, UnitsUseOnlyRealOptionsAndDefinedVariables) {
  const fs::path dir = kSource / "deploy/systemd";
  const std::string env = read_text(dir / "dancerl.env");
  std::set<std::string> defined;
  {
    std::istringstream in(env);
    for (std::string line; std::getline(in, line);) {
      const size_t eq = line.find('=');
      if (line.empty() || eq == std::string::npos) continue;
      std::string key = line.substr(0, eq);
      if (key.rfind('#', 0) == 0) key = key.substr(key.find_first_not_of("# "));
      defined.insert(key);
    }
  }
  const std::map<std::string, std::string> units = {{"dancerl-learner.service", "learner"},
                                                    {"dancerl-evaluator.service", "evaluator"},
                                                    {"dancerl-actor@.service", "actor"},
                                                    {"dancerl-discovery.service", ""}};
  for (const auto& [unit, role] : units) {
    const std::string text = read_text(dir / unit);
    ASSERT_FALSE(text.empty()) << unit;
    EXPECT_NE(text.find("EnvironmentFile=/etc/dancerl/dancerl.env"), std::string::npos) << unit;
    const std::regex var(R"(\$\{?([A-Z][A-Z_]+)\}?)");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), var);
         it != std::sregex_iterator(); ++it)
      EXPECT_TRUE(defined.count((*it)[1].str()))
          << unit << " uses ${" << (*it)[1].str() << "}, not in dancerl.env";
    if (role.empty()) {
      EXPECT_NE(text.find("fastdds discovery"), std::string::npos) << unit;
      continue;
    }
    const std::string help = run_dancerl(role + " --help").output;
    const size_t exec = text.find("ExecStart=");
    ASSERT_NE(exec, std::string::npos) << unit;
    const std::string line = text.substr(exec, text.find('\n', exec) - exec);
    EXPECT_NE(line.find("/opt/dancerl/dancerl " + role), std::string::npos) << line;
    const std::regex option(R"((--[a-z][a-z-]+))");
    int checked = 0;
    for (auto it = std::sregex_iterator(line.begin(), line.end(), option);
         it != std::sregex_iterator(); ++it, ++checked)
      EXPECT_NE(help.find((*it)[1].str()), std::string::npos)
          << unit << ": dancerl " << role << " has no option " << (*it)[1].str();
    EXPECT_GE(checked, 2) << line;
    std::printf("[deploy] %s: %d options of `dancerl %s` checked against its --help\n",
                unit.c_str(), checked, role.c_str());
  }
}

// systemd's own check of the units (syntax, directives, executables), with the binary
// where the units expect /opt/dancerl/dancerl.
TEST(DeploySystemd, SystemdAnalyzeVerifyAcceptsTheUnits) {
  if (std::system("command -v systemd-analyze > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "no systemd-analyze here";
  TempDir dir("units");
  const std::string exe = fs::canonical(testing::dancerl_exe()).string();
  std::string files;
  for (const auto& e : fs::directory_iterator(kSource / "deploy/systemd")) {
    if (e.path().extension() != ".service") continue;
    std::string text = read_text(e.path());
    for (size_t at = text.find("/opt/dancerl/dancerl "); at != std::string::npos;
         at = text.find("/opt/dancerl/dancerl ", at + exe.size()))
      text.replace(at, std::string("/opt/dancerl/dancerl").size(), exe);
    files += " " + dir.write(e.path().filename().string(), text);
  }
  const testing::CommandResult r = testing::run_shell("systemd-analyze verify" + files + " 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "") << "systemd-analyze verify:" << files;
}

// Fake Fast DDS files in a folder of our own: a lock held (flock) means a live owner.
TEST(ShmCleanup, RemovesOnlyTheFilesOfDeadOwners) {
  TempDir dir("shm");
  const fs::path d = dir.path();
  for (const char* f :
       {"fastrtps_0123456789abcdef", "fastrtps_0123456789abcdef_el",                 // dead segment
        "fastrtps_fedcba9876543210", "fastrtps_fedcba9876543210_el",                 // live segment
        "fastrtps_port7411", "fastrtps_port7411_el", "sem.fastrtps_port7411_mutex",  // dead port
        "fastrtps_port7413", "fastrtps_port7413_el", "fastrtps_port7413_sl",
        "sem.fastrtps_port7413_mutex",  // live port (shared lock held)
        "fastrtps_notasegment_el", "unrelated_el", "fastrtps_port7415"})
    std::ofstream(d / f) << "x";
  const int live_segment = ::open((d / "fastrtps_fedcba9876543210_el").c_str(), O_RDWR);
  const int live_port = ::open((d / "fastrtps_port7413_sl").c_str(), O_RDWR);
  ASSERT_EQ(::flock(live_segment, LOCK_EX), 0);
  ASSERT_EQ(::flock(live_port, LOCK_SH), 0);
  // A lock file younger than the minimum age is left alone (its owner may be locking it).
  const bus::ShmCleanReport young = bus::clean_stale_shared_memory(d, 60.0);
  EXPECT_EQ(young.segments_removed + young.ports_removed, 0);
  const bus::ShmCleanReport r = bus::clean_stale_shared_memory(d, 0.0);
  ::close(live_segment);
  ::close(live_port);
  EXPECT_EQ(r.segments_removed, 1);
  EXPECT_EQ(r.ports_removed, 1);
  EXPECT_EQ(r.in_use, 3);  // the held segment lock; the port's held _sl, and its _el beside it
  std::set<std::string> left;
  for (const auto& e : fs::directory_iterator(d)) left.insert(e.path().filename().string());
  const std::set<std::string> expected = {
      "fastrtps_fedcba9876543210", "fastrtps_fedcba9876543210_el",
      "fastrtps_port7413",         "fastrtps_port7413_el",
      "fastrtps_port7413_sl",      "sem.fastrtps_port7413_mutex",
      "fastrtps_notasegment_el",   "unrelated_el",
      "fastrtps_port7415"};
  EXPECT_EQ(left, expected);
}

}  // namespace
}  // namespace dancerl
