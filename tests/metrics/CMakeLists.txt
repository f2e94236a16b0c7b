dancerl_test(metrics_tests
  SOURCES body_model_test.cpp penetration_test.cpp foot_contact_test.cpp
          beat_alignment_test.cpp magnitude_test.cpp kinetic_features_test.cpp
          geometric_features_test.cpp distribution_test.cpp foot_ground_test.cpp
  DEPS dancerl_metrics)
