# evaluator/: archives every message in SQLite and runs the fixed-seed evaluations.
dancerl_library(dancerl_evaluator
  SOURCES archive_writer.cpp evaluation.cpp evaluator.cpp evaluator_command.cpp
  DEPS dancerl_wire dancerl_bus dancerl_physics dancerl_policy dancerl_metrics dancerl_diffusion dancerl_corpus
       dancerl_metrics_store dancerl_cli)
