dancerl_test(music_tests
  SOURCES synth.cpp fft_test.cpp audio_test.cpp features_test.cpp beats_test.cpp cli_test.cpp
  DEPS dancerl_music)
# cli_test runs the dancerl binary.
add_dependencies(music_tests dancerl)

# Beats on every default corpus track needs the corpus generator (synthesis/).
if(TARGET dancerl_synthesis)
  dancerl_test(music_corpus_tests SOURCES synth.cpp corpus_beats_test.cpp
    DEPS dancerl_music dancerl_synthesis)
endif()

# One corpus track as WAV, MP3, OGG and FLAC (encoded with ffmpeg): same beats and features.
if(TARGET dancerl_synthesis)
  dancerl_test(music_formats_tests SOURCES formats_test.cpp DEPS dancerl_music dancerl_synthesis)
endif()
