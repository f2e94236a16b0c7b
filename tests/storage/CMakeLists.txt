# Tests of storage/: the embedded corpus (tests/storage/corpus mirrors storage/corpus).
# Unit tests take milliseconds; corpus_test.cpp makes whole corpora (seconds).
dancerl_test(storage_tests
  SOURCES corpus/rng_test.cpp corpus/pose_test.cpp corpus/ik_test.cpp
          corpus/music_synth_test.cpp corpus/grounding_test.cpp corpus/choreography_test.cpp
          corpus/clearance_test.cpp corpus/smoothing_test.cpp corpus/artifacts_test.cpp corpus/manifest_test.cpp
          corpus/corpus_test.cpp
          corpus/checks.cpp
  DEPS dancerl_corpus dancerl_motion dancerl_music)
# tests/storage/metrics: MetricsStore, its queries and plots (milliseconds). cli_test.cpp
# runs the dancerl binary, so it is a target of its own that waits for the executable.
dancerl_test(metrics_store_tests
  SOURCES metrics/store_test.cpp metrics/queries_test.cpp metrics/plot_test.cpp
  DEPS dancerl_metrics_store)
dancerl_test(metrics_cli_tests SOURCES metrics/cli_test.cpp DEPS dancerl_metrics_store)
add_dependencies(metrics_cli_tests dancerl)
