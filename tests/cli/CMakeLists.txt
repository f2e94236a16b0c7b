# cli/: commands tested end to end by running the dancerl binary. dance_test makes a short
# song from a corpus track (ffmpeg encodes the MP3 / OGG), runs `dancerl dance` on it with
# the shipped base model, and reads what it wrote with ffprobe, assimp and `dancerl import`.
dancerl_test(cli_dance_tests SOURCES dance_test.cpp music_input_test.cpp song.cpp
  DEPS dancerl_music dancerl_synthesis dancerl_motion nlohmann_json::nlohmann_json
  PROPERTIES TIMEOUT 600)
add_dependencies(cli_dance_tests dancerl)

# Tests of cli/: every command that reads or writes a file, run as the real binary against
# bad inputs and a full disk (seconds: a small corpus and a tiny model are made first).
dancerl_test(cli_file_tests SOURCES files_test.cpp DEPS SQLite::SQLite3)
add_dependencies(cli_file_tests dancerl)

# cli/command's number checks, then every number option of the real binary given nan, 010 or -1.
dancerl_test(cli_number_tests SOURCES numbers_test.cpp DEPS dancerl_cli)
add_dependencies(cli_number_tests dancerl)

# cli/role_options: the roles' flags, each a struct field turned into an argument and back.
dancerl_test(cli_option_tests SOURCES role_options_test.cpp DEPS dancerl_role_options)

# cli/launch_children: the archive's check at the end of `launch local` on a real database.
dancerl_test(cli_launch_tests SOURCES launch_archive_test.cpp DEPS dancerl_launch)
