dancerl_test(policy_tests
  SOURCES rollout_test.cpp trainer_test.cpp policy_imitator_test.cpp
          ${PROJECT_SOURCE_DIR}/tests/physics/test_motions.cpp
  DEPS dancerl_policy)

# Runs the dancerl binary (`dancerl policy plot`), so it waits for the whole executable.
dancerl_test(policy_cli_tests SOURCES cli_test.cpp)
add_dependencies(policy_cli_tests dancerl)
