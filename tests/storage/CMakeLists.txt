# Tests of storage/ (tests/storage/<folder> mirrors storage/<folder>). storage/corpus: the
# manifest, read and written (milliseconds; tests/synthesis/checks.cpp gives the temp dirs).
dancerl_test(storage_tests
  SOURCES corpus/manifest_test.cpp ${PROJECT_SOURCE_DIR}/tests/synthesis/checks.cpp
  DEPS dancerl_corpus dancerl_synthesis dancerl_motion dancerl_music)
# tests/storage/metrics_store: MetricsStore and its queries (milliseconds). cli_test.cpp runs the
# dancerl binary, so it is a target of its own that waits for the executable.
dancerl_test(metrics_store_tests
  SOURCES metrics_store/store_test.cpp metrics_store/queries_test.cpp
  DEPS dancerl_metrics_store)
dancerl_test(metrics_store_cli_tests SOURCES metrics_store/cli_test.cpp
  DEPS dancerl_metrics_store opencv_core opencv_imgcodecs)
add_dependencies(metrics_store_cli_tests dancerl)

# tests/storage/interchange: storage/interchange (its own CMakeLists.txt).
add_subdirectory(interchange)
