# The learned imitation policy on the simulated humanoid: rollouts (the actors' pure step),
# the PPO + AMP iteration (the learner's), the serial trainer that runs both in one
# process, and PolicyImitator behind physics' Imitator interface. No DDS, no SQLite.
dancerl_library(dancerl_policy
  SOURCES acting_policy.cpp rollout.cpp trainer.cpp serial_trainer.cpp evaluation.cpp policy_imitator.cpp
  DEPS dancerl_physics dancerl_control dancerl_policy_references)
# policy::ReferenceSet alone (header only, no MuJoCo): the corpus loader fills it
# (storage/corpus/references.hpp) without linking the policy.
dancerl_headers(dancerl_policy_references HEADERS references.hpp DEPS dancerl_motion)
