// `dancerl generate --ckpt FILE --music WAV --seconds S --out MOTION [--seed N]`: a dance for
// a piece of music from a trained denoiser (guided DDIM, long dances in overlapping 5 s
// windows). The model is a `dancerl pretrain` checkpoint or a learner state file (its
// fine-tuned weights).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "core/motion/motion_file.hpp"
#include "core/music/features.hpp"
#include "dance/sample.hpp"
#include "learner/rl_state.hpp"

namespace dancerl::cli {
namespace {

struct GenerateOptions {
  std::string checkpoint;
  std::string music;
  double seconds = 0;  // 0: the whole music
  std::string out;
  uint64_t seed = 0;
  int threads = 2;
  int steps = 50;
  double guidance = 2.0;
  double eta = 1.0;
  int start_frame = 0;  // the dance starts at this frame of the music (30 fps)
  double fgd_guidance = 0;  // diffusion::FootGuidanceConfig::weight
  double contact_threshold = 0.95;
  bool hold_contacts = false;
};

int run_generate(const GenerateOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (o.threads < 1 || o.steps < 1 || o.guidance < 0 || o.eta < 0 || o.seconds < 0)
    return report(
        Error{"generate: --threads and --steps must be positive, --guidance, --eta "
              "and --seconds non-negative"});
  const dance::SampleOptions sampling{
      .sampler = {.steps = o.steps, .eta = o.eta, .guidance = o.guidance},
      .threads = o.threads,
      .seed = o.seed,
      .foot_guidance = {.weight = o.fgd_guidance, .contact_threshold = o.contact_threshold},
      .hold_contacts = o.hold_contacts};
  if (auto ok = diffusion::check_foot_guidance(sampling.foot_guidance); !ok)
    return report(Error{"generate: " + ok.error().message});
  if (auto ok = diffusion::check_sampler_config(sampling.sampler); !ok)
    return report(Error{"generate: " + ok.error().message});
  const auto ck = learner::load_model(o.checkpoint);
  if (!ck) return report(ck.error());
  auto features = music::load_music_features(o.music);
  if (!features) return report(features.error());
  if (o.start_frame > 0) {  // the music from that frame on, as an actor's task window
    if (o.start_frame >= features->frames)
      return report(Error{o.music + ": --start-frame " + std::to_string(o.start_frame) +
                          " is past its " + std::to_string(features->frames) + " frames"});
    features->frames -= o.start_frame;
    features->values = music::FeatureMatrix(features->values.bottomRows(features->frames));
  }
  const auto frames = dance::dance_frames(o.music, *features, o.seconds, *ck);
  if (!frames) return report(frames.error());
  const auto dance = dance::sample_dance(*ck, *features, *frames, sampling);
  if (!dance) return report(dance.error());
  if (auto written = motion::write_motion(o.out, *dance); !written) return report(written.error());
  std::printf(
      "%s: %.2f s dance (%lld frames) for %s, seed %llu, %d DDIM steps, guidance %.2g, "
      "%.1f s\n",
      o.out.c_str(), static_cast<double>(*frames) / music::kFps, static_cast<long long>(*frames),
      o.music.c_str(), static_cast<unsigned long long>(o.seed), o.steps, o.guidance,
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}

}  // namespace

void add_diffusion_commands(CLI::App& app) {
  auto o = std::make_shared<GenerateOptions>();
  CLI::App* cmd = app.add_subcommand(
      "generate", "Generate a dance for a piece of music with a trained diffusion model");
  cmd->add_option(
         "--ckpt", o->checkpoint,
         "Model: a dancerl pretrain checkpoint or a learner state (runs/RUN/learner.state)")
      ->required()
      ->check(readable_file());
  cmd->add_option("--music", o->music, "Music file (WAV, FLAC, OGG, MP3)")
      ->required()
      ->check(readable_file());
  cmd->add_option("--seconds", o->seconds, "Length of the dance (default: the whole music)")
      ->check(cli::at_least(0));
  cmd->add_option("--out", o->out, "Motion file to write (.motion)")->required();
  cmd->add_option("--seed", o->seed, "Sampling seed")->capture_default_str();
  cmd->add_option(
         "--fgd-guidance", o->fgd_guidance,
         "Foot-ground guidance weight: steer each step's prediction toward feet on the floor where "
         "the model's contact labels say a foot is down (0: off)")
      ->capture_default_str();
  cmd->add_flag("--hold-contacts", o->hold_contacts,
                "Hold each foot still (horizontally) while its predicted contact lasts");
  cmd->add_option("--contact-threshold", o->contact_threshold,
                  "A contact label above this is a foot down (guidance and hold)")
      ->capture_default_str();
  cmd->add_option("--start-frame", o->start_frame,
                  "Dance the music from this frame on (30 fps; an RL task's window starts there)")
      ->check(cli::at_least(0))
      ->capture_default_str();
  cmd->add_option("--threads", o->threads, "Worker threads")
      ->check(cli::range(1, cli::kMaxThreads))
      ->capture_default_str();
  cmd->add_option("--steps", o->steps, "DDIM steps")
      ->check(cli::at_least(1))
      ->capture_default_str();
  cmd->add_option("--guidance", o->guidance, "Classifier-free guidance weight w")
      ->check(cli::at_least(0))
      ->capture_default_str();
  cmd->add_option("--eta", o->eta, "DDIM eta (0: deterministic, 1: EDGE's and the RL loop's)")
      ->check(cli::range(0.0, 1.0))
      ->capture_default_str();
  on_run(cmd, [o] { return run_generate(*o); });
}

}  // namespace dancerl::cli
