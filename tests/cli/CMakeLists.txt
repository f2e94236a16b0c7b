# Tests of cli/: every command that reads or writes a file, run as the real binary against
# bad inputs and a full disk (seconds: a small corpus and a tiny model are made first).
dancerl_test(cli_file_tests SOURCES files_test.cpp DEPS SQLite::SQLite3)
add_dependencies(cli_file_tests dancerl)
