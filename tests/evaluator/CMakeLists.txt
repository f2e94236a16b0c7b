# Tests of evaluator/: the writer between the topics and the metrics database (milliseconds
# to a few seconds: real SQLite files, a lock held by a second connection).
dancerl_test(evaluator_tests SOURCES archive_writer_test.cpp
  DEPS dancerl_evaluator dancerl_metrics_store SQLite::SQLite3)
# evaluator/intake: the topics' messages turned into writer jobs, without a bus.
dancerl_test(evaluator_intake_tests SOURCES intake_test.cpp DEPS dancerl_evaluator dancerl_metrics_store)
