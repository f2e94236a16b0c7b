#pragma once
// A dance for a piece of music from a trained denoiser, shared by `dancerl generate` and
// `dancerl dance`: the length check against the model's window, then guided DDIM over
// overlapping 5 s windows (core/diffusion/long_dance.hpp), decoded to a 30 fps motion.

#include <cstdint>
#include <string>

#include "core/common/error.hpp"
#include "core/diffusion/checkpoint.hpp"
#include "core/diffusion/foot_guidance.hpp"
#include "core/diffusion/long_dance.hpp"
#include "core/motion/motion.hpp"
#include "core/music/features.hpp"

namespace dancerl::dance {

// The frames of a dance of `seconds` (0: the whole music) for music of features.frames:
// fails, naming `music_path`, when the music is shorter than --seconds or than the model's
// window.
Result<Eigen::Index> dance_frames(const std::string& music_path,
                                  const music::MusicFeatures& features, double seconds,
                                  const diffusion::Checkpoint& model);

struct SampleOptions {
  diffusion::SamplerConfig sampler{.steps = 50, .eta = 1.0, .guidance = 2.0};
  int threads = 2;
  uint64_t seed = 0;
  // The method's foot-ground guidance at every denoising step and the contact hold after it
  // (core/diffusion/foot_guidance.hpp); weight 0 and false: neither.
  diffusion::FootGuidanceConfig foot_guidance;
  bool hold_contacts = false;
};

// The first `frames` frames of the music, danced (frames x 30 fps).
Result<motion::Motion> sample_dance(const diffusion::Checkpoint& model,
                                    const music::MusicFeatures& features, Eigen::Index frames,
                                    const SampleOptions& options,
                                    const diffusion::StepCallback& on_step = {});

// "34.10 s" for messages.
std::string seconds_text(double s);

}  // namespace dancerl::dance
