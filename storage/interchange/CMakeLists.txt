# storage/interchange: BVH and glTF export, BVH import, adding imported clips to a corpus.
dancerl_library(dancerl_interchange
  SOURCES axes.cpp bvh_parse.cpp bvh_export.cpp bvh_import.cpp gltf_export.cpp export.cpp
          corpus_add.cpp
  DEPS dancerl_motion dancerl_render dancerl_corpus dancerl_music dancerl_common
       nlohmann_json::nlohmann_json Eigen3::Eigen)

