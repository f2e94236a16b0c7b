dancerl_test(policy_tests
  SOURCES rollout_test.cpp trainer_test.cpp policy_imitator_test.cpp
          ${PROJECT_SOURCE_DIR}/tests/physics/test_motions.cpp
  DEPS dancerl_policy)
