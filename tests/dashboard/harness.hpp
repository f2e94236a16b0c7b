#pragma once
// For the dashboard's browser tests: a background `dancerl` process (its output in a log
// file, stopped with SIGTERM, its URL line read from the log) and headless Chromium (the
// DOM after the page's scripts ran, a screenshot, what the page logged to its console).

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

namespace dancerl::dashboard::testing {

// Starts DANCERL_EXE ARGS with stdout and stderr to `log` (in `cwd` when given); returns
// the pid.
pid_t spawn_dancerl(const std::vector<std::string>& args, const std::filesystem::path& log,
                    const std::filesystem::path& cwd = {});

// SIGTERM and wait: its exit code (-1 when a signal ended it, or no such child).
int stop(pid_t pid);

// Waits up to `timeout_s` for "http://127.0.0.1:PORT/" in `log`: the port, or -1.
int wait_for_port(const std::filesystem::path& log, double timeout_s);

// What `path` holds ("" when it cannot be read).
std::string read_all(const std::filesystem::path& path);

bool have_chromium();

struct Browser {
  int exit_code = -1;
  std::string dom;
  std::string console;  // the lines the page logged to its console (Chromium's CONSOLE lines)
};

// Chromium on `url`: the DOM after `wait_ms` of virtual time, and a screenshot (1280x2400).
// `dir` holds the browser's profile and its log.
Browser browse(const std::string& url, const std::filesystem::path& dir,
               const std::filesystem::path& screenshot, int wait_ms);

// The curves the DOM shows: data-metric of every chart with at least one point.
std::vector<std::string> curves(const std::string& dom);

}  // namespace dancerl::dashboard::testing
