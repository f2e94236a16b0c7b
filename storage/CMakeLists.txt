# storage/: datasets and stores. storage/corpus/ is the embedded dance corpus (music and
# dance synthesis, artifacts, manifest, training windows); see storage/corpus/corpus.hpp.
dancerl_library(dancerl_corpus
  SOURCES corpus/synth_voices.cpp corpus/music_synth.cpp corpus/pose.cpp corpus/ik.cpp
          corpus/grounding.cpp corpus/moves.cpp corpus/moves_steps.cpp
          corpus/moves_grooves.cpp corpus/choreography.cpp corpus/artifacts.cpp
          corpus/clearance.cpp corpus/manifest.cpp corpus/corpus.cpp
  DEPS dancerl_motion dancerl_music dancerl_common nlohmann_json::nlohmann_json Eigen3::Eigen)
add_subdirectory(interchange)
