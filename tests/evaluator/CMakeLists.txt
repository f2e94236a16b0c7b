# Tests of evaluator/: the writer between the topics and the metrics database (milliseconds
# to a few seconds: real SQLite files, a lock held by a second connection).
dancerl_test(evaluator_tests SOURCES archive_writer_test.cpp
  DEPS dancerl_evaluator dancerl_metrics_store SQLite::SQLite3)
# evaluator/intake: the topics' messages turned into writer jobs, without a bus.
dancerl_test(evaluator_intake_tests SOURCES intake_test.cpp DEPS dancerl_evaluator dancerl_metrics_store)
# evaluator/evaluation: the evaluation maths on domain types, built and linked without Fast
# DDS: the configuration fails if the bus or the messages enter its link closure.
dancerl_test(evaluator_evaluation_tests SOURCES evaluation_test.cpp DEPS dancerl_evaluation)
dancerl_forbid_links(evaluator_evaluation_tests
  fastrtps fastcdr dancerl_idl_types dancerl_bus dancerl_wire dancerl_metrics_store SQLite::SQLite3)
