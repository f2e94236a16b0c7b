#include "cli/command.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

namespace dancerl::cli {
namespace {
int g_exit_code = 0;

// "music features": the subcommand path below the executable.
std::string command_path(const CLI::App* command) {
  std::string path = command->get_name();
  for (const CLI::App* p = command->get_parent(); p != nullptr && p->get_parent() != nullptr; p = p->get_parent())
    path = p->get_name() + " " + path;
  return path;
}
}  // namespace

void on_run(CLI::App* command, Body body) {
  command->callback([command, body = std::move(body)] {
    try {
      g_exit_code = body();
    } catch (const std::exception& e) {
      g_exit_code = report(Error{command_path(command) + ": unexpected failure: " + e.what()});
    }
  });
}

int exit_code() { return g_exit_code; }

int report(const Error& error) {
  std::fprintf(stderr, "dancerl: error: %s\n", error.message.c_str());
  return 1;
}

Status check_readable_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return fail_file(path, std::string("cannot open: ") + std::strerror(errno));
  if (S_ISDIR(st.st_mode)) return fail_file(path, "is a directory, not a file");
  if (!S_ISREG(st.st_mode))
    return fail_file(path, "not a regular file (a FIFO, socket or device is not read)");
  if (::access(path.c_str(), R_OK) != 0)
    return fail_file(path, std::string("cannot be read: ") + std::strerror(errno));
  if (st.st_size == 0) return fail_file(path, "empty file");
  return {};
}

Status check_readable_dir(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    return fail_file(path, std::string("cannot open: ") + std::strerror(errno));
  if (!S_ISDIR(st.st_mode)) return fail_file(path, "not a directory");
  if (::access(path.c_str(), R_OK | X_OK) != 0)
    return fail_file(path, std::string("cannot be read: ") + std::strerror(errno));
  return {};
}

// The message of the last check that failed, so that a parse error it caused is printed as
// the check said it ("PATH: what is wrong"), without CLI11's option name before it.
static std::string g_check_failure;

// A check for CLI11. A path that is not there passes: each command's own loader says so in
// its words ("no such file", "cannot open", with what it expected).
static CLI::Validator path_check(Status (*check)(const std::string&), const char* kind,
                                 const char* name) {
  return CLI::Validator(
      [check](std::string& path) {
        struct stat st {};
        if (::stat(path.c_str(), &st) != 0 && errno == ENOENT) return std::string();
        const Status ok = check(path);
        if (ok) return std::string();
        g_check_failure = ok.error().message;
        return ok.error().message;
      },
      kind, name);
}

CLI::Validator readable_file() {
  return path_check(check_readable_file, "FILE", "readable file");
}

CLI::Validator readable_dir() {
  return path_check(check_readable_dir, "DIR", "readable folder");
}

int parse_and_run(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ValidationError& e) {
    const std::string message = e.what();
    if (!g_check_failure.empty() && message.ends_with(g_check_failure))
      return report(Error{g_check_failure});
    return report(Error{message + " (dancerl --help)"});
  } catch (const CLI::ParseError& e) {
    std::string message = e.what();
    if (const size_t end = message.find('\n'); end != std::string::npos) message.resize(end);
    return report(Error{message + " (dancerl --help)"});
  }
  return exit_code();
}

}  // namespace dancerl::cli
