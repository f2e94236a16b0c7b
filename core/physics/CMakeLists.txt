# The physics half of scoring: the humanoid MJCF built from the skeleton, the tracking
# imitator in MuJoCo (behind the Imitator interface), the rewards (pure functions) and the
# Scorer (imitation + rewards + the per-motion metrics of core/metrics, score.hpp).
dancerl_library(dancerl_physics
  SOURCES hinges.cpp humanoid_spec.cpp humanoid.cpp imitator.cpp tracking_imitator.cpp
          inverse_dynamics.cpp rewards.cpp score.cpp
          amp_features.cpp tracking_env.cpp
  DEPS dancerl_motion dancerl_metrics mujoco::mujoco)
