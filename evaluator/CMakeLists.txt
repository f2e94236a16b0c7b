# evaluator/: archives every message in SQLite and runs the fixed-seed evaluations.
dancerl_library(dancerl_evaluator
  SOURCES archive_writer.cpp evaluation.cpp evaluator.cpp intake.cpp policy_archive.cpp
  DEPS dancerl_policy_wire dancerl_policy dancerl_wire dancerl_bus dancerl_physics dancerl_metrics dancerl_diffusion dancerl_corpus
       dancerl_metrics_store)
