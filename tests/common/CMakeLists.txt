# core/common: the progress line.
dancerl_test(common_tests SOURCES progress_test.cpp DEPS dancerl_common)
