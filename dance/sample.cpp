#include "dance/sample.hpp"

#include <cmath>
#include <cstdio>
#include <optional>

#include "core/motion/edge_frame.hpp"
#include "core/nn/thread_pool.hpp"

namespace dancerl::dance {

std::string seconds_text(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f s", s);
  return text;
}

Result<Eigen::Index> dance_frames(const std::string& music_path,
                                  const music::MusicFeatures& features, double seconds,
                                  const diffusion::Checkpoint& model) {
  const double music_s = features.frames / static_cast<double>(music::kFps);
  const double window_s = static_cast<double>(model.config.frames) / music::kFps;
  const double wanted = seconds > 0 ? seconds : music_s;
  if (wanted > music_s + 1e-9)
    return fail_file(music_path, "the music is " + seconds_text(music_s) +
                                     " long, shorter than --seconds " + seconds_text(wanted));
  const auto frames = static_cast<Eigen::Index>(std::floor(wanted * music::kFps + 1e-9));
  if (frames < model.config.frames)
    return fail_file(music_path, seconds_text(wanted) + " of music is shorter than the model's " +
                                     seconds_text(window_s) + " window");
  if (!features.values.topRows(frames).allFinite())
    return fail_file(music_path, "the music features are not finite");
  return frames;
}

Result<motion::Motion> sample_dance(const diffusion::Checkpoint& model,
                                    const music::MusicFeatures& features, Eigen::Index frames,
                                    const SampleOptions& options,
                                    const diffusion::StepCallback& on_step) {
  if (auto ok = diffusion::check_sampler_config(options.sampler); !ok)
    return std::unexpected(ok.error());
  if (options.threads < 1) return fail("--threads must be positive");
  if (auto ok = diffusion::check_foot_guidance(options.foot_guidance); !ok)
    return std::unexpected(ok.error());
  const motion::Skeleton skeleton = motion::make_skeleton();
  std::optional<diffusion::FootGuidance> guidance;
  if (options.foot_guidance.weight > 0)
    guidance.emplace(skeleton, model.normalizer, options.foot_guidance);
  const nn::Matrix<float> raw = features.values.topRows(frames);
  const diffusion::Denoiser<float> denoiser(model.config);
  nn::ThreadPool pool(options.threads);
  diffusion::Sampler<float> sampler(denoiser, pool, options.sampler);
  const auto dance = diffusion::generate_long_dance(
      sampler, model.inference_params(), model.normalizer, diffusion::music_input(model, raw),
      options.seed, diffusion::kWindowFrames / 2, on_step, guidance ? &*guidance : nullptr);
  if (!dance) return std::unexpected(dance.error());
  motion::DecodedFrames decoded = motion::decode(*dance, music::kFps);
  if (options.hold_contacts)
    diffusion::hold_contacts(decoded.motion, decoded.contacts, skeleton,
                             options.foot_guidance.contact_threshold);
  return decoded.motion;
}

}  // namespace dancerl::dance
