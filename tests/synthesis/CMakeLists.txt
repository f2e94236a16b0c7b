# Tests of synthesis/, the embedded corpus's generator. Unit tests take milliseconds;
# corpus_test.cpp makes whole corpora (seconds).
dancerl_test(synthesis_tests
  SOURCES rng_test.cpp pose_test.cpp ik_test.cpp music_synth_test.cpp grounding_test.cpp
          choreography_test.cpp clearance_test.cpp smoothing_test.cpp artifacts_test.cpp
          corpus_test.cpp checks.cpp
  DEPS dancerl_synthesis dancerl_corpus dancerl_motion dancerl_music)
