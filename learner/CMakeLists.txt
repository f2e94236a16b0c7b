# learner/: the learner role (collect, normalize, policy gradient, publish) and pre-training.
dancerl_library(dancerl_learner
  SOURCES pretrain.cpp advantage.cpp rl_update.cpp rl_state.cpp
          learner.cpp iteration.cpp style_prior.cpp policy_learner.cpp policy_record.cpp last_iteration.cpp
  DEPS dancerl_policy_wire dancerl_policy dancerl_diffusion dancerl_corpus dancerl_nn dancerl_motion dancerl_music
       dancerl_wire dancerl_bus dancerl_common)
