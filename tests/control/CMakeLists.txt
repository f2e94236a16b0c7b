dancerl_test(control_tests
  SOURCES
    gae_test.cpp normalizer_test.cpp ppo_test.cpp gradient_test.cpp files_test.cpp
    toy_ppo_test.cpp dance_prior_test.cpp control_test_util.cpp
    ${PROJECT_SOURCE_DIR}/tests/nn/gradient_check.cpp
  DEPS dancerl_control)

# Every gradient against PyTorch 1.13 (runs Debian's /usr/bin/python3).
dancerl_test(control_torch_tests
  SOURCES
    torch_reference_test.cpp control_test_util.cpp
    ${PROJECT_SOURCE_DIR}/tests/nn/gradient_check.cpp
  DEPS dancerl_control)
