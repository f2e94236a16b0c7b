# learner/: `dancerl pretrain` (API: resume bit for bit) and the commands run as a user would
# (`dancerl pretrain`, `dancerl generate`: bad input gives a clear error and exit code 1).
dancerl_test(learner_tests
  SOURCES pretrain_test.cpp commands_cli_test.cpp
  DEPS dancerl_learner dancerl_synthesis dancerl_diffusion dancerl_music)
# The CLI tests run the dancerl binary.
add_dependencies(learner_tests dancerl)

# learner/: reward normalization, the policy-gradient update, the learner state file.
dancerl_test(learner_rl_tests SOURCES rl_test.cpp shipped_model_test.cpp ${PROJECT_SOURCE_DIR}/tests/nn/gradient_check.cpp
  DEPS dancerl_learner dancerl_diffusion)

# learner/iteration: the collection, the tasks and the advantages of one iteration, without a bus.
dancerl_test(learner_iteration_tests SOURCES iteration_test.cpp DEPS dancerl_learner dancerl_wire)

# learner/policy_record: the policy learner's iteration record and its accepted rollouts.
dancerl_test(policy_record_tests SOURCES policy_record_test.cpp DEPS dancerl_learner)
