dancerl_test(nn_tests
  SOURCES
    gradient_check.cpp param_layout_test.cpp thread_pool_test.cpp layers_test.cpp
    rope_test.cpp attention_test.cpp transformer_test.cpp optimizer_test.cpp gemm_test.cpp
  DEPS dancerl_nn)
