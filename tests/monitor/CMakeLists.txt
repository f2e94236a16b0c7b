# monitor/: the snapshot from hand-made messages, the topics' QoS from the XML profiles, and
# the two commands run as a user would (bad flags, $DANCERL_PROFILES in force).
dancerl_test(monitor_tests SOURCES snapshot_test.cpp topics_test.cpp DEPS dancerl_monitor)
add_dependencies(monitor_tests dancerl)

# `dancerl monitor --once --json` against a learner and an actor over real DDS (domains 210-215),
# of either job.
dancerl_test(monitor_run_tests SOURCES monitor_run_test.cpp DEPS dancerl_wire nlohmann_json::nlohmann_json)
add_dependencies(monitor_run_tests dancerl)
