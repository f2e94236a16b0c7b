#include "cli/command.hpp"

#include <cstdio>
#include <exception>

namespace dancerl::cli {
namespace {
int g_exit_code = 0;
}

void on_run(CLI::App* command, Body body) {
  command->callback([command, body = std::move(body)] {
    try {
      g_exit_code = body();
    } catch (const std::exception& e) {
      g_exit_code = report(Error{command->get_name() + ": " + e.what()});
    }
  });
}

int exit_code() { return g_exit_code; }

int report(const Error& error) {
  std::fprintf(stderr, "dancerl: error: %s\n", error.message.c_str());
  return 1;
}

}  // namespace dancerl::cli
