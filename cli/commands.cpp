#include "cli/commands.hpp"

// One line per folder that adds commands; each function is defined next to its code.
namespace dancerl::cli {
void add_motion_commands(CLI::App& app);  // cli/motion_commands.cpp
void add_music_commands(CLI::App& app);  // cli/music_commands.cpp
void add_render_commands(CLI::App& app);  // cli/render_commands.cpp
void add_corpus_commands(CLI::App& app);  // cli/corpus_commands.cpp
void add_interchange_commands(CLI::App& app);  // cli/interchange_commands.cpp (after corpus)
void add_physics_commands(CLI::App& app);  // cli/physics_commands.cpp

void add_all_commands(CLI::App& app) {
  add_motion_commands(app);
  add_music_commands(app);
  add_render_commands(app);
  add_corpus_commands(app);
  add_interchange_commands(app);
  add_physics_commands(app);
}

}  // namespace dancerl::cli
