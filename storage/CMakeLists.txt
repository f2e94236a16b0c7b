# storage/: datasets and stores. storage/corpus/ is the embedded dance corpus (music and
# dance synthesis, artifacts, manifest, training windows); see storage/corpus/corpus.hpp.
dancerl_library(dancerl_corpus
  SOURCES corpus/synth_voices.cpp corpus/music_synth.cpp corpus/pose.cpp corpus/ik.cpp
          corpus/grounding.cpp corpus/moves.cpp corpus/moves_steps.cpp
          corpus/moves_grooves.cpp corpus/choreography.cpp corpus/artifacts.cpp
          corpus/clearance.cpp corpus/smoothing.cpp corpus/manifest.cpp corpus/corpus.cpp corpus/dataset.cpp
          corpus/references.cpp
  DEPS dancerl_motion dancerl_music dancerl_common nlohmann_json::nlohmann_json Eigen3::Eigen)
add_subdirectory(interchange)
# storage/metrics/: the evaluator's SQLite archive (MetricsStore), its queries and plots.
dancerl_library(dancerl_metrics_store
  SOURCES metrics/sqlite.cpp metrics/store.cpp metrics/store_queries.cpp metrics/plot.cpp
  DEPS dancerl_common SQLite::SQLite3 opencv_core opencv_imgproc opencv_imgcodecs)
