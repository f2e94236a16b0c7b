# Multi-process runs over real DDS on loopback (each test starts its own processes on a
# DDS domain of its own and ends only them).
dancerl_test(integration_tests SOURCES rl_loop_test.cpp learner_drops_test.cpp archive_test.cpp
          policy_job_test.cpp policy_launch_test.cpp policy_drops_test.cpp
  DEPS dancerl_metrics_store dancerl_policy_wire dancerl_policy dancerl_wire dancerl_bus dancerl_common
       SQLite::SQLite3)
add_dependencies(integration_tests dancerl)
# Fine-tuning scored by the shipped imitation policy (launch local --imitator).
dancerl_test(imitator_run_tests SOURCES imitator_run_test.cpp
  DEPS dancerl_metrics_store dancerl_common nlohmann_json::nlohmann_json SQLite::SQLite3)
add_dependencies(imitator_run_tests dancerl)
# The dance prior (launch local --style-weight): trained by the learner, saved, resumed.
dancerl_test(style_prior_run_tests SOURCES style_prior_run_test.cpp
  DEPS dancerl_metrics_store dancerl_control dancerl_common SQLite::SQLite3)
add_dependencies(style_prior_run_tests dancerl)
