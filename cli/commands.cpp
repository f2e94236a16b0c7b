#include "cli/commands.hpp"

// One line per folder that adds commands; each function is defined next to its code.
namespace dancerl::cli {
void add_motion_commands(CLI::App& app);  // cli/motion_commands.cpp
void add_music_commands(CLI::App& app);  // cli/music_commands.cpp
void add_render_commands(CLI::App& app);  // cli/render_commands.cpp
void add_corpus_commands(CLI::App& app);  // cli/corpus_commands.cpp
void add_interchange_commands(CLI::App& app);  // cli/interchange_commands.cpp (after corpus)
void add_physics_commands(CLI::App& app);  // cli/physics_commands.cpp
void add_policy_commands(CLI::App& app);   // cli/policy_commands.cpp
void add_score_commands(CLI::App& app);  // cli/score_commands.cpp
void add_diffusion_commands(CLI::App& app);  // cli/diffusion_commands.cpp
void add_pretrain_commands(CLI::App& app);  // cli/pretrain_commands.cpp
void add_metrics_commands(CLI::App& app);  // cli/metrics_commands.cpp (query, plot)
void add_learner_commands(CLI::App& app);  // cli/learner_commands.cpp
void add_policy_learner_commands(CLI::App& app);  // cli/policy_learner_commands.cpp
void add_actor_commands(CLI::App& app);  // cli/actor_commands.cpp
void add_evaluator_commands(CLI::App& app);  // cli/evaluator_commands.cpp
void add_launch_commands(CLI::App& app);  // cli/launch_commands.cpp
void add_model_commands(CLI::App& app);  // cli/model_commands.cpp
void add_monitor_commands(CLI::App& app);  // cli/monitor_commands.cpp (monitor, topics)
void add_dance_commands(CLI::App& app);  // cli/dance_commands.cpp
void add_dashboard_commands(CLI::App& app);  // cli/dashboard_commands.cpp (dashboard, report)

void add_all_commands(CLI::App& app) {
  add_motion_commands(app);
  add_music_commands(app);
  add_render_commands(app);
  add_corpus_commands(app);
  add_interchange_commands(app);
  add_physics_commands(app);
  add_policy_commands(app);
  add_score_commands(app);
  add_pretrain_commands(app);
  add_learner_commands(app);
  add_policy_learner_commands(app);
  add_actor_commands(app);
  add_evaluator_commands(app);
  add_launch_commands(app);
  add_monitor_commands(app);
  add_diffusion_commands(app);
  add_model_commands(app);
  add_metrics_commands(app);
  add_dance_commands(app);
  add_dashboard_commands(app);
}

}  // namespace dancerl::cli
