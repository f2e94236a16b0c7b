dancerl_test(idl_tests SOURCES bus_test.cpp DEPS dancerl_bus)
# idl/wire: the checks the learner and the evaluator apply to every trajectory.
dancerl_test(wire_tests SOURCES wire_test.cpp DEPS dancerl_wire)
