# synthesis/: the embedded dance corpus made on the spot (music and dance synthesis, the
# labelled artifacts, the files and the manifest); see synthesis/corpus.hpp. It writes what
# storage/corpus reads.
dancerl_library(dancerl_synthesis
  SOURCES synth_voices.cpp music_synth.cpp pose.cpp ik.cpp grounding.cpp moves.cpp
          moves_steps.cpp moves_grooves.cpp choreography.cpp artifacts.cpp clearance.cpp
          smoothing.cpp corpus.cpp
  DEPS dancerl_corpus dancerl_motion dancerl_common Eigen3::Eigen
  PRIVATE_DEPS dancerl_music)
