# Tests of storage/: the embedded corpus (tests/storage/corpus mirrors storage/corpus).
# Unit tests take milliseconds; corpus_test.cpp makes whole corpora (seconds).
dancerl_test(storage_tests
  SOURCES corpus/rng_test.cpp corpus/pose_test.cpp corpus/ik_test.cpp
          corpus/music_synth_test.cpp corpus/grounding_test.cpp corpus/choreography_test.cpp
          corpus/clearance_test.cpp corpus/artifacts_test.cpp corpus/manifest_test.cpp
          corpus/corpus_test.cpp
          corpus/checks.cpp
  DEPS dancerl_corpus dancerl_motion dancerl_music)
