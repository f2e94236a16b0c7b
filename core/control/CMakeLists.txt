# core/control: MLP policy, value function and AMP discriminator on core/nn; PPO, GAE, the
# running normalizer and the policy's files. Pure: no physics, no DDS.
dancerl_library(dancerl_control
  SOURCES mlp.cpp policy.cpp normalizer.cpp gae.cpp ppo.cpp discriminator.cpp
          file_sections.cpp policy_file.cpp training_state.cpp dance_prior.cpp
  DEPS dancerl_common dancerl_nn Eigen3::Eigen)
