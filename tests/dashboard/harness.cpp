#include "tests/dashboard/harness.hpp"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "tests/support/run_command.hpp"

namespace dancerl::dashboard::testing {

std::string read_all(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

pid_t spawn_dancerl(const std::vector<std::string>& args, const std::filesystem::path& log,
                    const std::filesystem::path& cwd) {
  std::vector<std::string> all{dancerl::testing::dancerl_exe()};
  all.insert(all.end(), args.begin(), args.end());
  const pid_t pid = fork();
  if (pid == 0) {
    std::FILE* f = std::freopen(log.c_str(), "w", stdout);
    if (f == nullptr || dup2(fileno(stdout), STDERR_FILENO) < 0) _exit(127);
    if (!cwd.empty() && chdir(cwd.c_str()) != 0) _exit(127);
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int stop(pid_t pid) {
  if (pid <= 0) return -1;
  kill(pid, SIGTERM);
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int wait_for_port(const std::filesystem::path& log, double timeout_s) {
  const std::regex url("http://127\\.0\\.0\\.1:([0-9]+)/");
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    std::smatch m;
    const std::string text = read_all(log);
    if (std::regex_search(text, m, url)) return std::stoi(m[1]);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return -1;
}

bool have_chromium() {
  return dancerl::testing::run_shell("command -v chromium > /dev/null 2>&1").exit_code == 0;
}

Browser browse(const std::string& url, const std::filesystem::path& dir,
               const std::filesystem::path& screenshot, int wait_ms) {
  const std::string common =
      "chromium --headless --no-sandbox --disable-gpu "
      "--disable-dev-shm-usage --no-first-run --user-data-dir='" +
      (dir / "profile").string() +
      "' --enable-logging=stderr --v=0 "
      "--virtual-time-budget=" +
      std::to_string(wait_ms) + " ";
  Browser b;
  const std::filesystem::path err = dir / "chromium.err";
  const auto dom =
      dancerl::testing::run_shell(common + "--dump-dom '" + url + "' 2>'" + err.string() + "'");
  b.exit_code = dom.exit_code;
  b.dom = dom.output;
  dancerl::testing::run_shell(common + "--window-size=1280,2400 --screenshot='" +
                              screenshot.string() + "' '" + url + "' 2>>'" + err.string() + "'");
  std::istringstream lines(read_all(err));
  for (std::string line; std::getline(lines, line);)
    if (line.find("CONSOLE") != std::string::npos) b.console += line + "\n";
  return b;
}

std::vector<std::string> curves(const std::string& dom) {
  std::vector<std::string> out;
  const std::regex chart("<svg class=\"chart\" data-metric=\"([^\"]+)\" data-points=\"([0-9]+)\"");
  for (auto it = std::sregex_iterator(dom.begin(), dom.end(), chart); it != std::sregex_iterator();
       ++it)
    if (std::stoi((*it)[2]) > 0) out.push_back((*it)[1]);
  return out;
}

}  // namespace dancerl::dashboard::testing
