dancerl_test(physics_tests
  SOURCES test_motions.cpp hinges_test.cpp humanoid_test.cpp contacts_test.cpp
          tracking_imitator_test.cpp imitator_interface_test.cpp rewards_test.cpp score_test.cpp
          artifact_test.cpp
  DEPS dancerl_physics dancerl_synthesis)

# Runs the dancerl binary, so it waits for the whole executable (kept apart from
# physics_tests, which builds from core/ alone).
dancerl_test(physics_cli_tests SOURCES cli_test.cpp test_motions.cpp
  DEPS dancerl_physics opencv_core opencv_imgcodecs)
add_dependencies(physics_cli_tests dancerl)

# The learning environment and AMP's features.
dancerl_test(physics_env_tests
  SOURCES test_motions.cpp tracking_env_test.cpp amp_features_test.cpp
  DEPS dancerl_physics)
