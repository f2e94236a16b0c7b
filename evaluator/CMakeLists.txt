# evaluator/: archives every message in SQLite and runs the fixed-seed evaluations.
#
# The evaluation maths (evaluation.hpp) on domain types alone: no Fast DDS, no SQLite, so
# that a benchmark can link it without the bus (tests/evaluator checks its link closure).
dancerl_library(dancerl_evaluation
  SOURCES evaluation.cpp
  HEADERS evaluation.hpp
  DEPS dancerl_physics dancerl_diffusion dancerl_motion dancerl_nn
  PRIVATE_DEPS dancerl_metrics dancerl_music dancerl_corpus)
# The role: the topics, the archive, the conversions at its shell (evaluation_wire.hpp).
dancerl_library(dancerl_evaluator
  SOURCES archive_writer.cpp evaluation_wire.cpp evaluator.cpp intake.cpp policy_archive.cpp
  DEPS dancerl_evaluation dancerl_policy_wire dancerl_policy dancerl_wire dancerl_bus dancerl_physics dancerl_metrics dancerl_diffusion dancerl_corpus
       dancerl_metrics_store)
