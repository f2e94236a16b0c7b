# storage/: datasets and stores. storage/corpus/ reads a corpus: its manifest, the training
# windows and the reference clips (synthesis/ makes the embedded corpus).
dancerl_library(dancerl_corpus
  SOURCES corpus/manifest.cpp corpus/dataset.cpp corpus/references.cpp
  DEPS dancerl_motion dancerl_music dancerl_common dancerl_policy_references Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
add_subdirectory(interchange)
# storage/metrics_store/: the evaluator's SQLite archive (MetricsStore) and its queries; no OpenCV
# (the plots of its curves are plot/'s).
dancerl_library(dancerl_metrics_store
  SOURCES metrics_store/sqlite.cpp metrics_store/store.cpp metrics_store/store_queries.cpp
  DEPS dancerl_common
  PRIVATE_DEPS SQLite::SQLite3)
