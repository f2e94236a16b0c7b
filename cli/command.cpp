#include "cli/command.hpp"

#include <cstdio>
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

}  // namespace dancerl::cli
