// The one dancerl executable: parses the command line and routes to the subcommand that
// each folder registers (see cli/command.hpp). No work is done here.

#include <CLI/CLI.hpp>

#include "cli/command.hpp"
#include "cli/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "dancerl: music-to-dance diffusion fine-tuned with RL so that a simulated humanoid can "
      "perform the dances.\nRun `dancerl COMMAND --help` for the options of each command."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "dancerl 0.1.0");
  dancerl::cli::add_all_commands(app);
  return dancerl::cli::parse_and_run(app, argc, argv);
}
