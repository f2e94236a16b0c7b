# dance/: a song to a dance in one call (`dancerl dance`): features, sampling, scoring, the
# video, glTF and BVH; and the sampling `dancerl generate` shares.
dancerl_library(dancerl_dance
  SOURCES model_choice.cpp sample.cpp pipeline.cpp
  DEPS dancerl_learner dancerl_diffusion dancerl_physics dancerl_metrics dancerl_render
       dancerl_interchange dancerl_music dancerl_motion dancerl_nn dancerl_common
       nlohmann_json::nlohmann_json)
