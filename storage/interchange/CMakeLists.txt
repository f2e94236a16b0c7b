# storage/interchange: BVH and glTF export, BVH import, adding imported clips to a corpus.
dancerl_library(dancerl_interchange
  SOURCES axes.cpp bvh_parse.cpp bvh_export.cpp bvh_import.cpp gltf_export.cpp export.cpp
          corpus_add.cpp
  DEPS dancerl_motion dancerl_corpus dancerl_common Eigen3::Eigen
  PRIVATE_DEPS dancerl_render dancerl_music nlohmann_json::nlohmann_json)

