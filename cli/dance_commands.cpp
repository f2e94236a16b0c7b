// `dancerl dance SONG [--model base|RUN|FILE] [--seconds S] --out DIR`: a song to a dance
// in one command, with a progress line: the MP4 with the song, the .glb with the song for
// Blender, the BVH and summary.json (dance/pipeline.hpp).

#include <cstdio>
#include <memory>
#include <string>

#include "cli/command.hpp"
#include "core/common/progress.hpp"
#include "dance/pipeline.hpp"

namespace dancerl::cli {
namespace {

int run_dance(const dance::DanceOptions& options) {
  constexpr size_t kSteps = 100;  // the progress line counts percent of the work
  Progress bar("dance", kSteps, 2.0);
  const auto done = dance::make_dance(options, [&](double fraction, const std::string& stage) {
    bar.update(static_cast<size_t>(fraction * kSteps), stage);
  });
  if (!done) return report(done.error());
  bar.finish("done");
  const dance::DanceSummary& s = *done;
  std::printf("%s: %.2f s dance (%d frames at 30 fps) with %s\n", s.song.c_str(), s.dance_s,
              s.frames, s.model.c_str());
  std::printf("  %-18s %.1f BPM, %d beats in %.2f s of music\n", "tempo", s.tempo_bpm, s.beats,
              s.song_s);
  std::printf("  %-18s %.4f   (faces inside another part per frame; red in the video)\n",
              "penetration", s.penetration_rate);
  std::printf("  %-18s %.4f   (physical foot contact, lower is better)\n", "PFC", s.pfc);
  std::printf("  %-18s %.4f   (foot-ground deviation: lowest joint to the floor, cm)\n", "FGD",
              s.fgd);
  std::printf("  %-18s %.4f   (beat alignment)\n", "BAS", s.bas);
  std::printf("  %-18s %.4f   (the simulated humanoid's imitation, eq. 5, max 1)%s\n", "r_imit",
              s.r_imit, s.failed ? "; it fell" : "");
  std::printf("  video   %s%s\n  glTF    %s (music: %s)\n  BVH     %s\n  summary %s\n",
              s.video.c_str(), s.video_has_music ? " (with the music)" : "", s.glb.c_str(),
              s.music.c_str(), s.bvh.c_str(), s.summary.c_str());
  return 0;
}

}  // namespace

void add_dance_commands(CLI::App& app) {
  auto o = std::make_shared<dance::DanceOptions>();
  CLI::App* cmd = app.add_subcommand(
      "dance",
      "A dance for a song in one command: the video with the music, glTF (.glb) and BVH for "
      "Blender and game engines, and a summary (tempo, penetration, PFC, r_imit)");
  cmd->add_option("SONG", o->song, "the song (WAV, FLAC, OGG, MP3), at least 5 s")->required();
  cmd->add_option("--out", o->out_dir, "folder for dance.mp4, dance.glb, dance.bvh, summary.json")
      ->required();
  cmd->add_option("--model", o->model,
                  "base (models/base-small.ckpt), a run name (runs/RUN/learner.state: its "
                  "fine-tuned weights) or a model file")
      ->capture_default_str();
  cmd->add_option("--runs", o->runs_dir, "where run names are looked up")->capture_default_str();
  cmd->add_option("--seconds", o->seconds, "length of the dance (default: the whole song)");
  cmd->add_option("--seed", o->sampling.seed, "sampling seed")->capture_default_str();
  cmd->add_option("--threads", o->sampling.threads, "worker threads")
      ->check(cli::range(1, cli::kMaxThreads))
      ->capture_default_str();
  cmd->add_option("--steps", o->sampling.sampler.steps, "DDIM steps")->capture_default_str();
  cmd->add_option("--guidance", o->sampling.sampler.guidance, "classifier-free guidance w")
      ->capture_default_str();
  on_run(cmd, [o] { return run_dance(*o); });
}

}  // namespace dancerl::cli
