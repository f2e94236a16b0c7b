# core/diffusion: noise schedule, DDIM step maths, the EDGE denoiser, its training loss and
# the DDIM sampler with per-step log-probabilities.
dancerl_library(dancerl_diffusion
  SOURCES schedule.cpp ddim_step.cpp denoiser.cpp parallel_denoiser.cpp
          frame_kinematics.cpp loss.cpp training.cpp sampler.cpp checkpoint.cpp
          long_dance.cpp foot_guidance.cpp
  DEPS dancerl_common dancerl_nn dancerl_motion)
