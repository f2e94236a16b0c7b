# The paper's evaluation metrics, each a pure function of motions or joint positions:
# penetration rate, PFC, foot-ground deviation, BAS, magnitude of motion, kinetic and geometric features with
# Div_k/Div_g and FID_k/FID_g.
dancerl_library(dancerl_metrics
  SOURCES positions.cpp body_model.cpp part_mesh.cpp penetration.cpp foot_contact.cpp
          beat_alignment.cpp magnitude.cpp kinetic_features.cpp geometric_features.cpp
          distribution.cpp foot_ground.cpp
  DEPS dancerl_motion)
