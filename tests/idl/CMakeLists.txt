dancerl_test(idl_tests SOURCES bus_test.cpp DEPS dancerl_bus)
# idl/wire: the checks the learner and the evaluator apply to every trajectory.
dancerl_test(wire_tests SOURCES wire_test.cpp DEPS dancerl_wire)
# idl/wire/policy_wire: the policy job's messages and the checks on them.
dancerl_test(policy_wire_tests
  SOURCES policy_wire_test.cpp ${PROJECT_SOURCE_DIR}/tests/physics/test_motions.cpp
  DEPS dancerl_policy_wire)
