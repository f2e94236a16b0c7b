dancerl_test(diffusion_tests
  SOURCES
    schedule_test.cpp ddim_step_test.cpp denoiser_test.cpp loss_test.cpp sampler_test.cpp
    checkpoint_test.cpp long_dance_test.cpp timing_test.cpp foot_guidance_test.cpp
    ${PROJECT_SOURCE_DIR}/tests/nn/gradient_check.cpp
  DEPS dancerl_diffusion)

# The whole denoiser against PyTorch 1.13 (runs Debian's /usr/bin/python3).
dancerl_test(diffusion_torch_tests
  SOURCES torch_reference_test.cpp ${PROJECT_SOURCE_DIR}/tests/nn/gradient_check.cpp
  DEPS dancerl_diffusion)
