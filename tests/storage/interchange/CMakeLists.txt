# storage/interchange: axes and Euler angles, BVH parse / export / import round trips, the
# glb's layout (read back by glb_reader.py, standard-library Python), assimp as an
# independent parser, the CLI commands and `corpus add`. The CLI tests run the executable.
dancerl_test(interchange_tests
  SOURCES axes_test.cpp bvh_test.cpp bvh_import_test.cpp gltf_test.cpp corpus_add_test.cpp
          assimp_test.cpp cli_test.cpp generated_export_test.cpp test_motion.cpp
  DEPS dancerl_interchange dancerl_music nlohmann_json::nlohmann_json)
add_dependencies(interchange_tests dancerl)
